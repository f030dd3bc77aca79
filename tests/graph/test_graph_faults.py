"""The graph under faults: goals at any time after start-up, after node restarts and
extra camera frames; mask goals checked; one ROS node per executable.

One graph (the four nodes, each its own process) serves the module, and the tests run
in file order on it: the first goal is sent before any reset (the sim's start-up
episode), later ones after restarting the planner, the PPE and the sim, and after
frames that no push caused. Every wait is on an event: a goal's result, a graph
endpoint appearing or going, a message arriving.
"""
import math
import re
import signal
import time
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))

from graph_client import CommanderError, GraphClient, pose_goal  # noqa: E402
from push_bringup.graph import graph_nodes  # noqa: E402
from push_bringup.launcher import Launcher  # noqa: E402
from push_msgs.action import PushToPose  # noqa: E402
from push_msgs.msg import ObjectObservation  # noqa: E402
from push_perception.messages import mask_from_image, mask_to_image_fields  # noqa: E402
from ros_helpers import over_udp, shared_memory_segments  # noqa: E402

TRANSLATE = 2
# An endpoint of each node, to see it go and come back in the graph.
ENDPOINTS = {'planner': '/push_to_pose/_action/status', 'ppe': '/pcom', 'sim': '/push/episode',
             'perception': '/perception/observation'}


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    log_path = tmp_path_factory.mktemp('faults') / 'graph.log'
    log = open(log_path, 'w')
    nodes = graph_nodes(sim_parameters={'publish_rate': 0.0},
                        planner_parameters={'pcom_timeout': 10.0, 'observation_timeout': 10.0})
    # The tests SIGKILL the sim and the planner: those two stay off shared memory (over_udp).
    launcher = Launcher(over_udp(nodes, {'sim', 'planner'}), output=log).start()
    client = GraphClient()
    observations = []
    client.node.create_subscription(
        ObjectObservation, '/perception/observation', observations.append,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    client.observations = observations
    client.camera_pub = client.node.create_publisher(Image, '/camera/image_raw', 5)
    assert client.wait_graph(), log_path.read_text()
    yield launcher, client, log_path
    client.close()
    codes = launcher.stop()
    log.close()
    assert all(code == 0 for code in codes.values()), (codes, log_path.read_text())


def publisher_gids(client, node_name):
    return {bytes(info.endpoint_gid) for info in client.node.get_publishers_info_by_topic(ENDPOINTS[node_name])
            if info.node_name == node_name}


def restart(launcher, client, node_name, kill=False):
    """Restart a node and wait until the graph shows the new one (and not the old)."""
    old = publisher_gids(client, node_name)
    assert old, f'{node_name} is not in the graph'
    launcher.restart(node_name, kill=kill)
    assert client.spin_until(lambda: publisher_gids(client, node_name) and not publisher_gids(client, node_name) & old,
                             60), f'{node_name} did not come back'


def a_short_goal(client, log_path, dx=0.03):
    """A translation goal a few cm from the object's VCOM now; the goal must start (no
    rejection, no wait that ran out) and push at least once through the whole graph."""
    assert client.spin_until(lambda: client.observations and client.observations[-1].status == 0, 30)
    vcom = client.observations[-1].vcom
    goal = pose_goal((vcom.x + dx, vcom.y), mode=TRANSLATE, max_steps=3, position_tolerance=0.01)
    try:
        result = client.run(goal, timeout=120)
    except CommanderError as error:     # with what the nodes said
        pytest.fail(f'{error}\n{log_path.read_text()[-4000:]}')
    assert not result.message.startswith('goal rejected'), result.message
    assert not re.search(r'within \d+ s', result.message), result.message    # no wait ran out
    assert result.stage2_steps >= 1 or result.success, (result.message, log_path.read_text()[-3000:])
    return result


def test_a_goal_before_any_reset_works(graph):
    _, client, log_path = graph
    a_short_goal(client, log_path)


def test_one_node_per_executable_and_no_rcl_warnings(graph):
    _, client, log_path = graph
    expected = ('sim', 'perception', 'ppe', 'planner', 'planner_push_client')

    def names():
        return [name for name, namespace in client.node.get_node_names_and_namespaces()]
    # The event: every node's name discovered (a node's name reaches this client's graph
    # cache apart from its endpoints, and can come later than the goal they served).
    assert client.spin_until(lambda: set(expected) <= set(names()), 30), names()
    for name in expected:
        assert names().count(name) == 1, names()
    log = log_path.read_text()
    assert 'Publisher already registered' not in log, log


def test_the_nodes_the_module_kills_use_no_shared_memory(graph):
    launcher, _, _ = graph
    assert shared_memory_segments(launcher.process('ppe').pid)     # the others do: the check can see one
    for name in ('sim', 'planner'):
        assert shared_memory_segments(launcher.process(name).pid) == {}, name


def test_a_goal_after_extra_camera_frames_works(graph):
    launcher, client, log_path = graph
    assert client.spin_until(lambda: client.images, 10)
    frame = client.images[-1]
    seen = len(client.observations)
    for k in range(5):      # the same scene, newer stamps: a camera that streams
        extra = Image(height=frame.height, width=frame.width, encoding=frame.encoding, step=frame.step, data=frame.data)
        extra.header.frame_id = frame.header.frame_id
        ns = frame.header.stamp.sec * 1_000_000_000 + frame.header.stamp.nanosec + 1_000_000 * (k + 1)
        extra.header.stamp.sec, extra.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        client.camera_pub.publish(extra)
    assert client.spin_until(lambda: len(client.observations) >= seen + 5, 30), 'perception saw no extra frame'
    a_short_goal(client, log_path)


@pytest.mark.parametrize('node_name', ['planner', 'ppe', 'perception'])
def test_a_goal_after_a_node_restart_works_without_a_reset(graph, node_name):
    launcher, client, log_path = graph
    restart(launcher, client, node_name)
    if node_name == 'planner':
        assert client.spin_until(client.goal_client.server_is_ready, 60)
    a_short_goal(client, log_path)


def test_a_goal_after_the_sim_was_killed_and_restarted_works(graph):
    launcher, client, log_path = graph
    restart(launcher, client, 'sim', kill=True)
    assert client.wait_ready(60)
    assert client.reset(shape='object3', x=0.0, y=0.0, yaw=0.4).success
    a_short_goal(client, log_path)


def mask_goal(mask):
    goal = PushToPose.Goal(goal_type=PushToPose.Goal.GOAL_MASK, mode=0, configuration=0, num_samples=50, max_steps=3,
                           position_tolerance=0.05, orientation_tolerance=math.radians(10))
    (goal.target_mask.height, goal.target_mask.width, goal.target_mask.encoding, goal.target_mask.step,
     data) = mask_to_image_fields(mask)
    goal.target_mask.data = data
    return goal


def test_mask_goals_are_checked(graph):
    _, client, _ = graph
    response = client.reset(shape='object2', x=0.0, y=0.0, yaw=0.0)
    assert response.success, response.message
    assert client.spin_until(lambda: client.observations[-1].episode == response.episode
                      and client.observations[-1].status == 0, 30)
    current = mask_from_image(client.observations[-1].mask)
    rng = np.random.default_rng(0)
    bad = [(rng.random(current.shape) < 0.5, 'separate regions'),
           (np.ones_like(current), 'touches the image border'),
           (np.zeros_like(current), 'no object pixel'),
           (current[:-8, :-8], 'px, the camera image is'),
           (cv2.dilate(current.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0, 'object area')]
    for mask, reason in bad:
        result = client.run(mask_goal(mask), timeout=60)
        assert not result.success and result.message.startswith('goal rejected: target_mask') \
            and reason in result.message, (reason, result.message)
    # The object's own mask is a valid goal: reached where it stands.
    result = client.run(mask_goal(current), timeout=120)
    assert result.success and result.stage1_steps + result.stage2_steps == 0, result.message


def restart_planner(launcher, client, log_path):
    """Start the planner again (it was stopped or killed) and wait until it serves."""
    launcher.restart('planner')
    assert client.spin_until(client.goal_client.server_is_ready, 60), log_path.read_text()[-2000:]


def a_running_goal(commander):
    """Reset to object4, send the commander a 20-step goal and wait until it has pushed
    once; returns its handle."""
    from push_bringup.commander import pose_goal as commander_goal
    commander.wait_until_ready(60)
    response = commander.reset(shape='object4', x=0.0, y=0.0, yaw=0.0)
    assert response.success, response.message
    steps = []
    handle = commander.send_goal(commander_goal((0.08, 0.05), max_steps=20), feedback=steps.append)
    assert commander.spin_until(lambda: steps, 60), 'no feedback from the running goal'
    return handle


def test_a_planner_stopped_with_ctrl_c_mid_goal_exits_cleanly(graph):
    """SIGINT while a goal runs in its own thread: the node stops, the process exits 0
    with no traceback, and the commander is told the goal's server left; then the
    planner is started again."""
    launcher, client, log_path = graph
    from push_bringup.commander import PushCommander, ServerLost
    try:
        with PushCommander('faults_ctrl_c_commander', lost_after=2.0) as commander:
            handle = a_running_goal(commander)
            logged_before = len(log_path.read_text())
            planner = launcher.process('planner')
            planner.send_signal(signal.SIGINT)
            assert planner.wait(30) == 0, log_path.read_text()[logged_before:]
            with pytest.raises(ServerLost):
                commander.wait_for_result(handle, timeout=120)
        said = [line for line in log_path.read_text()[logged_before:].splitlines() if line.startswith('[planner')]
        assert not any('Traceback' in line or 'Error' in line for line in said), '\n'.join(said)
    finally:   # the next tests need a planner, whatever happened here
        restart_planner(launcher, client, log_path)


def test_a_killed_planner_is_noticed_by_the_commander_within_its_lease(graph):
    """PushCommander (the main job's client) raises ServerLost instead of waiting for a
    result that cannot come; then the planner is started again for the fixture's stop."""
    launcher, client, log_path = graph
    from push_bringup.commander import PushCommander, ServerLost
    with PushCommander('faults_commander', lost_after=2.0) as commander:
        handle = a_running_goal(commander)
        launcher.process('planner').kill()
        started = time.monotonic()
        with pytest.raises(ServerLost, match='left the graph'):
            commander.wait_for_result(handle, timeout=120)
        noticed = time.monotonic() - started
    # Fast DDS drops a killed participant when its lease (20 s by default) runs out.
    assert noticed < 60, noticed
    restart_planner(launcher, client, log_path)
