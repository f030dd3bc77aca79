"""Weights trained on a domain-randomised dataset say so: the checkpoints record the
ranges, the model card is the extension's (its collect command with --randomise), and
the robustness suite knows which levels the weights were trained on."""
from __future__ import annotations

import dataclasses
import json

import pytest

from learning_support import COLLECT_SEED

from push_learning.dataset.collect import CollectionConfig, collect
from push_learning.dataset.randomisation import PRESETS
from push_learning.evaluation import robustness
from push_learning.evaluation.model_card import model_card
from push_learning.training import train_cap, train_fde, train_ppe
from push_planner.models.checkpoint import load_checkpoint

COMMON = ['--epochs', '1', '--max-steps', '3', '--threads', '1', '--val-fraction', '0.25', '--no-progress']
RANGES = json.loads(json.dumps(dataclasses.asdict(PRESETS['robustness'])))


@pytest.fixture(scope='module')
def randomised_weights(tmp_path_factory):
    root = tmp_path_factory.mktemp('randomised')
    data, weights = root / 'data_randomised', root / 'weights'
    collect(data, sequences=12, seed=COLLECT_SEED, processes=1, shard_size=6,
            config=CollectionConfig(randomisation=PRESETS['robustness']), progress=False)
    weights.mkdir()
    train_cap.main(['--data', str(data), '--out', str(weights / 'cap.pt'), *COMMON])
    train_ppe.main(['--data', str(data), '--cap', str(weights / 'cap.pt'), '--out', str(weights / 'ppe.pt'), *COMMON])
    train_fde.main(['--data', str(data), '--out', str(weights / 'fde.pt'), *COMMON])
    return weights


def test_the_checkpoints_and_the_card_say_what_the_data_drew(randomised_weights, dataset_dir, tmp_path):
    for name in ('cap', 'ppe', 'fde'):
        assert load_checkpoint(randomised_weights / f'{name}.pt')['dataset_info']['randomisation'] == RANGES, name
    card = model_card(randomised_weights)
    assert card.startswith('# Model card: weights trained on domain-randomised data')
    assert 'CAP, PPE, FDE trained with the same models' in card and 'is kept from' not in card
    assert 'do not replace the paper-faithful ones' in card.replace('\n', ' ')
    assert ('python -m push_learning.dataset.collect --out data/data_randomised --sequences 12 '
            '--randomise robustness') in card
    assert '| mass_scale | 0.5 to 4 |' in card
    # A dataset of one world (the paper's): no randomisation recorded, the shipped card's header.
    train_fde.main(['--data', str(dataset_dir), '--out', str(tmp_path / 'fde.pt'), *COMMON])
    assert load_checkpoint(tmp_path / 'fde.pt')['dataset_info']['randomisation'] is None


def test_the_suite_knows_which_levels_the_weights_were_trained_on(randomised_weights):
    ranges = robustness.weights_randomisation(randomised_weights)
    assert ranges == RANGES
    trained = {name: [level for level in factor.levels if factor.trained_on(level, ranges)]
               for name, factor in robustness.FACTORS.items()}
    assert trained['table_friction'] == [0.5, 0.75, 1.0, 1.5, 2.0]
    assert trained['object_mass'] == [0.5, 1.0, 2.0, 4.0]
    assert trained['push_speed'] == [0.025, 0.05, 0.1, 0.2]     # 0.5x to 4x the training 0.05 m/s
    assert trained['mask_change'] == [-2, -1, 0, 1, 2]
    assert trained['camera_offset'] == [0.0] and trained['object_height'] == [0.02]   # not randomised
    # The paper's weights were trained on the training values alone.
    assert robustness.weights_randomisation(None) is None
    assert not robustness.FACTORS['table_friction'].trained_on(2.0, None)
    assert robustness.FACTORS['table_friction'].trained_on(1.0, None)


def test_a_card_of_randomised_ppe_and_fde_beside_a_one_world_cap(randomised_weights, dataset_dir, tmp_path):
    """PPE and FDE retrained on randomised data, CAP kept from one-world weights: the
    card names both datasets and the CAP the commands did not train."""
    import shutil
    mixed = tmp_path / 'mixed'
    shutil.copytree(randomised_weights, mixed)
    train_cap.main(['--data', str(dataset_dir), '--out', str(mixed / 'cap.pt'), *COMMON])
    (mixed / 'training_log.json').write_text(json.dumps({
        'ppe': {'command': 'python -m push_learning.training.train_ppe --data data/data_randomised', 'seconds': 1.0},
        'fde': {'command': 'python -m push_learning.training.train_fde --data data/data_randomised', 'seconds': 1.0}}))
    card = model_card(mixed)
    assert 'PPE, FDE trained with the same models' in card and 'CAP (with the mask encoder PPE uses) is kept' in card
    assert '- cap: dataset `data`' in card and '- ppe, fde: dataset `data_randomised`' in card
    assert '# cap.pt: not trained by these commands: a checkpoint from elsewhere, trained on `data`' in card
    assert robustness.weights_randomisation(mixed) == RANGES
