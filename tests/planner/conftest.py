"""Fixtures for the planner tests: tiny CAP, FDE and PPE trained on a small REAL dataset.

The dataset is collected by `push_learning.dataset.collect.collect` (PyBullet + perception,
as for the paper data) and the checkpoints come from the real trainers, so the planner
sees the normalisers, crop config and model interfaces it will see with shipped weights.
The models are barely trained: tests check the planner's logic, never its skill.
"""
from __future__ import annotations

import pytest
import torch

from push_learning.dataset.collect import collect
from push_planner.models.bundle import load_bundle
from push_planner.planner import TwoStagePlanner
from push_learning.training.loop import TrainConfig
from push_learning.training.train_cap import train_cap
from push_learning.training.train_fde import train_fde
from push_learning.training.train_ppe import train_ppe
from push_learning.world_environment import WorldEnvironment
from push_sim.world import PushWorld

from planner_support import CAP_COMPONENTS, COLLECT_SEED, NUM_SLOTS, SMALL_ENCODER, VAL_FRACTION, reset_scene


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)  # the machine is shared; the suite budget assumes one thread


@pytest.fixture(scope="session")
def weights_dir(tmp_path_factory):
    """A directory with cap.pt, fde.pt and ppe.pt (tiny, 1-2 epochs); treat as read-only."""
    root = tmp_path_factory.mktemp("planner_weights")
    data = root / "data"
    collect(data, sequences=NUM_SLOTS, seed=COLLECT_SEED, processes=1, shard_size=1000, progress=False)
    short = TrainConfig(epochs=1, max_steps=4, batch_size=32, progress=False)
    train_cap(data, root / "cap.pt", short, val_fraction=VAL_FRACTION,
              model_config={"encoder": SMALL_ENCODER, "num_components": CAP_COMPONENTS})
    train_ppe(data, root / "cap.pt", root / "ppe.pt", short, val_fraction=VAL_FRACTION)
    train_fde(data, root / "fde.pt", TrainConfig(epochs=2, batch_size=200, progress=False), val_fraction=VAL_FRACTION)
    return root


@pytest.fixture(scope="session")
def bundle(weights_dir):
    return load_bundle(weights_dir)


@pytest.fixture(scope="session")
def world():
    world = PushWorld()
    yield world
    world.close()


@pytest.fixture(scope="session")
def environment(world, bundle):
    return WorldEnvironment(world, bundle)


@pytest.fixture(scope="session")
def planner(bundle, environment):
    return TwoStagePlanner(bundle, environment.perceiver.camera)


@pytest.fixture
def scene(world, environment):
    """The standard scene freshly reset; returns its first observation."""
    return reset_scene(world, environment)
