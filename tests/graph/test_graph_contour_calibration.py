"""Contour calibration through the graph: the sim's ExecutePush results carry where the
pusher met the object, and a planner with calibrate_contour plans on what they measured,
push for push as the in-process loop does on the same trial. The planner runs its models
in ONNX Runtime here (planner.inference_runtime) and refines PPE's PCOM by FDE
(planner.refine_pcom), so the same episode also checks those options through the node's
parameters (the other graph tests run torch and PPE's estimate, the defaults): the PCOM of
every push's feedback is the in-process loop's."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))

from graph_client import GraphClient, pose_goal  # noqa: E402
from push_bringup.graph import graph_nodes  # noqa: E402
from push_bringup.launcher import Launcher  # noqa: E402
from push_learning.evaluation.closed_loop import make_trial, run_trial  # noqa: E402
from push_learning.world_environment import WorldEnvironment  # noqa: E402
from push_planner.episode import Goal, Mode  # noqa: E402
from push_planner.models.bundle import load_bundle  # noqa: E402
from push_planner.planner import PlannerConfig, TwoStagePlanner  # noqa: E402
from push_sim.world import PushWorld  # noqa: E402

SEED = 5
TRIAL = make_trial('object3', 1, Mode.FULL)


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    log = open(tmp_path_factory.mktemp('calibration') / 'graph.log', 'w')
    nodes = graph_nodes(sim_parameters={'publish_rate': 0.0},
                        planner_parameters={'planner.calibrate_contour': True,
                                            'planner.inference_runtime': 'onnxruntime',
                                            'planner.refine_pcom': True})
    launcher = Launcher(nodes, output=log).start()
    client = GraphClient()
    assert client.wait_graph(), open(log.name).read()
    yield client
    client.close()
    codes = launcher.stop()
    log.close()
    assert all(code == 0 for code in codes.values()), (codes, open(log.name).read()[-20000:])


def in_process_offsets():
    """(contour offsets, PCOMs planned with, the trial's result) of the in-process loop."""
    world = PushWorld()
    bundle = load_bundle()
    environment = WorldEnvironment(world, bundle)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera,
                              PlannerConfig(calibrate_contour=True, inference_runtime='onnxruntime',
                                            refine_pcom=True))
    pcoms = []
    result = run_trial(world, environment, planner, TRIAL, Goal(), SEED, on_step=lambda r: pcoms.append(r.pcom))
    world.close()
    return result['contour_offset_mm'], pcoms, result


def test_the_graph_plans_on_the_offsets_its_pushes_measured_as_in_process(graph):
    client = graph
    response = client.reset(shape=TRIAL.shape, x=TRIAL.pose[0], y=TRIAL.pose[1], yaw=TRIAL.pose[2],
                            pcom_x=TRIAL.pcom_offset[0], pcom_y=TRIAL.pcom_offset[1])
    assert response.success, response.message
    result = client.run(pose_goal(TRIAL.target_xy, seed=SEED))
    offsets = [round(f.contour_offset * 1e3, 3) for f in client.feedback]
    pcoms = [(f.pcom.x, f.pcom.y) for f in client.feedback]
    expected, expected_pcoms, in_process = in_process_offsets()
    assert (result.stage1_steps, result.stage2_steps) == (in_process['stage1_steps'], in_process['stage2_steps'])
    assert offsets == expected
    assert len(pcoms) == len(expected_pcoms)
    assert np.allclose(pcoms, expected_pcoms, rtol=0.0, atol=1e-9), (pcoms, expected_pcoms)
    assert offsets[0] == 0.0 and any(offset != 0.0 for offset in offsets), offsets   # measured after the first
