"""On-disk format of the push dataset: sharded `.npz` files, an index and a metadata file.

Layout of a dataset directory::

    metadata.json      schema_version, image_shape, camera, simulator params, seed,
                       code_version, shard_size, counts (sequences, states, pushes, shards)
    index.json         one entry per shard: file, sha256, sequence/state/push counts and
                       the global offsets of its first sequence, state and push
    shard_00000.npz    flat arrays of up to `shard_size` sequences (CSR style)

A sequence holds T pushes (3..8) and the T + 1 object states around them. Inside a shard
the per-state arrays of all its sequences are concatenated along axis 0, and so are the
per-push arrays; `state_offsets[i]:state_offsets[i+1]` (and likewise `push_offsets`) are
the rows of sequence i. Masks are stored as full-image bit-packed rows
(`np.packbits` of the flattened H x W mask), so a 57 000-sequence dataset stays a few GB.

Writing is crash-safe at shard granularity: a shard is written to a temporary file and
renamed into place (atomic on POSIX), then the index and metadata are rewritten the same
way. A writer reopened on an existing directory carries on after the last complete shard;
sequences that were still buffered in memory when a process died are lost, so a
collector should derive each sequence's seed from its global index and resume from
`DatasetWriter.num_sequences`.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pathlib
import re
import zipfile
from typing import Iterator, Mapping

import numpy as np

SCHEMA_VERSION = 1
METADATA_FILE = "metadata.json"
INDEX_FILE = "index.json"
SHARD_PATTERN = re.compile(r"^shard_(\d{5})\.npz$")
DEFAULT_SHARD_SIZE = 1000
MIN_PUSHES, MAX_PUSHES = 3, 8
# metadata.camera: the pinhole camera the masks were seen with (K 3x3 in pixels, image
# size, optical-frame pose in `table`); `transitions.camera_from_metadata` reads it.
CAMERA_KEYS = ("K", "width", "height", "position", "quaternion_xyzw")

# name -> (level, trailing shape, dtype). One table drives validation, writing and
# reading, so adding a field is a one-line change. "mask" is handled separately because
# it is stored bit-packed.
STATE_FIELDS = {
    "vcom": ((2,), np.float64),          # visual centre of mass, table frame (m)
    "area": ((), np.float64),            # mask area (m^2)
    "tracked_yaw": ((), np.float64),     # yaw tracked by perception (rad); NaN = not tracked
    "gt_pose": ((3,), np.float64),       # ground truth x, y, yaw of the geometric frame
}
PUSH_FIELDS = {
    "action": ((4,), np.float64),        # xs, ys, xe, ye of the pusher centre (m, table)
    "contact_point": ((2,), np.float64), # first contact of the pusher with the object (m)
    "normal": ((2,), np.float64),        # object surface normal at the contact (unit)
    "in_contact": ((), np.bool_),        # the pusher touched the object during the push
    "travel_before_contact": ((), np.float64),  # pusher travel before the contact (m)
}
SEQUENCE_FIELDS = {
    "shape_name": ((), np.str_),
    "scale": ((), np.float64),
    "aspect": ((), np.float64),
    "pcom_offset": ((2,), np.float64),   # physical COM in the object frame, rel. VCOM (m)
    "friction": ((), np.float64),
    "seed": ((), np.int64),
}
# Fields a collector may leave unmeasured (NaN); every other float must be finite.
MAY_BE_NAN = {"tracked_yaw"}
REQUIRED_METADATA = ("image_shape", "camera", "simulator", "seed", "code_version")


class DatasetError(ValueError):
    """A dataset directory is missing, corrupt, or of another schema version."""


@dataclasses.dataclass
class Sequence:
    """One recorded sequence: T pushes and the T + 1 states around them.

    State arrays have a leading axis of T + 1, push arrays of T. `mask` is the full
    image boolean mask (T + 1, H, W).
    """

    mask: np.ndarray
    vcom: np.ndarray
    area: np.ndarray
    tracked_yaw: np.ndarray
    gt_pose: np.ndarray
    action: np.ndarray
    contact_point: np.ndarray
    normal: np.ndarray
    in_contact: np.ndarray
    travel_before_contact: np.ndarray
    shape_name: str
    scale: float
    aspect: float
    pcom_offset: np.ndarray
    friction: float
    seed: int

    @property
    def num_pushes(self) -> int:
        return int(len(self.action))

    def validated(self, image_shape: tuple[int, int]) -> "Sequence":
        """A copy with canonical dtypes; raises ValueError naming the first bad field."""
        num_pushes = len(np.asarray(self.action))
        if not MIN_PUSHES <= num_pushes <= MAX_PUSHES:
            raise ValueError(
                f"Sequence.action: {num_pushes} pushes, allowed {MIN_PUSHES}..{MAX_PUSHES}")
        values = {}
        mask = np.asarray(self.mask)
        expected = (num_pushes + 1, *image_shape)
        if mask.shape != expected:
            raise ValueError(f"Sequence.mask: shape {mask.shape}, expected {expected} "
                             "(T + 1 states of the image shape in metadata)")
        values["mask"] = mask.astype(bool)
        for fields, leading in ((STATE_FIELDS, num_pushes + 1), (PUSH_FIELDS, num_pushes)):
            for name, (shape, dtype) in fields.items():
                array = np.asarray(getattr(self, name))
                if array.shape != (leading, *shape):
                    raise ValueError(f"Sequence.{name}: shape {array.shape}, "
                                     f"expected {(leading, *shape)}")
                if (dtype is not np.bool_ and name not in MAY_BE_NAN
                        and not np.all(np.isfinite(array))):
                    raise ValueError(f"Sequence.{name}: contains NaN or inf")
                values[name] = array.astype(dtype)
        for name, (shape, dtype) in SEQUENCE_FIELDS.items():
            array = np.asarray(getattr(self, name))
            if array.shape != shape:
                raise ValueError(f"Sequence.{name}: shape {array.shape}, expected {shape}")
            if dtype is np.str_:
                values[name] = str(array)
            elif shape:
                values[name] = array.astype(dtype)
            else:
                values[name] = dtype(array).item()
        return Sequence(**values)


# --------------------------------------------------------------------------- helpers


def _write_json_atomic(path: pathlib.Path, payload) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as handle:
        json.dump(payload, handle, indent=2, sort_keys=True)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def _read_json(path: pathlib.Path, what: str):
    if not path.is_file():
        raise DatasetError(f"{path.parent}: missing {path.name} ({what}); "
                           "not a dataset directory, or its writer never flushed a shard")
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle)
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DatasetError(f"{path}: corrupt {what}: {error}") from error


def _sha256(path: pathlib.Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _shard_name(number: int) -> str:
    return f"shard_{number:05d}.npz"


def _check_metadata(metadata: Mapping) -> dict:
    missing = [key for key in REQUIRED_METADATA if key not in metadata]
    if missing:
        raise ValueError(f"metadata: missing keys {missing}; required {list(REQUIRED_METADATA)}")
    shape = metadata["image_shape"]
    if (not isinstance(shape, (list, tuple)) or len(shape) != 2
            or not all(isinstance(v, int) and v > 0 for v in shape)):
        raise ValueError(f"metadata.image_shape: {shape!r}, expected [height, width] positive ints")
    camera = metadata["camera"]
    if not isinstance(camera, Mapping) or not set(CAMERA_KEYS) <= set(camera):
        raise ValueError("metadata.camera: expected the pinhole camera the masks were seen "
                         f"with, a dict with keys {list(CAMERA_KEYS)} (K row-major 3x3 in "
                         "pixels, optical-frame pose in `table`)")
    if np.asarray(camera["K"], dtype=float).shape != (3, 3):
        raise ValueError(f"metadata.camera.K: expected a 3x3 matrix, got {camera['K']!r}")
    if not isinstance(metadata["simulator"], Mapping):
        raise ValueError("metadata.simulator: expected a dict of simulator parameters")
    plain = json.loads(json.dumps(dict(metadata)))  # rejects non-JSON values early
    plain["image_shape"] = list(shape)
    return plain


def _pack_sequences(sequences: list[Sequence], image_shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """Concatenate sequences into the flat CSR arrays of one shard."""
    arrays: dict[str, np.ndarray] = {}
    masks = np.concatenate([s.mask for s in sequences]).reshape(-1, image_shape[0] * image_shape[1])
    arrays["mask_packed"] = np.packbits(masks, axis=1)
    for name in (*STATE_FIELDS, *PUSH_FIELDS):
        arrays[name] = np.concatenate([getattr(s, name) for s in sequences])
    for name, (_, dtype) in SEQUENCE_FIELDS.items():
        arrays[name] = np.asarray([getattr(s, name) for s in sequences], dtype=dtype)
    arrays["state_offsets"] = np.concatenate([[0], np.cumsum([s.num_pushes + 1 for s in sequences])]).astype(np.int64)
    arrays["push_offsets"] = np.concatenate([[0], np.cumsum([s.num_pushes for s in sequences])]).astype(np.int64)
    return arrays


# --------------------------------------------------------------------------- writer


class DatasetWriter:
    """Appends sequences to a dataset directory, one atomic shard per `shard_size` sequences.

    Use as a context manager (or call `close()`) so the last partial shard is flushed.
    Reopening an existing directory continues it: the metadata given must match the
    stored one (ignoring `counts`), or be None to adopt the stored metadata.
    """

    def __init__(self, root, metadata: Mapping | None = None, shard_size: int = DEFAULT_SHARD_SIZE):
        if shard_size < 1:
            raise ValueError(f"shard_size: {shard_size}, must be >= 1")
        self.root = pathlib.Path(root)
        self.shard_size = int(shard_size)
        self._buffer: list[Sequence] = []
        if (self.root / METADATA_FILE).exists():
            self._open_existing(metadata)
        else:
            if metadata is None:
                raise ValueError(f"{self.root}: no dataset there yet; metadata is required to create one")
            self.metadata = _check_metadata(metadata)
            self.metadata.update(schema_version=SCHEMA_VERSION, shard_size=self.shard_size)
            self.root.mkdir(parents=True, exist_ok=True)
            self._index: list[dict] = []
            self._write_index_and_metadata()
        self.image_shape = tuple(self.metadata["image_shape"])

    # -- reopening

    def _open_existing(self, metadata: Mapping | None) -> None:
        stored = _read_json(self.root / METADATA_FILE, "metadata")
        if stored.get("schema_version") != SCHEMA_VERSION:
            raise DatasetError(f"{self.root}: schema_version {stored.get('schema_version')}, "
                               f"this code writes {SCHEMA_VERSION}")
        if metadata is not None:
            given = _check_metadata(metadata)
            mismatched = sorted(key for key in given if key != "counts" and given[key] != stored.get(key))
            if mismatched:
                raise ValueError(f"{self.root}: metadata differs from the stored dataset in {mismatched}")
        self.metadata = stored
        self._index = _read_json(self.root / INDEX_FILE, "index")
        for leftover in self.root.glob("*.tmp"):
            leftover.unlink()  # a shard or index write that died before its rename
        self._adopt_unindexed_shards()

    def _adopt_unindexed_shards(self) -> None:
        """Index shards that were renamed into place before a crash hit the index update.

        The rename is atomic, so such a shard is complete; verify it loads, then index it.
        """
        indexed = {entry["file"] for entry in self._index}
        on_disk = sorted(p.name for p in self.root.iterdir() if SHARD_PATTERN.match(p.name))
        expected_next = _shard_name(len(self._index))
        for name in on_disk:
            if name in indexed:
                continue
            if name != expected_next:
                raise DatasetError(f"{self.root}: unexpected shard {name}; the index ends before "
                                   f"{expected_next}")
            with np.load(self.root / name, allow_pickle=False) as shard:
                counts = (len(shard["state_offsets"]) - 1, int(shard["state_offsets"][-1]),
                          int(shard["push_offsets"][-1]))
            self._index.append(self._index_entry(name, *counts))
            expected_next = _shard_name(len(self._index))
        self._write_index_and_metadata()

    # -- bookkeeping

    @property
    def num_sequences(self) -> int:
        """Sequences written to complete shards (what survives a crash)."""
        return sum(entry["num_sequences"] for entry in self._index)

    @property
    def num_shards(self) -> int:
        return len(self._index)

    @property
    def shard_files(self) -> list[str]:
        return [entry["file"] for entry in self._index]

    def _index_entry(self, name: str, num_sequences: int, num_states: int, num_pushes: int) -> dict:
        last = self._index[-1] if self._index else None
        offsets = ((last["sequence_offset"] + last["num_sequences"], last["state_offset"] + last["num_states"],
                    last["push_offset"] + last["num_pushes"]) if last else (0, 0, 0))
        return {"file": name, "sha256": _sha256(self.root / name), "num_sequences": num_sequences,
                "num_states": num_states, "num_pushes": num_pushes, "sequence_offset": offsets[0],
                "state_offset": offsets[1], "push_offset": offsets[2]}

    def _write_index_and_metadata(self) -> None:
        _write_json_atomic(self.root / INDEX_FILE, self._index)
        self.metadata["counts"] = {
            "sequences": self.num_sequences,
            "states": sum(e["num_states"] for e in self._index),
            "pushes": sum(e["num_pushes"] for e in self._index),
            "shards": len(self._index),
        }
        _write_json_atomic(self.root / METADATA_FILE, self.metadata)

    # -- writing

    def append(self, sequence: Sequence) -> None:
        """Validate and buffer one sequence; writes a shard when `shard_size` are buffered."""
        self._buffer.append(sequence.validated(self.image_shape))
        if len(self._buffer) >= self.shard_size:
            self.flush()

    def flush(self) -> None:
        """Write the buffered sequences (if any) as the next shard."""
        if not self._buffer:
            return
        name = _shard_name(len(self._index))
        arrays = _pack_sequences(self._buffer, self.image_shape)
        tmp = self.root / (name + ".tmp")
        with open(tmp, "wb") as handle:  # a file object, so numpy does not append ".npz"
            np.savez_compressed(handle, **arrays)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, self.root / name)
        self._index.append(self._index_entry(name, len(self._buffer), len(arrays["vcom"]), len(arrays["action"])))
        self._write_index_and_metadata()
        self._buffer = []

    def close(self) -> None:
        self.flush()

    def __enter__(self) -> "DatasetWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        # Flush on a clean exit only: after an exception the buffer may be half-built.
        if exc_type is None:
            self.close()


# --------------------------------------------------------------------------- reader


@dataclasses.dataclass
class DatasetArrays:
    """Every shard concatenated: flat per-state / per-push / per-sequence arrays.

    `state_offsets` and `push_offsets` have length num_sequences + 1 and index the flat
    arrays globally. Masks stay bit-packed (`mask_packed`, one row per state); use
    `masks(state_rows)` to unpack the rows you need.
    """

    image_shape: tuple[int, int]
    fields: dict[str, np.ndarray]

    def __getattr__(self, name):
        try:
            return self.__dict__["fields"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __len__(self) -> int:
        return len(self.fields["state_offsets"]) - 1

    def masks(self, state_rows) -> np.ndarray:
        rows = self.fields["mask_packed"][state_rows]
        height, width = self.image_shape
        flat = np.unpackbits(rows, axis=-1, count=height * width)
        return flat.reshape(*rows.shape[:-1], height, width).astype(bool)

    def sequence(self, i: int) -> Sequence:
        """Sequence i as a `Sequence` (masks unpacked)."""
        if not 0 <= i < len(self):
            raise IndexError(f"sequence index {i} out of range 0..{len(self) - 1}")
        s0, s1 = self.state_offsets[i], self.state_offsets[i + 1]
        p0, p1 = self.push_offsets[i], self.push_offsets[i + 1]
        values = {"mask": self.masks(slice(s0, s1))}
        values.update({name: self.fields[name][s0:s1] for name in STATE_FIELDS})
        values.update({name: self.fields[name][p0:p1] for name in PUSH_FIELDS})
        for name, (shape, _) in SEQUENCE_FIELDS.items():
            value = self.fields[name][i]
            values[name] = value if shape else value.item()
        return Sequence(**values)


class DatasetReader:
    """Reads a dataset directory written by `DatasetWriter`.

    Validation is eager for the small files (metadata, index, shard presence) and lazy
    for shard contents: a shard is checksummed and loaded the first time it is used.
    """

    def __init__(self, root, verify_checksums: bool = True):
        self.root = pathlib.Path(root)
        if not self.root.is_dir():
            raise DatasetError(f"{self.root}: dataset directory does not exist")
        self.metadata = _read_json(self.root / METADATA_FILE, "metadata")
        version = self.metadata.get("schema_version")
        if version != SCHEMA_VERSION:
            raise DatasetError(f"{self.root}: schema_version {version!r}, this code reads {SCHEMA_VERSION}")
        self.index = _read_json(self.root / INDEX_FILE, "index")
        if not isinstance(self.index, list):
            raise DatasetError(f"{self.root / INDEX_FILE}: expected a list of shard entries")
        for entry in self.index:
            if not (self.root / entry["file"]).is_file():
                raise DatasetError(f"{self.root}: shard {entry['file']} is listed in the index but missing")
        self.image_shape = tuple(self.metadata["image_shape"])
        self.verify_checksums = verify_checksums
        self._cache: tuple[int, DatasetArrays] | None = None
        self._starts = np.array([e["sequence_offset"] for e in self.index] + [len(self)], dtype=np.int64)

    def __len__(self) -> int:
        return sum(entry["num_sequences"] for entry in self.index)

    def load_shard(self, number: int) -> DatasetArrays:
        """One shard's arrays, offsets local to the shard."""
        entry = self.index[number]
        path = self.root / entry["file"]
        if self.verify_checksums and _sha256(path) != entry["sha256"]:
            raise DatasetError(f"{path}: checksum mismatch; the shard is corrupt or was rewritten")
        try:
            with np.load(path, allow_pickle=False) as shard:
                fields = {key: shard[key] for key in shard.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
            raise DatasetError(f"{path}: cannot be read: {error}") from error
        if len(fields.get("state_offsets", [])) - 1 != entry["num_sequences"]:
            raise DatasetError(f"{path}: holds a different number of sequences than the index says")
        return DatasetArrays(self.image_shape, fields)

    def _shard(self, number: int) -> DatasetArrays:
        if self._cache is None or self._cache[0] != number:
            self._cache = (number, self.load_shard(number))
        return self._cache[1]

    def __getitem__(self, i: int) -> Sequence:
        if not 0 <= i < len(self):
            raise IndexError(f"sequence index {i} out of range 0..{len(self) - 1}")
        number = int(np.searchsorted(self._starts, i, side="right") - 1)
        return self._shard(number).sequence(i - self.index[number]["sequence_offset"])

    def __iter__(self) -> Iterator[Sequence]:
        for number in range(len(self.index)):
            shard = self._shard(number)
            for i in range(len(shard)):
                yield shard.sequence(i)

    def load_all(self) -> DatasetArrays:
        """Every shard concatenated into one `DatasetArrays` with global offsets."""
        if not self.index:
            raise DatasetError(f"{self.root}: the dataset holds no shards")
        shards = [self.load_shard(n) for n in range(len(self.index))]
        fields = {}
        for key in shards[0].fields:
            if key in ("state_offsets", "push_offsets"):
                parts, base = [np.zeros(1, np.int64)], 0
                for shard in shards:
                    parts.append(shard.fields[key][1:] + base)
                    base += int(shard.fields[key][-1])
                fields[key] = np.concatenate(parts)
            else:
                fields[key] = np.concatenate([shard.fields[key] for shard in shards])
        return DatasetArrays(self.image_shape, fields)

    def split(self, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """Sequence indices (train, val), split by whole sequence, reproducible from `seed`.

        Whole sequences are held out so that no validation push shares an object, a PCOM
        or a trajectory with a training push.
        """
        if not 0.0 < val_fraction < 1.0:
            raise ValueError(f"val_fraction: {val_fraction}, allowed (0, 1) exclusive")
        count = len(self)
        if count < 2:
            raise ValueError(f"{self.root}: {count} sequences; a train/val split needs at least 2")
        order = np.random.default_rng(seed).permutation(count)
        num_val = min(max(1, int(round(val_fraction * count))), count - 1)
        return np.sort(order[num_val:]), np.sort(order[:num_val])
