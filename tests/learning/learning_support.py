"""Constants and helpers shared by the learning tests (conftest.py holds the fixtures).

Test modules import from here, not from conftest: several test folders have a
conftest.py, and only one module of that name can be imported.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np

from push_learning.dataset.format import DatasetReader, DatasetWriter

NUM_SLOTS = 80          # sequence slots collected; a failed slot stores nothing
COLLECT_SEED = 1
COLLECT_SHARD_SIZE = 16  # several shards, so readers cross shard boundaries
SMALL_ENCODER = {"feature_dim": 32, "channels": [8, 16, 16, 16]}
# Keys the writer manages itself; drop them to start a new dataset from stored metadata.
WRITER_KEYS = ("schema_version", "shard_size", "counts")


def write_sequences(root, sequences, metadata, shard_size) -> None:
    """Write `sequences` (copies, so the session's list stays untouched) as a new dataset."""
    with DatasetWriter(root, metadata, shard_size=shard_size) as writer:
        for sequence in sequences:
            writer.append(dataclasses.replace(sequence))


def stored(root):
    """Every array of a dataset (masks still bit-packed), for exact comparisons."""
    return DatasetReader(root).load_all().fields


def assert_same_data(a, b):
    assert sorted(a) == sorted(b)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def reflowed(path) -> str:
    """A prose file's text with every run of whitespace one space, so a typed sentence is
    found whatever its line breaks."""
    return ' '.join(pathlib.Path(path).read_text().split())


def cell_trials(path) -> list[dict]:
    """The trials of a result cell file."""
    return json.loads(pathlib.Path(path).read_text())['trials']


def cell_successes(path) -> int:
    return sum(trial['success'] for trial in cell_trials(path))


def successes_by_shape(trials) -> dict:
    """{shape: successes} of a cell's trials."""
    counts = {}
    for trial in trials:
        counts[trial['shape']] = counts.get(trial['shape'], 0) + trial['success']
    return counts
