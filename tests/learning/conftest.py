"""Fixtures for the learning tests: a small dataset made by the REAL collector.

`push_learning.dataset.collect.collect` runs PyBullet and perception exactly as the paper
dataset does, only for `NUM_SLOTS` sequence slots (~1 s per 40 on one core), so every
learning test sees the masks, camera metadata and push statistics the trainers will.
"""
from __future__ import annotations

import pytest
import torch

from push_learning.dataset.collect import collect
from push_learning.dataset.format import DatasetReader
from push_learning.dataset.transitions import build_transitions, make_crop_fn

from learning_support import COLLECT_SEED, COLLECT_SHARD_SIZE, NUM_SLOTS, WRITER_KEYS


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)  # the machine is shared; the suite budget assumes one thread


@pytest.fixture(scope="session")
def dataset_dir(tmp_path_factory):
    """A collected dataset, shared by the whole session: treat it as read-only."""
    root = tmp_path_factory.mktemp("collected") / "data"
    collect(root, sequences=NUM_SLOTS, seed=COLLECT_SEED, processes=1, shard_size=COLLECT_SHARD_SIZE,
            progress=False)
    return root


@pytest.fixture(scope="session")
def reader(dataset_dir):
    return DatasetReader(dataset_dir)


@pytest.fixture(scope="session")
def sequences(reader):
    """Every stored sequence, in order (a list: tests may index and slice it)."""
    return list(reader)


@pytest.fixture
def fresh_metadata(reader):
    """The collected dataset's metadata, as given to `DatasetWriter` to start a new dataset."""
    return {key: value for key, value in reader.metadata.items() if key not in WRITER_KEYS}


@pytest.fixture(scope="session")
def transitions(reader):
    return build_transitions(reader.load_all(), make_crop_fn(reader.metadata))

