"""Dataset -> train/validation transitions, shared by the three trainers."""
from __future__ import annotations

import pathlib

from push_planner.dataset.format import DatasetReader
from push_planner.dataset.transitions import CropFn, TransitionSet, build_transitions, make_simple_crop_fn


def load_split_transitions(data_dir, val_fraction: float, seed: int,
                           crop_fn: CropFn | None = None) -> tuple[TransitionSet, TransitionSet, dict]:
    """(train, val, dataset_info) with whole sequences held out for validation.

    crop_fn defaults to `simple_crop` on the dataset's camera metadata until perception's
    crop function is wired in; pass the same function the planner and PPE node will use.
    """
    reader = DatasetReader(data_dir)
    train_ids, val_ids = reader.split(val_fraction, seed)
    arrays = reader.load_all()
    crop_fn = crop_fn or make_simple_crop_fn(reader.metadata)
    train = build_transitions(arrays, crop_fn, train_ids)
    val = build_transitions(arrays, crop_fn, val_ids)
    info = {"path": str(pathlib.Path(data_dir).resolve()), "dataset_code_version": reader.metadata.get("code_version"),
            "dataset_seed": reader.metadata.get("seed"), "counts": reader.metadata.get("counts", {}),
            "split_seed": seed, "val_fraction": val_fraction, "train_sequences": len(train_ids),
            "val_sequences": len(val_ids), "train_pushes": len(train), "val_pushes": len(val),
            "crop_fn": getattr(getattr(crop_fn, "func", crop_fn), "__name__", type(crop_fn).__name__)}
    return train, val, info
