"""Model shapes, the PPE loss weights, and that each model learns (loss on a fixed batch falls)."""
from __future__ import annotations

import pytest
import torch
from torch.nn import functional as F

from learning_support import SMALL_ENCODER

from push_planner.models.cap import CoarseActionPredictor
from push_planner.models.encoder import MaskEncoder
from push_planner.models.fde import ForwardDynamicsEstimator
from push_planner.models.inputs import (CAP_FIELDS, FDE_FIELDS, PPE_FIELDS, cap_batch, crops_tensor, fde_batch,
                                        fit_normalizer, ppe_sequences)
from push_planner.models.ppe import PhysicalPropertyEstimator, ppe_loss_weights, ppe_weighted_mse


def loss_drop(model, loss_fn, lr, steps=50):
    """(loss before, loss after) `steps` Adam steps on one fixed batch, evaluated without dropout."""
    torch.manual_seed(0)
    optimiser = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=lr)
    model.eval()
    with torch.no_grad():
        before = float(loss_fn())
    for _ in range(steps):
        model.train()
        optimiser.zero_grad()
        loss_fn().backward()
        optimiser.step()
    model.eval()
    with torch.no_grad():
        after = float(loss_fn())
    print(f"{type(model).__name__}: loss {before:.4f} -> {after:.4f}")
    return before, after


def test_encoder_shapes_and_resnet_option():
    encoder = MaskEncoder(**SMALL_ENCODER)
    assert encoder(torch.zeros(3, 1, 64, 64)).shape == (3, 32)
    with pytest.raises(ValueError, match="expected \\(B, 1, S, S\\)"):
        encoder(torch.zeros(3, 2, 64, 64))
    with pytest.raises(ValueError, match="arch"):
        MaskEncoder(arch="vgg")
    try:
        import torchvision  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="torchvision"):
            MaskEncoder(arch="resnet18")
    else:
        assert MaskEncoder(arch="resnet18", feature_dim=16)(torch.zeros(2, 1, 64, 64)).shape == (2, 16)


def test_encoder_freeze_and_load_pretrained(tmp_path):
    source = MaskEncoder(**SMALL_ENCODER)
    torch.save(source.state_dict(), tmp_path / "enc.pt")
    target = MaskEncoder(**SMALL_ENCODER).load_pretrained(tmp_path / "enc.pt").freeze()
    x = torch.rand(2, 1, 64, 64)
    torch.testing.assert_close(target(x), source(x))
    target.train()
    assert not target.training and not any(p.requires_grad for p in target.parameters())


def test_cap_learns(transitions):
    normalizer = fit_normalizer(transitions, CAP_FIELDS)
    crops, pcom, action = cap_batch(transitions, normalizer, slice(0, 32))
    crops = crops_tensor(crops)
    model = CoarseActionPredictor(encoder=SMALL_ENCODER, num_components=4, aggregation_hidden=(64,))
    mixture = model(crops, pcom)
    assert mixture.means.shape == (32, 4, 4) and mixture.log_weights.shape == (32, 4)
    assert mixture.sample(5).shape == (32, 5, 4)
    before, after = loss_drop(model, lambda: model(crops, pcom).nll(action), lr=1e-3)
    assert after < before - 1.0, (before, after)


def test_fde_learns(transitions):
    normalizer = fit_normalizer(transitions, FDE_FIELDS)
    x, target = fde_batch(transitions, normalizer)
    model = ForwardDynamicsEstimator()
    assert x.shape == (len(transitions), 13) and model(x).shape == (len(transitions), 3)
    # lr 1e-2, not the paper's 1e-4: 50 steps must show learning, not converge.
    before, after = loss_drop(model, lambda: F.mse_loss(model(x), target), lr=1e-2)
    assert after < 0.7 * before, (before, after)


def test_ppe_step_api_matches_sequence_api_and_learns(transitions):
    normalizer = fit_normalizer(transitions, PPE_FIELDS)
    model = PhysicalPropertyEstimator(encoder=SMALL_ENCODER)
    inputs, targets, lengths = ppe_sequences(transitions, normalizer, model)
    assert inputs.shape[:2] == targets.shape[:2] and inputs.shape[2] == model.step_input_dim
    assert int(lengths.max()) == inputs.shape[1] <= 8
    model.eval()
    sequence_out = model(inputs[:4])
    state, stepped = model.init_state(4), []
    for t in range(inputs.shape[1]):
        pcom, state = model.step(inputs[:4, t], state)
        stepped.append(pcom)
    torch.testing.assert_close(torch.stack(stepped, 1), sequence_out)
    encoder_before = [p.clone() for p in model.encoder.parameters()]
    before, after = loss_drop(model, lambda: ppe_weighted_mse(model(inputs), targets, lengths), lr=1e-2)
    assert after < 0.7 * before, (before, after)
    assert all(torch.equal(a, b) for a, b in zip(encoder_before, model.encoder.parameters()))  # frozen


def test_ppe_loss_weights_follow_eq6():
    weights = ppe_loss_weights(torch.tensor([3, 1, 8]), 8)
    torch.testing.assert_close(weights[0, :3], torch.tensor([1.0, 2.0, 3.0]) / 6)
    assert torch.all(weights[0, 3:] == 0) and weights[1, 0] == 1 and torch.all(weights[1, 1:] == 0)
    torch.testing.assert_close(weights.sum(1), torch.ones(3))
    pred, target = torch.zeros(1, 4, 2), torch.zeros(1, 4, 2)
    target[0, 1] = 1.0   # error only at step 2 of a 3-step sequence: (1/3) * (2/6) * 1
    target[0, 3] = 99.0  # padding: ignored
    torch.testing.assert_close(ppe_weighted_mse(pred, target, torch.tensor([3])), torch.tensor(2 / 18))
    with pytest.raises(ValueError, match="lengths"):
        ppe_loss_weights(torch.tensor([0]), 8)
