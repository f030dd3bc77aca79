"""Fixtures for the learning tests: a small STAND-IN synthetic dataset (see synthetic_data.py)."""
from __future__ import annotations

import sys
import pathlib

import pytest
import torch

sys.path.insert(0, str(pathlib.Path(__file__).parent))  # synthetic_data, beside this file

from synthetic_data import write_synthetic_dataset  # noqa: E402

from push_planner.dataset.format import DatasetReader  # noqa: E402
from push_planner.dataset.transitions import build_transitions, make_simple_crop_fn  # noqa: E402

NUM_SEQUENCES = 40
SMALL_ENCODER = {"feature_dim": 32, "channels": [8, 16, 16, 16]}


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)  # the machine is shared; the suite budget assumes one thread


@pytest.fixture(scope="session")
def dataset_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("synthetic") / "data"
    write_synthetic_dataset(root, NUM_SEQUENCES, seed=1, shard_size=16)
    return root


@pytest.fixture(scope="session")
def transitions(dataset_dir):
    reader = DatasetReader(dataset_dir)
    return build_transitions(reader.load_all(), make_simple_crop_fn(reader.metadata))
