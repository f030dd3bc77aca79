"""ONNX Runtime as what runs CAP's and FDE's forward passes (PlannerConfig.inference_runtime):
the same outputs as torch to float32 rounding, the same decisions, the models untouched."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from push_planner.models.mdn import GaussianMixture
from push_planner.models.onnx_runtime import OnnxRuntimeModel
from push_planner.planner import InferenceRuntime, PlannerConfig, TwoStagePlanner

from planner_support import TARGET_ROTATION, TARGET_XY


def crop_inputs(bundle, batch=1, seed=0):
    size = bundle.cap.model.encoder.config['input_size']
    generator = torch.Generator().manual_seed(seed)
    crops = (torch.rand(batch, 2, size, size, generator=generator) > 0.5).float()
    return crops, torch.randn(batch, 2, generator=generator)


def test_cap_outputs_match_torch_and_keep_the_mixture_type(bundle):
    model = bundle.cap.model
    was_training = model.training
    runtime = OnnxRuntimeModel(model, crop_inputs(bundle), dynamic_batch=False)
    assert model.training == was_training          # the export leaves the module as it was
    crops, pcom = crop_inputs(bundle, seed=3)
    with torch.no_grad():
        model.eval()
        expected = model(crops, pcom)
    got = runtime(crops, pcom)
    assert isinstance(got, GaussianMixture)
    for field in dataclasses.fields(GaussianMixture):
        np.testing.assert_allclose(getattr(got, field.name).numpy(), getattr(expected, field.name).numpy(),
                                   rtol=1e-5, atol=1e-5)
    # Dropout is off in the exported graph: two calls agree exactly.
    again = runtime(crops, pcom)
    assert torch.equal(again.means, got.means)


def test_fde_takes_any_batch_and_exposes_the_module_attributes(bundle):
    model = bundle.fde.model
    width = model.config['input_dim']
    runtime = OnnxRuntimeModel(model, (torch.zeros(2, width),))
    assert runtime.config == model.config and runtime.frame == model.frame
    assert runtime.input_fields == model.input_fields
    for batch in (1, 7, 50):
        x = torch.randn(batch, width, generator=torch.Generator().manual_seed(batch))
        with torch.no_grad():
            model.eval()
            expected = model(x).numpy()
        got = runtime(x)
        assert got.shape == (batch, 3)
        np.testing.assert_allclose(got.numpy(), expected, rtol=1e-5, atol=1e-5)
    with pytest.raises(TypeError, match='takes 1 inputs, got 2'):
        runtime(x, x)


def test_planner_with_onnxruntime_chooses_the_pushes_torch_chooses(bundle, planner, scene):
    onnx_planner = TwoStagePlanner(bundle, planner.camera, PlannerConfig(inference_runtime='onnxruntime'))
    assert onnx_planner.config.inference_runtime is InferenceRuntime.ONNXRUNTIME
    assert isinstance(onnx_planner.cap_model, OnnxRuntimeModel)
    assert planner.cap_model is bundle.cap.model            # the default is torch, the models as trained
    features, yaw = scene.features, scene.pose[2]
    pcom = np.asarray(features.vcom) + np.array([0.004, -0.003])
    for seed in range(5):
        decisions = [p.choose_push(scene.mask, features, yaw, pcom, TARGET_XY, yaw + TARGET_ROTATION, 50,
                                   torch.Generator().manual_seed(seed)) for p in (planner, onnx_planner)]
        torch_decision, onnx_decision = decisions
        assert (torch_decision is None) == (onnx_decision is None)
        if torch_decision is not None:
            np.testing.assert_allclose(onnx_decision.candidates, torch_decision.candidates, atol=1e-5)
            np.testing.assert_allclose(onnx_decision.predicted[onnx_decision.valid],
                                       torch_decision.predicted[torch_decision.valid], atol=1e-5)
            assert onnx_decision.chosen == torch_decision.chosen


def test_unknown_runtime_is_refused():
    with pytest.raises(ValueError, match='tensorrt'):
        PlannerConfig(inference_runtime='tensorrt')


def test_a_missing_onnxruntime_says_how_to_install_it(bundle, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, 'onnxruntime', None)       # import onnxruntime -> ImportError
    with pytest.raises(RuntimeError, match='pip install onnx onnxruntime'):
        OnnxRuntimeModel(bundle.fde.model, (torch.zeros(2, bundle.fde.model.config['input_dim']),))


def test_planners_on_the_same_models_share_their_sessions(bundle, planner):
    config = PlannerConfig(inference_runtime='onnxruntime')
    first, second = (TwoStagePlanner(bundle, planner.camera, config) for _ in range(2))
    assert first.cap_model is second.cap_model and first.fde_model is second.fde_model
    assert first.cap_model.session is second.cap_model.session
