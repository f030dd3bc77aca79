"""Domain randomisation for the collector: per sequence, factors of the world and of
what perception sees drawn from ranges, so that models trained on the data meet
shifted tables, objects, speeds and images as training (the paper's data has one world).

The factors are those of the robustness suite (push_learning.evaluation.robustness),
with the same meaning: multiples of the world's table friction and object mass, the
pusher speed, and the image shifts of push_learning.evaluation.shifts. Not randomised:
the camera model's calibration (training crops use the dataset's one camera, so a
per-sequence camera error would not reach the crops as it reaches them at run time) and
the object height (a world of its own per height).

A sequence's draws come from its own generator (the collection seed, its slot and a
tag), apart from the scene's: with randomisation off nothing is drawn, and a dataset is
the same as one collected before randomisation existed.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from push_learning.evaluation.shifts import SensingShift

DRAW_TAG = 0xD0      # the third seed word of a slot's randomisation generator


@dataclasses.dataclass(frozen=True)
class Draw:
    """One sequence's factors."""

    table_friction: float
    mass: float
    push_speed: float
    shift: SensingShift
    noise_seed: int          # of the sequence's image noise


@dataclasses.dataclass(frozen=True)
class Randomisation:
    """Ranges drawn from per sequence; (1, 1) or (0, 0): that factor is off."""

    table_friction_scale: tuple = (1.0, 1.0)   # x the world's table friction, log-uniform
    mass_scale: tuple = (1.0, 1.0)             # x the world's object mass, log-uniform
    push_speed_scale: tuple = (1.0, 1.0)       # x the world's push speed, log-uniform
    noise_std: tuple = (0.0, 0.0)              # Gaussian image noise (0..255 scale), uniform
    blur_sigma_px: tuple = (0.0, 0.0)          # Gaussian blur [px], uniform
    mask_change_px: tuple = (0, 0)             # object region dilated/eroded [px], an integer, uniform

    def __post_init__(self):
        for field in dataclasses.fields(self):
            low, high = getattr(self, field.name)
            if not low <= high:
                raise ValueError(f'randomisation.{field.name}: ({low}, {high}), expected low <= high')
            if field.name.endswith('_scale') and not low > 0:
                raise ValueError(f'randomisation.{field.name}: ({low}, {high}), expected scales > 0')
        SensingShift(noise_std=self.noise_std[1], blur_sigma_px=self.blur_sigma_px[1],
                     mask_change_px=max(self.mask_change_px, key=abs))      # the ranges' own checks

    @property
    def active(self) -> bool:
        return self != Randomisation()

    def draw(self, world_config, seed: int, slot: int) -> Draw:
        """The factors of sequence slot `slot` of a collection with `seed`."""
        rng = np.random.default_rng([seed, slot, DRAW_TAG])

        def log_uniform(bounds):
            low, high = bounds
            return low if low == high else math.exp(rng.uniform(math.log(low), math.log(high)))

        def uniform(bounds):
            low, high = bounds
            return low if low == high else float(rng.uniform(low, high))
        table_friction = log_uniform(self.table_friction_scale) * world_config.table_friction
        mass = log_uniform(self.mass_scale) * world_config.object_mass
        push_speed = log_uniform(self.push_speed_scale) * world_config.push_speed
        low, high = self.mask_change_px
        shift = SensingShift(noise_std=uniform(self.noise_std), blur_sigma_px=uniform(self.blur_sigma_px),
                             mask_change_px=int(rng.integers(low, high + 1)) if low != high else low)
        return Draw(table_friction, mass, push_speed, shift, int(rng.integers(2 ** 32)))


# The ranges that cover the robustness suite's levels (except the camera model's and
# the object height, see above).
PRESETS = {
    'none': Randomisation(),
    'robustness': Randomisation(table_friction_scale=(0.5, 2.0), mass_scale=(0.5, 4.0),
                                push_speed_scale=(0.5, 4.0), noise_std=(0.0, 20.0), blur_sigma_px=(0.0, 2.0),
                                mask_change_px=(-2, 2)),
}
