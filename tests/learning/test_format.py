"""Dataset format on collected sequences: round trip, resumability after a crash, clear errors."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from learning_support import write_sequences

from push_learning.dataset.format import (INDEX_FILE, METADATA_FILE, DatasetError, DatasetReader, DatasetWriter,
                                         PUSH_FIELDS, SEQUENCE_FIELDS, STATE_FIELDS)


def assert_same_sequence(a, b):
    np.testing.assert_array_equal(a.mask, b.mask)
    for name in (*STATE_FIELDS, *PUSH_FIELDS, *SEQUENCE_FIELDS):
        np.testing.assert_array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)), err_msg=name)


def test_round_trip_over_several_shards(sequences, fresh_metadata, tmp_path):
    expected = sequences[:7]
    write_sequences(tmp_path / "d", expected, fresh_metadata, shard_size=3)
    reader = DatasetReader(tmp_path / "d")
    assert len(reader) == 7 and len(reader.index) == 3  # 3 + 3 + 1
    for original, stored in zip(expected, reader, strict=True):
        assert_same_sequence(original, stored)
    assert_same_sequence(expected[4], reader[4])  # random access into the middle shard
    arrays = reader.load_all()
    assert len(arrays) == 7 and arrays.state_offsets[-1] == len(arrays.vcom) == reader.metadata["counts"]["states"]
    assert arrays.push_offsets[-1] == sum(s.num_pushes for s in expected) == reader.metadata["counts"]["pushes"]
    assert_same_sequence(expected[5], arrays.sequence(5))
    assert reader.metadata["schema_version"] == 1 and reader.metadata["seed"] == fresh_metadata["seed"]
    assert reader.metadata["camera"] == fresh_metadata["camera"]


def test_split_is_by_whole_sequence_and_seeded(reader):
    count = len(reader)
    train, val = reader.split(0.3, seed=5)
    assert len(val) == round(0.3 * count) and len(np.intersect1d(train, val)) == 0
    np.testing.assert_array_equal(np.sort(np.concatenate([train, val])), np.arange(count))
    again_train, again_val = reader.split(0.3, seed=5)
    np.testing.assert_array_equal(val, again_val)
    assert not np.array_equal(val, reader.split(0.3, seed=6)[1])
    with pytest.raises(ValueError, match="val_fraction"):
        reader.split(1.0, seed=0)


def test_writer_resumes_after_crash(sequences, fresh_metadata, tmp_path):
    root = tmp_path / "d"
    writer = DatasetWriter(root, fresh_metadata, shard_size=2)
    for sequence in sequences[:5]:
        writer.append(sequence)
    # Simulated crash: 2 shards flushed, the 5th sequence lost in the buffer, a dangling
    # temp file, and a complete shard renamed into place whose index update never happened.
    assert writer.num_sequences == 4
    (root / "shard_00002.npz.tmp").write_bytes(b"half a shard")
    index = json.loads((root / INDEX_FILE).read_text())
    (root / INDEX_FILE).write_text(json.dumps(index[:1]))
    resumed = DatasetWriter(root, fresh_metadata, shard_size=2)
    assert resumed.num_sequences == 4 and resumed.shard_files == ["shard_00000.npz", "shard_00001.npz"]
    assert not list(root.glob("*.tmp"))
    for sequence in sequences[resumed.num_sequences:7]:
        resumed.append(sequence)
    resumed.close()
    reader = DatasetReader(root)
    assert len(reader) == 7 and reader.metadata["counts"]["sequences"] == 7
    for original, stored in zip(sequences[:7], reader, strict=True):
        assert_same_sequence(original, stored)


def test_reopen_rejects_other_metadata(sequences, fresh_metadata, tmp_path):
    write_sequences(tmp_path / "d", sequences[:1], fresh_metadata, shard_size=1)
    with pytest.raises(ValueError, match="seed"):
        DatasetWriter(tmp_path / "d", {**fresh_metadata, "seed": 99})
    assert DatasetWriter(tmp_path / "d", fresh_metadata).num_sequences == 1  # the same metadata reopens


def test_bad_directories_give_clear_errors(sequences, fresh_metadata, tmp_path):
    with pytest.raises(DatasetError, match="does not exist"):
        DatasetReader(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="metadata.json"):
        DatasetReader(tmp_path / "empty")

    write_sequences(tmp_path / "d", sequences[:3], fresh_metadata, shard_size=2)
    shard = tmp_path / "d" / "shard_00000.npz"
    shard.write_bytes(shard.read_bytes()[:100])  # truncated
    with pytest.raises(DatasetError, match="shard_00000.npz"):
        list(DatasetReader(tmp_path / "d"))
    with pytest.raises(DatasetError, match="cannot be read"):
        DatasetReader(tmp_path / "d", verify_checksums=False).load_all()

    (tmp_path / "d" / "shard_00001.npz").unlink()
    with pytest.raises(DatasetError, match="missing"):
        DatasetReader(tmp_path / "d")

    meta_path = tmp_path / "d" / METADATA_FILE
    meta = json.loads(meta_path.read_text())
    meta["schema_version"] = 999
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="schema_version"):
        DatasetReader(tmp_path / "d")
    meta_path.write_text("{not json")
    with pytest.raises(DatasetError, match="corrupt"):
        DatasetReader(tmp_path / "d")


def test_bad_sequences_and_metadata_are_rejected(sequences, fresh_metadata, tmp_path):
    with pytest.raises(ValueError, match="image_shape"):
        DatasetWriter(tmp_path / "x", {**fresh_metadata, "image_shape": [0, 5]})
    # The old stand-in camera (a constant metres-per-pixel grid) is not a pinhole camera.
    with pytest.raises(ValueError, match="metadata.camera"):
        DatasetWriter(tmp_path / "y", {**fresh_metadata, "camera": {"metres_per_pixel": 0.004, "origin_xy": [0, 0]}})
    writer = DatasetWriter(tmp_path / "d", fresh_metadata)
    sequence = sequences[0]
    with pytest.raises(ValueError, match="Sequence.vcom"):
        writer.append(dataclasses.replace(sequence, vcom=sequence.vcom[:-1]))
    with pytest.raises(ValueError, match="pushes, allowed 3..8"):
        writer.append(dataclasses.replace(sequence, action=sequence.action[:2]))
    with pytest.raises(ValueError, match="Sequence.mask"):
        writer.append(dataclasses.replace(sequence, mask=sequence.mask[:, :-1]))
