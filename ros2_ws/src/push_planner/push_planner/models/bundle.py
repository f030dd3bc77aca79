"""The three trained models the planner needs, loaded together with their normalisers.

`load_bundle()` with no argument loads the shipped weights (share/push_planner/weights
of the installed package, or the source tree's weights/ folder); a directory holding
cap.pt, fde.pt and ppe.pt, or explicit paths, load others.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib

from push_planner.models.checkpoint import load_model

WEIGHT_FILES = {'cap': 'cap.pt', 'fde': 'fde.pt', 'ppe': 'ppe.pt'}


@dataclasses.dataclass
class LoadedModel:
    model: object
    normalizer: object
    info: dict


@dataclasses.dataclass
class ModelBundle:
    cap: LoadedModel
    fde: LoadedModel
    ppe: LoadedModel

    @property
    def crop_config(self):
        """How CAP's crops were cut (PPE shares CAP's encoder and therefore its crops)."""
        return self.cap.info['dataset_info']['crop']


def default_weights_dir() -> pathlib.Path:
    """Where the shipped weights are: the installed share/ folder, else the source tree."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            installed = pathlib.Path(get_package_share_directory('push_planner')) / 'weights'
            if installed.is_dir():
                return installed
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return pathlib.Path(__file__).resolve().parents[2] / 'weights'


def load_bundle(weights_dir=None, cap=None, fde=None, ppe=None) -> ModelBundle:
    """Load CAP, FDE and PPE: each from its explicit path, else from `weights_dir`."""
    directory = pathlib.Path(weights_dir) if weights_dir else default_weights_dir()
    paths = {kind: pathlib.Path(given) if given else directory / WEIGHT_FILES[kind]
             for kind, given in (('cap', cap), ('fde', fde), ('ppe', ppe))}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise FileNotFoundError(f'model weights not found: {", ".join(missing)} '
                                '(train them with the commands in the README, or pass their paths)')
    loaded = {}
    for kind, path in paths.items():
        model, normalizer, info = load_model(path)
        if info['model_kind'] != kind:
            raise ValueError(f'{path}: holds a {info["model_kind"]} model, expected {kind}')
        info['path'] = os.fspath(path)
        loaded[kind] = LoadedModel(model, normalizer, info)
    return ModelBundle(**loaded)
