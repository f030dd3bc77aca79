"""Self-describing checkpoints: one file rebuilds a model with nothing else at hand.

A checkpoint is a dict of tensors and plain Python values only, so it loads with
`torch.load(path, weights_only=True)` (no pickled classes, no code execution):

    format, format_version   "push_planner.checkpoint", FORMAT_VERSION
    model_kind               "cap" | "fde" | "ppe" (the key of MODEL_CLASSES)
    model_config             constructor kwargs of that class (its `config`)
    model_state_dict         weights
    normalizer               Normalizer.state_dict()
    dataset_info             where the data came from (path, counts, split, seed, ...)
    code_version             push_planner.version.code_version() at save time
    metrics                  training / validation numbers
    extra                    anything else plain (e.g. the CAP checkpoint a PPE reused)
"""
from __future__ import annotations

import os
import pathlib
from typing import Mapping

import numpy as np
import torch
from torch import nn

from push_planner.models.cap import CoarseActionPredictor
from push_planner.models.fde import ForwardDynamicsEstimator
from push_planner.models.normalization import Normalizer
from push_planner.models.ppe import PhysicalPropertyEstimator
from push_planner.version import code_version

FORMAT = "push_planner.checkpoint"
FORMAT_VERSION = 1
MODEL_CLASSES = {cls.kind: cls for cls in (CoarseActionPredictor, ForwardDynamicsEstimator, PhysicalPropertyEstimator)}


def to_plain(value, where: str = "value"):
    """Convert numpy scalars/arrays and tuples to plain Python; reject anything weights_only can't load."""
    if isinstance(value, Mapping):
        return {str(k): to_plain(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, pathlib.PurePath):
        return str(value)
    if value is None or isinstance(value, (bool, int, float, str, torch.Tensor)):
        return value
    raise TypeError(f"checkpoint {where}: {type(value).__name__} cannot be stored; use plain types or tensors")


def build_model(kind: str, config: Mapping) -> nn.Module:
    """A fresh model of `kind` from its config dict."""
    if kind not in MODEL_CLASSES:
        raise ValueError(f"model_kind: {kind!r}, known {sorted(MODEL_CLASSES)}")
    return MODEL_CLASSES[kind](**config)


def save_checkpoint(path, model: nn.Module, normalizer: Normalizer, *, dataset_info: Mapping | None = None,
                    metrics: Mapping | None = None, extra: Mapping | None = None) -> pathlib.Path:
    """Write `model` (CAP, FDE or PPE) and its normaliser atomically (tmp file + rename)."""
    kind = getattr(model, "kind", None)
    if kind not in MODEL_CLASSES or not isinstance(model, MODEL_CLASSES[kind]):
        raise ValueError(f"save_checkpoint: unsupported model {type(model).__name__}; known {sorted(MODEL_CLASSES)}")
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "model_kind": kind,
        "model_config": to_plain(model.config, "model_config"),
        "model_state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "normalizer": normalizer.state_dict(),
        "dataset_info": to_plain(dataset_info or {}, "dataset_info"),
        "code_version": code_version(),
        "metrics": to_plain(metrics or {}, "metrics"),
        "extra": to_plain(extra or {}, "extra"),
    }
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(path, map_location="cpu") -> dict:
    """The raw checkpoint dict, validated; loaded with weights_only=True."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path}: no such file")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as error:  # torch raises several types (UnpicklingError, RuntimeError, EOFError)
        raise ValueError(f"checkpoint {path}: cannot be loaded with weights_only=True: {error}") from error
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"checkpoint {path}: not a {FORMAT} file")
    if payload.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"checkpoint {path}: format_version {payload.get('format_version')}, "
                         f"this code reads {FORMAT_VERSION}")
    return payload


def load_model(path, map_location="cpu") -> tuple[nn.Module, Normalizer, dict]:
    """(model in eval mode, its Normalizer, info) from a checkpoint file.

    info holds model_kind, model_config, dataset_info, code_version, metrics and extra.
    """
    payload = load_checkpoint(path, map_location)
    model = build_model(payload["model_kind"], payload["model_config"])
    model.load_state_dict(payload["model_state_dict"])
    model.eval()
    normalizer = Normalizer.from_state_dict(payload["normalizer"])
    info = {key: payload[key] for key in ("model_kind", "model_config", "dataset_info", "code_version",
                                          "metrics", "extra")}
    return model, normalizer, info
