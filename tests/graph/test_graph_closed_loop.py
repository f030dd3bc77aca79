"""The product as users run it: the four nodes in separate processes over DDS.

A full episode reaches the goal; /pcom changes as pushes happen; the graph makes the
same decisions as the in-process planner on the same seeds; bad goals are refused with
a message; killing the PPE node aborts the goal with a message instead of hanging.
"""
import math
import signal
import sys
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PointStamped
from push_msgs.action import PushToPose
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))

from graph_client import GraphClient, pose_goal  # noqa: E402
from ros_helpers import over_udp  # noqa: E402
from push_bringup.graph import graph_nodes  # noqa: E402
from push_bringup.launcher import Launcher  # noqa: E402
from push_common.qos import STATE  # noqa: E402
from push_planner.episode import Goal, Mode  # noqa: E402
from push_learning.evaluation.closed_loop import make_trial, run_trial  # noqa: E402
from push_planner.models.bundle import load_bundle  # noqa: E402
from push_planner.planner import TwoStagePlanner  # noqa: E402
from push_learning.world_environment import WorldEnvironment  # noqa: E402
from push_sim.world import PushWorld  # noqa: E402

SEED = 11
SHAPES = ['object1', 'object3', 'object5', 'object7', 'object2']
TRIALS = [(shape, index) for index in range(2) for shape in SHAPES]   # 10 episodes


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    log = open(tmp_path_factory.mktemp('graph') / 'graph.log', 'w')
    nodes = graph_nodes(sim_parameters={'publish_rate': 0.0},
                        planner_parameters={'pcom_timeout': 5.0, 'observation_timeout': 5.0})
    # A test SIGKILLs the PPE: it stays off shared memory (over_udp).
    launcher = Launcher(over_udp(nodes, {'ppe'}), output=log).start()
    client = GraphClient()
    assert client.wait_graph(), open(log.name).read()
    yield launcher, client, log
    client.close()
    codes = launcher.stop()
    log.close()
    # The log's tail holds the stacks of a node that did not stop (Launcher.stop).
    assert all(code == 0 for name, code in codes.items() if name != 'ppe'), (codes, open(log.name).read()[-20000:])


def reset_for(client, trial):
    response = client.reset(shape=trial.shape, x=trial.pose[0], y=trial.pose[1], yaw=trial.pose[2],
                            pcom_x=trial.pcom_offset[0], pcom_y=trial.pcom_offset[1])
    assert response.success, response.message


@pytest.fixture(scope='module')
def in_process_results():
    """The same trials run in-process, trial k with seed SEED + k as its goal asks."""
    world = PushWorld()
    bundle = load_bundle()
    environment = WorldEnvironment(world, bundle)
    planner = TwoStagePlanner(bundle, environment.perceiver.camera)
    results = [run_trial(world, environment, planner, make_trial(shape, index, Mode.FULL), Goal(), SEED + k)
               for k, (shape, index) in enumerate(TRIALS)]
    world.close()
    return results


def test_bad_goals_are_refused_with_a_message(graph):
    _, client, _ = graph
    reset_for(client, make_trial('object3', 0, Mode.FULL))
    bad = [(pose_goal((math.nan, 0.0)), 'finite'), (pose_goal((0.5, 0.0)), 'target_position'),
           (pose_goal((0.0, 0.0), position_tolerance=0.0), 'position_tolerance'),
           (pose_goal((0.0, 0.0), orientation_tolerance=-1.0), 'orientation_tolerance'),
           (pose_goal((0.0, 0.0), max_steps=0), 'max_steps'),
           (pose_goal((0.0, 0.0), num_samples=0), 'num_samples'),
           (pose_goal((0.0, 0.0), num_samples=5001), 'num_samples')]
    for goal, field in bad:
        result = client.run(goal, timeout=30)
        assert not result.success and result.message.startswith('goal rejected') and field in result.message, \
            result.message


def test_graph_and_in_process_planner_agree_and_reach_goals(graph, in_process_results):
    _, client, log = graph
    agree, successes = 0, 0
    for k, ((shape, index), expected) in enumerate(zip(TRIALS, in_process_results)):
        trial = make_trial(shape, index, Mode.FULL)
        reset_for(client, trial)
        n_pcoms = len(client.pcoms)
        result = client.run(pose_goal(trial.target_xy, seed=SEED + k))
        assert len(client.pcoms) > n_pcoms + 1, f"the PPE must publish /pcom as pushes happen ({result.message})"
        got = (result.success, result.stage1_steps, result.stage2_steps)
        want = (expected['planner_success'], expected['stage1_steps'], expected['stage2_steps'])
        assert got == want, f'trial {k} {shape}/{index}: graph {got} {result.message!r} vs in-process {want}'
        agree += 1
        successes += result.success
    assert agree == len(TRIALS)
    assert successes >= len(TRIALS) * 0.7, f'only {successes}/{len(TRIALS)} episodes reached the goal'


def test_pcom_changes_as_pushes_happen(graph):
    _, client, _ = graph
    trial = make_trial('object5', 7, Mode.FULL)
    reset_for(client, trial)
    start = len(client.pcoms)
    client.run(pose_goal(trial.target_xy))
    values = {(round(m.point.x, 6), round(m.point.y, 6)) for m in client.pcoms[start:]}
    assert len(values) > 3, 'PCOM estimates should move with the object and the evidence'


def test_markers_are_built_for_a_subscriber_with_the_candidates_of_stage_two(graph):
    # The planner builds /planner/markers only while something subscribes to it.
    _, client, _ = graph
    markers = []
    client.node.create_subscription(MarkerArray, '/planner/markers', markers.append, 50)
    assert client.spin_until(lambda: client.node.count_publishers('/planner/markers') == 1, 30)
    trial = make_trial('object3', 3, Mode.FULL)
    reset_for(client, trial)
    client.feedback.clear()
    client.run(pose_goal(trial.target_xy))
    assert any(f.stage == 2 for f in client.feedback), 'the episode had no stage-2 step'

    def candidates():
        return [m for array in markers for m in array.markers if m.ns == 'candidates' and m.points]

    # A stage-2 step's markers carry its CAP candidates (the last ones may still be on their way).
    assert client.spin_until(candidates, 10), f'{len(markers)} marker arrays, none with candidates'
    assert {m.ns for array in markers for m in array.markers} == {'candidates', 'chosen_push', 'vcom', 'pcom'}


def test_a_known_pcom_goal_plans_with_the_sims_pcom(graph):
    # The planner subscribes to the ground truth only from the first known-PCOM goal on
    # (none ran before in this graph): each /sim/pcom would wake it once a push for nothing.
    _, client, _ = graph
    assert client.node.count_subscribers('/sim/pcom') == 0
    truths = []
    client.node.create_subscription(PointStamped, '/sim/pcom', truths.append, STATE)
    trial = make_trial('object1', 4, Mode.FULL)
    reset_for(client, trial)
    client.feedback.clear()
    result = client.run(pose_goal(trial.target_xy, configuration=PushToPose.Goal.CONFIG_KNOWN_PCOM, seed=3))
    assert client.feedback and '/sim/pcom' not in result.message, result.message
    # Every push was planned with the sim's PCOM of the scene before it.
    true_points = {(m.point.x, m.point.y) for m in truths}
    assert all((f.pcom.x, f.pcom.y) in true_points for f in client.feedback), (client.feedback[0].pcom, truths[:3])
    assert client.spin_until(lambda: client.node.count_subscribers('/sim/pcom') == 2, 10)


def test_one_goal_at_a_time_and_a_goal_can_be_cancelled(graph):
    _, client, _ = graph
    # A goal that outlives the cancel: a start far from its target takes many greedy
    # pushes. (Trial 5, a start on its target, 0 + 8 pushes, once reached its goal in the
    # push the accepted cancel came in; from CANCELING a goal may still succeed.)
    trial = next(t for t in (make_trial('object6', k, Mode.FULL) for k in range(100))
                 if math.dist(t.pose[:2], t.target_xy) > 0.3)
    reset_for(client, trial)
    n_feedback = len(client.feedback)
    handle = client.send(pose_goal(trial.target_xy, seed=5))
    assert handle is not None
    assert client.spin_until(lambda: len(client.feedback) > n_feedback, 60)
    # A second goal while the first runs is rejected (the planner owns one robot).
    assert client.send(pose_goal(trial.target_xy, seed=6)) is None
    assert client.cancel(), "the planner refused to cancel"
    future = handle.get_result_async()
    assert client.spin_until(future.done, 60), 'the cancelled goal did not end'
    response = future.result()
    assert response.status == GoalStatus.STATUS_CANCELED, response.status
    assert response.result.message == 'cancelled' and not response.result.success


def test_killing_the_ppe_aborts_the_goal_with_a_message(graph):
    launcher, client, _ = graph
    trial = make_trial('object4', 3, Mode.FULL)
    reset_for(client, trial)
    handle = client.send(pose_goal(trial.target_xy))
    assert handle is not None
    assert client.spin_until(lambda: len(client.feedback) > 0, 60)
    ppe = next(p for spec, p in launcher.processes if spec.name == 'ppe')
    ppe.send_signal(signal.SIGKILL)
    future = handle.get_result_async()
    assert client.spin_until(future.done, 60), 'the planner hung after the PPE died'
    result = future.result().result
    assert not result.success and '/pcom' in result.message, result.message
