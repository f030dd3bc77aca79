"""Mixture density head: NLL equals torch.distributions, sampling, temperature, k-means init."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import distributions as D

from push_planner.models.mdn import GaussianMixture, MixtureDensityHead, kmeans_centres


def reference(mixture: GaussianMixture) -> D.MixtureSameFamily:
    return D.MixtureSameFamily(D.Categorical(logits=mixture.log_weights),
                               D.Independent(D.Normal(mixture.means, mixture.sigmas), 1))


def test_nll_matches_mixture_same_family():
    torch.manual_seed(0)
    head = MixtureDensityHead(16, 4, 5)
    mixture = head(torch.randn(32, 16))
    target = torch.randn(32, 4) * 2
    torch.testing.assert_close(mixture.log_prob(target), reference(mixture).log_prob(target))
    torch.testing.assert_close(mixture.nll(target), -reference(mixture).log_prob(target).mean())
    assert torch.all(mixture.sigmas >= head.sigma_min)
    torch.testing.assert_close(mixture.log_weights.exp().sum(1), torch.ones(32))


def test_nll_stays_finite_far_from_every_component():
    mixture = GaussianMixture(torch.log_softmax(torch.zeros(1, 3), 1), torch.zeros(1, 3, 4), torch.full((1, 3, 4), 1e-2))
    assert torch.isfinite(mixture.nll(torch.full((1, 4), 50.0)))


def test_sampling_is_seeded_and_follows_the_mixture():
    log_weights = torch.log(torch.tensor([[0.9, 0.1]]))
    means = torch.tensor([[[0.0, 0.0], [10.0, 10.0]]])
    mixture = GaussianMixture(log_weights, means, torch.full((1, 2, 2), 0.1))
    a = mixture.sample(4000, torch.Generator().manual_seed(1))
    b = mixture.sample(4000, torch.Generator().manual_seed(1))
    assert a.shape == (1, 4000, 2) and torch.equal(a, b)
    assert abs(float((a[0, :, 0] > 5).float().mean()) - 0.1) < 0.03
    sharp = mixture.sample(4000, torch.Generator().manual_seed(1), temperature=0.25)
    assert float((sharp[0, :, 0] > 5).float().mean()) < 0.01  # weights 0.9^4 : 0.1^4
    ordered, weights = mixture.component_means()
    assert torch.equal(ordered[0, 0], means[0, 0]) and weights[0, 0] > weights[0, 1]
    with pytest.raises(ValueError, match="temperature"):
        mixture.with_temperature(0)


def test_kmeans_initialises_spread_means():
    rng = np.random.default_rng(0)
    centres = np.array([[-3.0, 0, 0, 0], [3.0, 0, 0, 0], [0, 3.0, 0, 0]])
    points = np.concatenate([c + 0.1 * rng.standard_normal((50, 4)) for c in centres])
    found = kmeans_centres(points, 3, seed=0)
    assert np.max(np.min(np.linalg.norm(found[:, None] - centres[None], axis=-1), axis=0)) < 0.1
    head = MixtureDensityHead(8, 4, 3)
    head.init_means_(found)
    means = head(torch.zeros(2, 8)).means
    torch.testing.assert_close(means[0], torch.as_tensor(found))
