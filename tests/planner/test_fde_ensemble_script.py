"""docs/diagnosis/fde_ensemble_dev/fde_ensemble.py: the stage-2 choice scored by
several FDEs, each on its own block of the planner's rows; one FDE twice is one FDE."""
import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch

import push_planner.planner as planner_module
from planner_support import TARGET_ROTATION, TARGET_XY

SCRIPT = Path(__file__).resolve().parents[2] / 'docs/diagnosis/fde_ensemble_dev/fde_ensemble.py'
N = 50


@pytest.fixture
def script(monkeypatch):
    """The script as a module; the planner module's two functions it replaces are put
    back after the test."""
    monkeypatch.setattr(planner_module, 'fde_predict', planner_module.fde_predict)
    monkeypatch.setattr(planner_module, 'pcom_hypotheses', planner_module.pcom_hypotheses)
    spec = importlib.util.spec_from_file_location('fde_ensemble', SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def decide(planner, scene, seed=3):
    features = scene.features
    return planner.choose_push(scene.mask, features, scene.pose[2], features.vcom + np.array([0.004, -0.003]),
                               TARGET_XY, scene.pose[2] + TARGET_ROTATION, N, torch.Generator().manual_seed(seed))


def shifted_copy(fde, by):
    """A copy of the FDE whose normalised output is moved by `by`."""
    model = copy.deepcopy(fde.model)
    with torch.no_grad():
        model.output.bias += torch.as_tensor(by, dtype=model.output.bias.dtype)
    return model, fde.normalizer


def test_the_same_fde_twice_decides_as_one(script, bundle, planner, scene):
    alone = decide(planner, scene)
    script.install([(bundle.fde.model, bundle.fde.normalizer)])
    twice = decide(planner, scene)
    assert twice.chosen == alone.chosen
    np.testing.assert_array_equal(twice.predicted, alone.predicted)


def test_each_fde_predicts_its_own_block_of_rows(script, bundle):
    original = planner_module.fde_predict
    member = shifted_copy(bundle.fde, [0.5, -0.5, 1.0])
    script.install([member])
    rng = np.random.default_rng(0)
    rows = 5
    block = lambda: dict(action_rel=rng.normal(0, 0.03, (rows, 4)), contact_rel=rng.normal(0, 0.02, (rows, 2)),
                         normal=rng.normal(0, 1, (rows, 2)), vcom=rng.normal(0, 0.1, (rows, 2)),
                         pcom_rel=rng.normal(0, 0.005, (rows, 2)), area=np.full((rows, 1), 0.004), footprint=None)
    first, second = block(), block()
    both = {name: None if first[name] is None else np.vstack([first[name], second[name]]) for name in first}
    predicted = planner_module.fde_predict(bundle.fde.model, bundle.fde.normalizer, **both)
    np.testing.assert_allclose(predicted[:rows], original(bundle.fde.model, bundle.fde.normalizer, **first))
    np.testing.assert_allclose(predicted[rows:], original(*member, **second))
    assert not np.allclose(predicted[rows:], original(bundle.fde.model, bundle.fde.normalizer, **second))


def test_the_decision_reports_the_first_fdes_prediction(script, bundle, planner, scene):
    alone = decide(planner, scene)
    script.install([shifted_copy(bundle.fde, [0.0, 0.0, 3.0])])
    np.testing.assert_array_equal(decide(planner, scene).predicted, alone.predicted)


def test_one_estimate_per_fde_and_no_pcom_radius(script, bundle):
    script.install([(bundle.fde.model, bundle.fde.normalizer)] * 2)
    np.testing.assert_array_equal(planner_module.pcom_hypotheses(np.array([0.001, -0.002]), None, 7),
                                  np.tile([0.001, -0.002], (3, 1)))
    with pytest.raises(SystemExit, match='score_pcom_radius'):
        planner_module.pcom_hypotheses(np.zeros(2), 0.006, 7)


def test_the_run_must_be_one_process(script, capsys):
    with pytest.raises(SystemExit):
        script.main(['--member', 'x.pt', '--', '--split', 'dev', '--processes', '2'])
    assert 'pass --processes 1' in capsys.readouterr().err


def test_a_benchmark_cannot_compare_against_another_planner(script, capsys):
    with pytest.raises(SystemExit):
        script.main(['--tool', 'benchmark_decision', '--member', 'x.pt', '--', '--against', 'w'])
    assert 'cannot be used' in capsys.readouterr().err


def test_a_missing_member_is_named(script, capsys, tmp_path):
    with pytest.raises(SystemExit):
        script.main(['--member', str(tmp_path / 'absent.pt'), '--', '--processes', '1'])
    assert 'absent.pt: no such FDE checkpoint' in capsys.readouterr().err
