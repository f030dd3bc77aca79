"""Dataset -> train/validation transitions, shared by the three trainers."""
from __future__ import annotations

import pathlib

from push_learning.dataset.format import DatasetReader
from push_learning.dataset.transitions import MaskPairCrop, TransitionSet, build_transitions, make_crop_fn, mask_plane


def load_split_transitions(data_dir, val_fraction: float, seed: int,
                           crop_fn: MaskPairCrop | None = None,
                           with_crops: bool = True,
                           with_footprint: bool = False) -> tuple[TransitionSet, TransitionSet, dict]:
    """(train, val, dataset_info) with whole sequences held out for validation.

    crop_fn defaults to `make_crop_fn(metadata)` (the dataset's camera, the standard
    window). It must be a `MaskPairCrop`, not any callable: dataset_info['crop'] records
    its config so the planner and the PPE node rebuild the same crop at run time with
    `crop_fn_for_camera(camera, dataset_info['crop'])`. `with_crops=False` (FDE, which
    sees no masks) skips cutting them: minutes on the paper-scale dataset.
    `with_footprint` fills the masks' second moments (an FDE with footprint inputs).
    """
    reader = DatasetReader(data_dir)
    if not with_crops:
        crop_fn = None
    elif crop_fn is None:
        crop_fn = make_crop_fn(reader.metadata)
    elif not isinstance(crop_fn, MaskPairCrop):
        raise TypeError(f"crop_fn: expected a MaskPairCrop (e.g. make_crop_fn(metadata, width_m=...)), got "
                        f"{type(crop_fn).__name__}; a checkpoint must record the crop it was trained with")
    train_ids, val_ids = reader.split(val_fraction, seed)
    arrays = reader.load_all()
    plane = mask_plane(reader.metadata) if with_footprint else None
    train = build_transitions(arrays, crop_fn, train_ids, plane)
    val = build_transitions(arrays, crop_fn, val_ids, plane)
    info = {"path": str(pathlib.Path(data_dir).resolve()), "dataset_code_version": reader.metadata.get("code_version"),
            "dataset_seed": reader.metadata.get("seed"), "counts": reader.metadata.get("counts", {}),
            "split_seed": seed, "val_fraction": val_fraction, "train_sequences": len(train_ids),
            "val_sequences": len(val_ids), "train_pushes": len(train), "val_pushes": len(val),
            "crop": crop_fn.config if crop_fn is not None else None,
            # The ranges of a domain-randomised dataset (None: one world, the paper's), so
            # that a checkpoint says what its data was without the dataset at hand.
            "randomisation": reader.metadata.get("collection", {}).get("randomisation")}
    return train, val, info
