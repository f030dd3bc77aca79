"""The evaluation's task side: splits (which shapes, which seeds) and each trial's scene.

Two splits (docs/evaluation.md):

* ``dev``: the 7 development shapes (push_sim.shapes.DEV_SHAPES), any seed below the
  test range. Everything that is tuned (planner constants, thresholds, architecture
  choices) is tuned here.
* ``test``: the 7 novel shapes of the paper's Tables I-III and the seeds in
  ``TEST_SEEDS``, run to report, never to choose. No test, example or tuning run uses a
  seed in that range; `check_seed` refuses it outside the test split.

A trial's scene (pose, PCOM, target, the episode's sampling seed) is drawn from
(seed, a stable key of the shape's name, trial index), so adding a shape changes no
existing trial, and every configuration and sample count meets the same trials, as the
paper does ("the same initial and target object pose and the same PCOM position
relative to the object frame in the same trial for all settings").
"""
from __future__ import annotations

import dataclasses
import math
import zlib

import numpy as np

from push_planner.episode import Mode
from push_sim import scenes, shapes

TEST_SEEDS = range(9000, 10000)      # reserved for reporting on the test split
TEST_SEED = TEST_SEEDS.start         # the seed of the committed report
DEV_SEED = 0


@dataclasses.dataclass(frozen=True)
class Split:
    name: str
    shapes: tuple
    seed: int
    description: str


SPLITS = {
    'dev': Split('dev', tuple(sorted(shapes.DEV_SHAPES)), DEV_SEED,
                 'development shapes (dev_*), seed 0: tune here'),
    'test': Split('test', tuple(sorted(shapes.NOVEL_SHAPES)), TEST_SEED,
                  f'the 7 novel shapes, seed {TEST_SEED}: report only'),
}


def check_seed(split_name, seed):
    """Raise ValueError unless `seed` belongs to the split: test seeds are for the test split only."""
    if split_name == 'test' and seed not in TEST_SEEDS:
        raise ValueError(f'seed: {seed} is not a test seed; the test split uses '
                         f'{TEST_SEEDS.start}..{TEST_SEEDS.stop - 1}')
    if split_name != 'test' and seed in TEST_SEEDS:
        raise ValueError(f'seed: {seed} is reserved for the test split ({TEST_SEEDS.start}..'
                         f'{TEST_SEEDS.stop - 1}); tuning, tests and examples use other seeds')


def shape_key(name):
    """A number fixed by the shape's name alone (not its place in a list)."""
    return zlib.crc32(name.encode('utf-8'))


@dataclasses.dataclass(frozen=True)
class Trial:
    shape: str
    index: int
    pose: tuple              # initial (x, y, yaw) of the object's VCOM frame, table frame
    pcom_offset: tuple       # PCOM in the object frame, relative to VCOM
    target_xy: tuple         # target VCOM position (ROTATE: the initial position)
    episode_seed: int        # seeds the episode's CAP / candidate sampling


def make_trial(shape, index, mode, seed=DEV_SEED):
    """The scene of trial `index` for `shape` in experiment `mode`: deterministic in
    (seed, shape name, index)."""
    rng = np.random.default_rng([seed, shape_key(shape), index])
    polygon = shapes.get_shape(shape)
    pcom = scenes.random_pcom_offset(polygon, rng)
    if mode == Mode.ROTATE:      # paper: at the table centre, a random orientation
        pose = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        target = (0.0, 0.0)
    elif mode == Mode.TRANSLATE:  # paper: from a random position to the centre
        pose, target = scenes.random_pose(polygon, rng), (0.0, 0.0)
    else:                         # paper: random start and target in [-0.28, 0.28] m
        pose = scenes.random_pose(polygon, rng)
        target = tuple(float(v) for v in rng.uniform(-scenes.POSITION_RANGE, scenes.POSITION_RANGE, 2))
    return Trial(shape, index, pose, pcom, target, int(rng.integers(2 ** 31)))
