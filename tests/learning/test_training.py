"""Stage level: the three CLIs train on a collected dataset, PPE reuses CAP's frozen encoder,
the checkpoints carry held-out metrics in physical units and the crop to rebuild at run time."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from learning_support import SMALL_ENCODER

from push_learning.dataset.transitions import (build_transitions, camera_from_metadata, crop_fn_for_camera,
                                               make_crop_fn, mask_plane)
from push_learning.metrics import fde_pcom_vs_vcom
from push_planner.models.checkpoint import load_model
from push_planner.models.inputs import fde_batch, fde_predict, fde_values
from push_learning.training.data import load_split_transitions
from push_learning.training import train_cap, train_fde, train_ppe
from push_learning.training.loop import TrainConfig

COMMON = ["--epochs", "2", "--max-steps", "6", "--threads", "1", "--val-fraction", "0.25", "--no-progress"]


def test_cap_then_ppe_then_fde(dataset_dir, reader, transitions, tmp_path):
    cap_path, ppe_path, fde_path = tmp_path / "cap.pt", tmp_path / "ppe.pt", tmp_path / "fde.pt"
    train_cap.train_cap(dataset_dir, cap_path, TrainConfig(epochs=2, max_steps=4, batch_size=32, progress=False),
                        val_fraction=0.25, model_config={"encoder": SMALL_ENCODER, "num_components": 4})
    cap, _, cap_info = load_model(cap_path)
    assert math.isfinite(cap_info["metrics"]["validation"]["nll_normalised"])
    assert cap_info["dataset_info"]["val_sequences"] == round(0.25 * len(reader))
    assert cap_info["dataset_info"]["train_pushes"] + cap_info["dataset_info"]["val_pushes"] == len(transitions)
    # The checkpoint alone (plus a camera) rebuilds the crop CAP was trained with.
    crop_config = cap_info["dataset_info"]["crop"]
    assert crop_config == make_crop_fn(reader.metadata).config
    rebuilt = crop_fn_for_camera(camera_from_metadata(reader.metadata["camera"]), crop_config)
    first = reader[0]
    assert abs(rebuilt(first.mask[0], first.mask[1], first.vcom[0]) - transitions.crops_as_float(0)).max() <= 0.5 / 255 + 1e-6

    result = train_ppe.main(["--data", str(dataset_dir), "--cap", str(cap_path), "--out", str(ppe_path), *COMMON])
    assert result.steps >= 1
    ppe, _, ppe_info = load_model(ppe_path)
    by_step = ppe_info["metrics"]["validation"]["pcom_mm_by_interaction"]
    assert len(by_step) <= 8 and all(math.isfinite(v) for v in by_step[:3])
    for (name, a), b in zip(cap.encoder.state_dict().items(), ppe.encoder.state_dict().values()):
        assert torch.equal(a, b), name  # the CAP encoder, unchanged by PPE training

    train_fde.main(["--data", str(dataset_dir), "--out", str(fde_path), *COMMON])
    fde, normalizer, fde_info = load_model(fde_path)
    assert fde_info["metrics"]["train_config"]["batch_size"] == 200  # paper default
    errors = fde_pcom_vs_vcom(fde, normalizer, transitions)
    assert set(errors) == {"pcom", "vcom"} and errors["pcom"]["position_mm_mean"] > 0


def test_ppe_retrained_on_the_encoder_of_a_ppe_checkpoint(dataset_dir, tmp_path):
    """`--cap PPE.pt`: a PPE retrained on another PPE's frozen encoder (the shipped PPE's
    is an earlier CAP's), byte for byte; a checkpoint of another kind is refused."""
    cap_path, first, second = tmp_path / "cap.pt", tmp_path / "first.pt", tmp_path / "second.pt"
    train_cap.train_cap(dataset_dir, cap_path, TrainConfig(epochs=1, max_steps=2, batch_size=32, progress=False),
                        val_fraction=0.25, model_config={"encoder": SMALL_ENCODER, "num_components": 2})
    train_ppe.main(["--data", str(dataset_dir), "--cap", str(cap_path), "--out", str(first), *COMMON])
    train_ppe.main(["--data", str(dataset_dir), "--cap", str(first), "--out", str(second), *COMMON])
    source, _, _ = load_model(first)
    retrained, _, info = load_model(second)
    assert info["model_config"]["encoder"] == source.config["encoder"]
    for (name, a), b in zip(source.encoder.state_dict().items(), retrained.encoder.state_dict().values()):
        assert torch.equal(a, b), name
    train_fde.main(["--data", str(dataset_dir), "--out", str(tmp_path / "fde.pt"), *COMMON])
    with pytest.raises(ValueError, match="expected 'cap'"):
        train_ppe.main(["--data", str(dataset_dir), "--cap", str(tmp_path / "fde.pt"), "--out", str(tmp_path / "x.pt"),
                        *COMMON])


def test_early_stopping_and_argument_errors(dataset_dir, tmp_path):
    # min_delta so large that only the first epoch counts as an improvement: stop after 1 + patience.
    config = TrainConfig(epochs=50, patience=2, batch_size=200, min_delta=1e3, progress=False)
    result = train_fde.train_fde(dataset_dir, tmp_path / "f.pt", config)
    assert result.stopped_early and result.epochs_run == 3 and result.best_epoch == 0
    with pytest.raises(ValueError, match="patience"):
        TrainConfig(patience=0)
    with pytest.raises(SystemExit):
        train_ppe.main(["--data", str(dataset_dir), "--out", str(tmp_path / "p.pt")])  # --cap is required
    with pytest.raises(TypeError, match="MaskPairCrop"):  # a crop a checkpoint could not record
        load_split_transitions(dataset_dir, 0.25, 0, crop_fn=lambda mask_t, mask_t1, centre: None)


def test_fde_network_options_reach_the_checkpoint(dataset_dir, tmp_path):
    path = tmp_path / "wide.pt"
    train_fde.main(["--data", str(dataset_dir), "--out", str(path), "--hidden", "32", "16", "8", "--dropout", "0",
                    *COMMON])
    fde, _, _ = load_model(path)      # rebuilt from the checkpoint's own config
    assert fde.config["hidden"] == [32, 16, 8] and fde.config["dropout"] == 0.0
    for bad in (["--hidden", "0"], ["--dropout", "1"]):
        with pytest.raises(SystemExit):
            train_fde.main(["--data", str(dataset_dir), "--out", str(tmp_path / "bad.pt"), *bad, *COMMON])


def test_push_frame_footprint_fde_trains_and_predicts_like_its_training(dataset_dir, reader, tmp_path):
    """The extension FDE (push frame, footprint inputs): the options reach the checkpoint,
    and fde_predict in `table` axes (the planner's and the metrics' way) gives back what
    the network was trained on, rotated out of each push's frame."""
    path = tmp_path / "fde_footprint.pt"
    train_fde.main(["--data", str(dataset_dir), "--out", str(path), "--frame", "push", "--footprint", *COMMON])
    fde, normalizer, info = load_model(path)
    assert fde.frame == "push" and fde.config["footprint"] and fde.config["input_dim"] == 16
    assert "footprint" in normalizer.stats and math.isfinite(info["metrics"]["validation"]["pcom"]["position_mm_mean"])
    data = build_transitions(reader.load_all(), None, footprint_plane=mask_plane(reader.metadata))
    fde.eval()
    x, target = fde_batch(data, normalizer, model=fde)
    with torch.no_grad():
        in_push_frame = normalizer.denormalize("delta_pose", fde(x)).double().numpy()
    predicted = fde_predict(fde, normalizer, **fde_values(data, footprint=True))
    angle = np.arctan2(data.action_rel[:, 3] - data.action_rel[:, 1], data.action_rel[:, 2] - data.action_rel[:, 0])
    c, s = np.cos(angle), np.sin(angle)
    np.testing.assert_allclose(predicted[:, 0], c * in_push_frame[:, 0] - s * in_push_frame[:, 1], atol=1e-9)
    np.testing.assert_allclose(predicted[:, 1], s * in_push_frame[:, 0] + c * in_push_frame[:, 1], atol=1e-9)
    np.testing.assert_array_equal(predicted[:, 2], in_push_frame[:, 2])
    # The target the network learnt is the true change in the push's frame: rotated back, the truth.
    truth = normalizer.denormalize("delta_pose", target).double().numpy()
    np.testing.assert_allclose(c * truth[:, 0] - s * truth[:, 1], data.delta_pose[:, 0], atol=1e-6)
    # Without footprints in the transitions, a footprint FDE says what is missing.
    bare = build_transitions(reader.load_all(), None)
    with pytest.raises(ValueError, match="footprint"):
        fde_batch(bare, normalizer, model=fde)


def test_cosine_schedule_takes_the_rate_to_zero_over_the_run(dataset_dir, tmp_path):
    """`--lr-schedule cosine`: the rate falls from --lr towards 0 over the run's steps and the
    history says so; the default keeps the paper's constant rate; a wrong name is refused."""
    path = tmp_path / "cosine.pt"
    result = train_fde.main(["--data", str(dataset_dir), "--out", str(path), "--lr", "0.001",
                             "--lr-schedule", "cosine", "--epochs", "3", "--threads", "1", "--val-fraction", "0.25",
                             "--no-progress"])
    rates = [entry["lr"] for entry in result.history]
    assert rates == sorted(rates, reverse=True) and rates[0] < 1e-3 and rates[-1] == pytest.approx(0.0, abs=1e-12)
    _, _, info = load_model(path)
    assert info["metrics"]["train_config"]["lr_schedule"] == "cosine"
    constant = train_fde.train_fde(dataset_dir, tmp_path / "constant.pt",
                                   TrainConfig(epochs=2, batch_size=200, lr=1e-3, progress=False), val_fraction=0.25)
    assert [entry["lr"] for entry in constant.history] == [1e-3, 1e-3]
    with pytest.raises(ValueError, match="lr_schedule"):
        TrainConfig(lr_schedule="linear")


def test_yaw_weight_weighs_the_orientation_term_of_the_loss(dataset_dir, tmp_path):
    target = torch.zeros(4, 3)
    model = torch.nn.Linear(3, 3, bias=True)
    with torch.no_grad():
        model.weight.zero_()
        model.bias.copy_(torch.tensor([0.0, 0.0, 2.0]))     # wrong in yaw only, by 2
    batch = (torch.zeros(4, 3), target)
    with torch.no_grad():
        assert float(train_fde.weighted_fde_loss(1.0)(model, batch)) == pytest.approx(4.0 / 3.0)   # plain MSE
        assert float(train_fde.weighted_fde_loss(3.0)(model, batch)) == pytest.approx(3.0 * 4.0 / 5.0)
    path = tmp_path / "yaw.pt"
    train_fde.main(["--data", str(dataset_dir), "--out", str(path), "--yaw-weight", "2", *COMMON])
    _, _, info = load_model(path)
    assert info["extra"]["yaw_weight"] == 2.0
    with pytest.raises(SystemExit):
        train_fde.main(["--data", str(dataset_dir), "--out", str(tmp_path / "bad.pt"), "--yaw-weight", "0", *COMMON])
