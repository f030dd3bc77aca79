"""Checkpoints: self-describing, plain-typed (weights_only=True), exact round trip."""
from __future__ import annotations

import pytest
import torch

from learning_support import SMALL_ENCODER

from push_planner.models.cap import CoarseActionPredictor
from push_planner.models.checkpoint import load_checkpoint, load_model, save_checkpoint
from push_planner.models.fde import ForwardDynamicsEstimator
from push_planner.models.inputs import (CAP_FIELDS, FDE_FIELDS, PPE_FIELDS, cap_batch, crops_tensor, fde_batch,
                                        fit_normalizer, ppe_sequences)
from push_planner.models.ppe import PhysicalPropertyEstimator


def outputs(model, kind, transitions, normalizer):
    """Model outputs on a few real samples, fed through the normaliser under test."""
    model.eval()
    with torch.no_grad():
        if kind == "cap":
            crops, pcom, _ = cap_batch(transitions, normalizer, slice(0, 6))
            mixture = model(crops_tensor(crops), pcom)
            return torch.cat([mixture.log_weights.flatten(), mixture.means.flatten(), mixture.sigmas.flatten()])
        if kind == "fde":
            return model(fde_batch(transitions, normalizer, slice(0, 6))[0])
        return model(ppe_sequences(transitions, normalizer, model)[0][:3])


@pytest.mark.parametrize("kind", ["cap", "fde", "ppe"])
def test_round_trip_reproduces_outputs_exactly(kind, transitions, tmp_path):
    torch.manual_seed(1)
    if kind == "cap":
        model, fields = CoarseActionPredictor(encoder=SMALL_ENCODER, num_components=3), CAP_FIELDS
    elif kind == "fde":
        model, fields = ForwardDynamicsEstimator(hidden=(16, 16)), FDE_FIELDS
    else:
        model, fields = PhysicalPropertyEstimator(encoder=SMALL_ENCODER, lstm_hidden=16), PPE_FIELDS
    normalizer = fit_normalizer(transitions, fields)
    path = save_checkpoint(tmp_path / f"{kind}.pt", model, normalizer, dataset_info={"path": "x", "n": 3},
                           metrics={"val": 1.5})
    raw = torch.load(path, weights_only=True)  # plain types only: no pickled classes
    assert raw["model_kind"] == kind and raw["model_config"] == model.config
    loaded, loaded_normalizer, info = load_model(path)
    assert info["metrics"] == {"val": 1.5} and info["dataset_info"]["n"] == 3 and info["code_version"]
    assert not loaded.training
    assert torch.equal(outputs(model, kind, transitions, normalizer),
                       outputs(loaded, kind, transitions, loaded_normalizer))


def test_bad_checkpoints_are_rejected(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_model(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="weights_only"):
        load_model(tmp_path / "junk.pt")
    torch.save({"weights": torch.zeros(1)}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not a push_planner.checkpoint"):
        load_checkpoint(tmp_path / "other.pt")
    with pytest.raises(TypeError, match="metrics.bad"):
        save_checkpoint(tmp_path / "x.pt", ForwardDynamicsEstimator(), fit_normalizer_stub(), metrics={"bad": object()})


def fit_normalizer_stub():
    from push_planner.models.normalization import Normalizer
    return Normalizer({"a": ([0.0], [1.0])})
