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

A `Task` is what an experiment asks, apart from the method that answers it: a shape set
(push_sim.shape_sets: shipped or a user's JSON file), the mode, the seed its scenes are
drawn with (`make_trial`, the scene sampler) and the success tolerances. The dev split
takes any shape set (`--shape-set FILE` on closed_loop, diagnose and the main job); the
test split is the novel set and its seeds only.
"""
from __future__ import annotations

import dataclasses
import math
import zlib

import numpy as np

from push_common import protocol
from push_planner.episode import Mode
from push_sim import scenes
from push_sim.shape_sets import ShapeSet, load_shape_set, shipped_set

TEST_SEEDS = range(9000, 10000)      # reserved for reporting on the test split
TEST_SEED = TEST_SEEDS.start         # the seed of the committed report
DEV_SEED = 0


@dataclasses.dataclass(frozen=True)
class Split:
    name: str
    shape_set: ShapeSet
    seed: int
    description: str

    @property
    def shapes(self) -> tuple:
        return self.shape_set.names


SPLITS = {
    'dev': Split('dev', shipped_set('dev'), DEV_SEED, 'development shapes (dev_*), seed 0: tune here'),
    'test': Split('test', shipped_set('novel'), TEST_SEED, f'the 7 novel shapes, seed {TEST_SEED}: report only'),
}


def split_with_shape_set(split_name, shape_set=None):
    """The split, on another shape set if one is given (a shipped name or a JSON file):
    the dev split only; the test split is the novel set (ValueError otherwise)."""
    split = SPLITS[split_name]
    if shape_set is None:
        return split
    shape_set = load_shape_set(shape_set)
    if split.name == 'test' and shape_set.names != split.shapes:
        raise ValueError(f'shape set: the test split is the novel shapes only; run {shape_set.name!r} on the dev split')
    return dataclasses.replace(split, shape_set=shape_set,
                               description=f'shape set {shape_set.name} ({shape_set.source}), seed {split.seed}')


def check_seed(split_name, seed):
    """Raise ValueError unless `seed` belongs to the split: test seeds are for the test split only."""
    if split_name == 'test' and seed not in TEST_SEEDS:
        raise ValueError(f'seed: {seed} is not a test seed; the test split uses '
                         f'{TEST_SEEDS.start}..{TEST_SEEDS.stop - 1}')
    if split_name != 'test' and seed in TEST_SEEDS:
        raise ValueError(f'seed: {seed} is reserved for the test split ({TEST_SEEDS.start}..'
                         f'{TEST_SEEDS.stop - 1}); tuning, tests and examples use other seeds')


# Every shipped shape, for trials named by a shipped shape alone (the main job, tests).
ALL_SHIPPED = ShapeSet('shipped', {name: polygon for shipped in ('train', 'novel', 'dev')
                                   for name, polygon in shipped_set(shipped).polygons.items()})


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
    reset_shape: object = None   # what PushWorld.reset / /sim/reset take: the name, or a user shape's polygon

    def __post_init__(self):
        if self.reset_shape is None:
            object.__setattr__(self, 'reset_shape', self.shape)


def make_trial(shape, index, mode, seed=DEV_SEED, shape_set=None):
    """The scene of trial `index` for `shape` (of `shape_set`, default: the shipped
    shapes) in experiment `mode`: deterministic in (seed, shape name, index)."""
    rng = np.random.default_rng([seed, shape_key(shape), index])
    shape_set = shape_set or ALL_SHIPPED
    polygon = shape_set.polygon(shape)
    pcom = scenes.random_pcom_offset(polygon, rng)
    if mode == Mode.ROTATE:      # paper: at the table centre, a random orientation
        pose = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        target = (0.0, 0.0)
    elif mode == Mode.TRANSLATE:  # paper: from a random position to the centre
        pose, target = scenes.random_pose(polygon, rng), (0.0, 0.0)
    else:                         # paper: random start and target in [-0.28, 0.28] m
        pose = scenes.random_pose(polygon, rng)
        target = tuple(float(v) for v in rng.uniform(-scenes.POSITION_RANGE, scenes.POSITION_RANGE, 2))
    reset_shape = shape_set.reset_shape(shape)
    return Trial(shape, index, pose, pcom, target, int(rng.integers(2 ** 31)),
                 reset_shape=reset_shape if isinstance(reset_shape, str) else tuple(map(tuple, reset_shape.tolist())))


@dataclasses.dataclass(frozen=True)
class Task:
    """What an experiment asks, apart from how it is answered: which objects, in which
    mode, drawn with which seed, and when a goal counts as reached (the paper's
    tolerances unless an extension says otherwise)."""
    shape_set: ShapeSet
    mode: Mode
    seed: int = DEV_SEED
    position_tolerance: float = protocol.POSITION_TOLERANCE        # m
    orientation_tolerance: float = protocol.ORIENTATION_TOLERANCE  # rad

    def trial(self, shape, index) -> Trial:
        return make_trial(shape, index, self.mode, self.seed, self.shape_set)

    def trials(self, per_shape, shapes=None):
        """`per_shape` trials of each shape (default: all of the set), shape by shape."""
        return [self.trial(name, i) for name in (shapes or self.shape_set.names) for i in range(per_shape)]

    def record(self) -> dict:
        return {'shape_set': self.shape_set.record(), 'mode': self.mode.name.lower(), 'seed': self.seed,
                'position_tolerance_m': self.position_tolerance,
                'orientation_tolerance_deg': round(math.degrees(self.orientation_tolerance), 6)}


def task_for(split, mode, seed=None) -> Task:
    """The split's task in `mode` (its shape set; its seed unless `seed` is given, checked)."""
    seed = split.seed if seed is None else seed
    check_seed(split.name, seed)
    return Task(split.shape_set, mode, seed)
