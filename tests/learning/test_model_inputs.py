"""Model inputs: the features a model reads, joined and normalised in one pass, are the
same float32 numbers as normalising each feature by itself."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from push_planner.models.fde import FDE_INPUT_FIELDS
from push_planner.models.inputs import as_tensor, assemble, fde_inputs
from push_planner.models.normalization import Normalizer


def fitted_normalizer(rng):
    return Normalizer.fit({name: rng.normal(0.01, 0.03, (200, width)) for name, width in FDE_INPUT_FIELDS})


@pytest.mark.parametrize('dtype', [np.float64, np.float32])
def test_joined_normalisation_is_per_feature_normalisation_bit_for_bit(dtype):
    rng = np.random.default_rng(0)
    normalizer = fitted_normalizer(rng)
    values = {name: rng.normal(0.0, 0.05, (37, width)).astype(dtype) for name, width in FDE_INPUT_FIELDS}
    values['area'] = values['area'][:, 0]          # a scalar feature as (N,), as the dataset stores it
    separately = torch.cat([normalizer.normalize(name, as_tensor(values[name])) for name, _ in FDE_INPUT_FIELDS],
                           dim=1)
    joined = fde_inputs(normalizer, **values)
    assert joined.dtype == torch.float32 and joined.shape == (37, 13)
    assert torch.equal(joined, separately)
    # Broadcast rows (the planner's state fields) give the same as repeated ones.
    repeated = dict(values, vcom=np.tile(values['vcom'][:1], (37, 1)))
    broadcast = dict(values, vcom=np.broadcast_to(values['vcom'][0], (37, 2)))
    assert torch.equal(fde_inputs(normalizer, **repeated), fde_inputs(normalizer, **broadcast))


def test_a_feature_of_the_wrong_width_is_named():
    rng = np.random.default_rng(1)
    normalizer = fitted_normalizer(rng)
    values = {name: np.zeros((3, width)) for name, width in FDE_INPUT_FIELDS}
    values['normal'] = np.zeros((3, 3))
    with pytest.raises(ValueError, match="'normal'"):
        fde_inputs(normalizer, **values)


def test_statistics_of_the_wrong_width_are_refused():
    normalizer = Normalizer({'a': ([0.0, 0.0], [1.0, 1.0]), 'b': ([0.0], [1.0])})
    with pytest.raises(ValueError, match='widths'):
        assemble(normalizer, (('a', 1), ('b', 1)), {'a': np.zeros((2, 1)), 'b': np.zeros((2, 1))})


def test_a_feature_without_statistics_is_named():
    with pytest.raises(KeyError, match="'b'"):
        assemble(Normalizer({'a': ([0.0], [1.0])}), (('a', 1), ('b', 1)), {'a': np.zeros((2, 1)), 'b': np.zeros((2, 1))})
