"""Constants and helpers shared by the planner tests (conftest.py holds the fixtures).

Test modules import from here, not from conftest: several test folders have a
conftest.py, and only one module of that name can be imported.
"""
from __future__ import annotations

import math

import numpy as np

from push_planner.episode import EpisodeAborted, Environment

NUM_SLOTS = 60           # sequence slots collected for the tiny models (~3 s on one core)
COLLECT_SEED = 7
SMALL_ENCODER = {"feature_dim": 32, "channels": [8, 16, 16, 16]}
CAP_COMPONENTS = 4
VAL_FRACTION = 0.2

# The scene most tests plan in: a novel shape (11-vertex outline), off-centre, turned,
# with its PCOM off the VCOM; the target is far enough that sub-goals are clipped.
SHAPE = "object3"
POSE = (0.02, -0.03, 0.4)
PCOM_OFFSET = (0.004, -0.003)
TARGET_XY = (0.15, 0.10)
TARGET_ROTATION = math.pi


def reset_scene(world, environment, shape=SHAPE, pose=POSE, pcom_offset=PCOM_OFFSET):
    """Put the object at `pose` and observe it: the first observation of an episode."""
    world.reset(shape, pose=pose, pcom_offset=pcom_offset)
    return environment.start()


def square(centre, half):
    """A counter-clockwise square contour (4, 2) in `table`."""
    cx, cy = centre
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half], [cx - half, cy + half]])


class FakeEnvironment(Environment):
    """An Environment over one fixed observation: pushes leave the object where it is.

    `abort_on` = k raises EpisodeAborted on the k-th execute (1-based); 0 on observation().
    """

    def __init__(self, observation, estimated=(0.01, 0.0), true=(0.0, 0.01), abort_on=None):
        self._observation = observation
        self.estimated, self.true = np.asarray(estimated, float), np.asarray(true, float)
        self.abort_on = abort_on
        self.executed = []

    def observation(self):
        if self.abort_on == 0:
            raise EpisodeAborted("no object in view")
        return self._observation

    def execute(self, start, end):
        self.executed.append((tuple(start), tuple(end)))
        if self.abort_on == len(self.executed):
            raise EpisodeAborted("the executor failed")
        return self._observation

    def estimated_pcom(self):
        return self.estimated

    def true_pcom(self):
        return self.true
