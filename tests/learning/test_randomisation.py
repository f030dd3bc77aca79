"""Domain randomisation in the collector: per-sequence draws from the configured ranges,
deterministic per slot, recorded in the metadata and the card, and nothing drawn (the
paper's dataset unchanged) when it is off."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from learning_support import COLLECT_SEED, stored

from push_learning.dataset.card import CARD_FILE, write_dataset_card
from push_learning.dataset.collect import CollectionConfig, collect
from push_learning.dataset.randomisation import PRESETS, Randomisation
from push_sim.world import WorldConfig

ROBUSTNESS = PRESETS['robustness']


def test_draws_are_within_the_ranges_deterministic_per_slot_and_vary_between_slots():
    world = WorldConfig()
    draws = [ROBUSTNESS.draw(world, 3, slot) for slot in range(200)]
    assert draws[7] == ROBUSTNESS.draw(world, 3, 7) and draws[7] != ROBUSTNESS.draw(world, 4, 7)
    frictions = np.array([d.table_friction for d in draws]) / world.table_friction
    masses = np.array([d.mass for d in draws]) / world.object_mass
    assert 0.5 <= frictions.min() < 0.6 and 1.8 < frictions.max() <= 2.0
    assert 0.5 <= masses.min() and masses.max() <= 4.0
    assert np.median(np.log(frictions)) == pytest.approx(0.0, abs=0.15)     # log-uniform about x1
    assert {d.shift.mask_change_px for d in draws} == {-2, -1, 0, 1, 2}
    assert all(0 <= d.shift.noise_std <= 20 and 0 <= d.shift.blur_sigma_px <= 2 for d in draws)
    assert not Randomisation().active and ROBUSTNESS.active


def test_bad_ranges_are_refused_naming_the_factor():
    with pytest.raises(ValueError, match='randomisation.mass_scale: .*low <= high'):
        Randomisation(mass_scale=(2.0, 1.0))
    with pytest.raises(ValueError, match='table_friction_scale.*scales > 0'):
        Randomisation(table_friction_scale=(0.0, 1.0))
    with pytest.raises(ValueError, match='mask_change_px'):
        Randomisation(mask_change_px=(-9, 0))


def test_a_randomised_collection_differs_resumes_and_is_recorded(reader, tmp_path):
    config = CollectionConfig(randomisation=ROBUSTNESS)
    collect(tmp_path / 'once', sequences=12, seed=COLLECT_SEED, processes=1, shard_size=5, config=config,
            progress=False)
    collect(tmp_path / 'twice', sequences=6, seed=COLLECT_SEED, processes=1, shard_size=5, config=config,
            progress=False)
    collect(tmp_path / 'twice', sequences=12, seed=COLLECT_SEED, processes=2, shard_size=5, config=config,
            progress=False)
    once, twice = stored(tmp_path / 'once'), stored(tmp_path / 'twice')
    for name in once:
        np.testing.assert_array_equal(once[name], twice[name], err_msg=name)
    # The same slots without randomisation (the session dataset's first sequences):
    # the scenes are drawn the same, what the pushes did is not.
    plain = reader.load_all().fields
    count = min(len(once['scale']), len(plain['scale']))
    assert count > 3
    assert not np.array_equal(once['gt_pose'][:count], plain['gt_pose'][:count])
    metadata = json.loads((tmp_path / 'once' / 'metadata.json').read_text())
    assert metadata['collection']['randomisation'] == json.loads(json.dumps(dataclasses.asdict(ROBUSTNESS)))
    assert 'randomisation' not in reader.metadata['collection']
    write_dataset_card(tmp_path / 'once')
    card = (tmp_path / 'once' / CARD_FILE).read_text()
    assert '## Domain randomisation' in card and '| mass_scale | 0.5 to 4 |' in card
