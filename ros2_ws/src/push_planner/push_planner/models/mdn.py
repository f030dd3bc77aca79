"""Mixture density head: a diagonal Gaussian mixture over a D-dimensional target.

Numerics follow shared/notes/mdn.md: weights as `log_softmax` of logits (never the log
of probabilities), sigma = softplus + sigma_min (a floor keeps the NLL finite on
near-duplicate targets), NLL as -logsumexp over components of log weight + per-component
log-density summed over dimensions. Initial means can be spread over k-means centres of
the training targets, which guards against collapse onto one broad Gaussian.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

LOG_2PI = math.log(2.0 * math.pi)


@dataclasses.dataclass
class GaussianMixture:
    """A batch of mixtures. log_weights (B, C), means (B, C, D), sigmas (B, C, D)."""

    log_weights: torch.Tensor
    means: torch.Tensor
    sigmas: torch.Tensor

    def log_prob(self, target: torch.Tensor) -> torch.Tensor:
        """log p(target) per batch row; target (B, D) -> (B,)."""
        if target.shape != (self.means.shape[0], self.means.shape[2]):
            raise ValueError(f"GaussianMixture.log_prob: target shape {tuple(target.shape)}, expected "
                             f"{(self.means.shape[0], self.means.shape[2])}")
        z = (target.unsqueeze(1) - self.means) / self.sigmas
        component = -0.5 * (z * z + LOG_2PI).sum(-1) - torch.log(self.sigmas).sum(-1)
        return torch.logsumexp(self.log_weights + component, dim=1)

    def nll(self, target: torch.Tensor) -> torch.Tensor:
        """Mean negative log-likelihood over the batch (the CAP loss, paper Eq. 5)."""
        return -self.log_prob(target).mean()

    def with_temperature(self, temperature: float) -> "GaussianMixture":
        """Sharper (< 1) or flatter (> 1) mixture: logits / T and sigma * sqrt(T)."""
        if temperature <= 0:
            raise ValueError(f"temperature: {temperature}, must be > 0")
        return GaussianMixture(torch.log_softmax(self.log_weights / temperature, dim=1), self.means,
                               self.sigmas * math.sqrt(temperature))

    def sample(self, n: int, generator: torch.Generator | None = None, temperature: float = 1.0) -> torch.Tensor:
        """n samples per batch row: component from the weights, then its Gaussian. -> (B, n, D)."""
        if n < 1:
            raise ValueError(f"sample: n = {n}, must be >= 1")
        mixture = self if temperature == 1.0 else self.with_temperature(temperature)
        batch, _, dim = mixture.means.shape
        probs = mixture.log_weights.exp()
        component = torch.multinomial(probs, n, replacement=True, generator=generator)  # (B, n)
        index = component.unsqueeze(-1).expand(batch, n, dim)
        means = torch.gather(mixture.means, 1, index)
        sigmas = torch.gather(mixture.sigmas, 1, index)
        noise = torch.randn(means.shape, generator=generator, dtype=means.dtype, device=means.device)
        return means + sigmas * noise

    def component_means(self, sort_by_weight: bool = True) -> tuple[torch.Tensor, torch.Tensor]:
        """(means (B, C, D), weights (B, C)), heaviest component first by default (planning)."""
        weights = self.log_weights.exp()
        if not sort_by_weight:
            return self.means, weights
        order = torch.argsort(weights, dim=1, descending=True)
        return torch.gather(self.means, 1, order.unsqueeze(-1).expand_as(self.means)), torch.gather(weights, 1, order)


class MixtureDensityHead(nn.Module):
    """features (B, F) -> GaussianMixture over D dims with C components."""

    def __init__(self, in_features: int, out_dim: int, num_components: int, sigma_min: float = 1e-2):
        super().__init__()
        if num_components < 1 or out_dim < 1:
            raise ValueError(f"MixtureDensityHead: num_components {num_components} and out_dim {out_dim} must be >= 1")
        if sigma_min <= 0:
            raise ValueError(f"MixtureDensityHead.sigma_min: {sigma_min}, must be > 0")
        self.out_dim, self.num_components, self.sigma_min = out_dim, num_components, float(sigma_min)
        self.logits = nn.Linear(in_features, num_components)
        self.means = nn.Linear(in_features, num_components * out_dim)
        self.sigma_pre = nn.Linear(in_features, num_components * out_dim)

    def forward(self, features: torch.Tensor) -> GaussianMixture:
        shape = (features.shape[0], self.num_components, self.out_dim)
        return GaussianMixture(
            log_weights=torch.log_softmax(self.logits(features), dim=1),
            means=self.means(features).view(shape),
            sigmas=F.softplus(self.sigma_pre(features)).view(shape) + self.sigma_min,
        )

    @torch.no_grad()
    def init_means_(self, centres: torch.Tensor | np.ndarray, weight_scale: float = 0.1) -> None:
        """Start each component's mean at a centre (C, D), e.g. from `kmeans_centres`.

        The bias carries the centre; the weights are shrunk so that the input moves the
        means only a little at first and the components start spread, not on top of each other.
        """
        centres = torch.as_tensor(centres, dtype=self.means.bias.dtype)
        if centres.shape != (self.num_components, self.out_dim):
            raise ValueError(f"init_means_: centres shape {tuple(centres.shape)}, expected "
                             f"{(self.num_components, self.out_dim)}")
        self.means.bias.copy_(centres.reshape(-1))
        self.means.weight.mul_(weight_scale)


def kmeans_centres(points: np.ndarray, k: int, seed: int = 0, iterations: int = 50) -> np.ndarray:
    """k-means++ seeded Lloyd iterations on (N, D) points -> (k, D) centres (numpy only)."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or len(points) < k:
        raise ValueError(f"kmeans_centres: need (N, D) points with N >= k = {k}, got shape {points.shape}")
    rng = np.random.default_rng(seed)
    centres = [points[rng.integers(len(points))]]
    for _ in range(1, k):
        d2 = np.min(((points[:, None, :] - np.asarray(centres)[None]) ** 2).sum(-1), axis=1)
        total = d2.sum()
        choice = rng.integers(len(points)) if total <= 0 else rng.choice(len(points), p=d2 / total)
        centres.append(points[choice])
    centres = np.asarray(centres)
    for _ in range(iterations):
        labels = np.argmin(((points[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)
        updated = np.array([points[labels == j].mean(0) if np.any(labels == j) else centres[j] for j in range(k)])
        if np.allclose(updated, centres):
            break
        centres = updated
    return centres.astype(np.float32)
