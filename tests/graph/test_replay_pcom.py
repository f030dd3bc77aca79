"""Replaying a recorded run without /pcom through a fresh PPE node reproduces /pcom.

A run of the sim, perception and PPE nodes with a few pushes is recorded to MCAP; the
bag is then played back (every topic but /pcom) to a new PPE node, whose /pcom must
equal the recorded one, stamp by stamp, to 1e-6 m.
"""
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from geometry_msgs.msg import PointStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from push_common.qos import STATE
from push_msgs.msg import ContactFeatures, Episode, ExecutedPush, ObjectMask
from rclpy.qos import QoSProfile, ReliabilityPolicy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))
from ros_helpers import NodeProcess, flushed_by_topic, spin_until, subscribed  # noqa: E402
from sim_client import LATCHED, SimClient  # noqa: E402

PUSHES = [((-0.10, 0.012), (-0.07, 0.012)), ((-0.095, -0.01), (-0.065, -0.005)),
          ((-0.09, 0.02), (-0.06, 0.015)), ((0.0, -0.09), (0.005, -0.06))]


# The topics a push's PCOM step takes, besides the latched camera model and episode.
STEP_INPUTS = {'/perception/contact': ContactFeatures, '/push/executed': ExecutedPush,
               '/perception/object_mask': ObjectMask}


def recorded_pcom(bag):
    """/pcom of the pushed episode (the last one): the sim's start-up episode, over before
    any push, may be superseded on replay before the fresh PPE has seen its image."""
    with open(bag, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        messages = list(reader.iter_decoded_messages(topics=['/pcom', '/push/episode']))
    reset = max((m.header.stamp.sec, m.header.stamp.nanosec)
                for _, channel, _, m in messages if channel.topic == '/push/episode')
    return {(m.header.stamp.sec, m.header.stamp.nanosec): (m.point.x, m.point.y)
            for _, channel, _, m in messages
            if channel.topic == '/pcom' and (m.header.stamp.sec, m.header.stamp.nanosec) >= reset}


def stamp_of(msg):
    return msg.header.stamp.sec, msg.header.stamp.nanosec


@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory):
    logs = tmp_path_factory.mktemp('replay')
    bag = logs / 'run.mcap'
    nodes = [NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=logs),
             NodeProcess('push_perception', 'perception', log_dir=logs),
             NodeProcess('push_planner', 'ppe', log_dir=logs)]
    for node in nodes:
        node.wait_until_up()
    recorder_log = logs / 'recorder.log'
    recorder = subprocess.Popen([sys.executable, '-m', 'push_bringup.recorder', '-a', '-o', str(bag),
                                 '--node-name', 'replay_recorder', '--flush-period', '0.2'],
                                stdout=open(recorder_log, 'w'), stderr=subprocess.STDOUT)
    client = SimClient('replay_test_client')
    pcoms, episodes = [], []
    own = [client.node.create_subscription(PointStamped, '/pcom', pcoms.append, 20)]
    client.node.create_subscription(Episode, '/push/episode', episodes.append, LATCHED)
    # What the fresh PPE steps on, as the graph sent it: the recording must hold all of it.
    step_inputs = {topic: [] for topic in STEP_INPUTS}
    for topic, kind in STEP_INPUTS.items():
        own.append(client.node.create_subscription(kind, topic, step_inputs[topic].append,
                                                   QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE)))
    assert client.wait_ready()
    # This client's own volatile subscriptions matched to their publishers (perception's,
    # the sim's, the PPE's) before anything is published: under load one run's client
    # matched perception only after the pushes and counted none of its messages.
    assert spin_until(client.node, lambda: all(s.get_publisher_count() > 0 for s in own), 30), \
        {s.topic_name: s.get_publisher_count() for s in own}
    # Discovery between processes can take seconds: wait until the graph shows the
    # recorder subscribed to every topic the replay needs (volatile ones published
    # before that would be lost).
    needed = ['/camera/camera_info', '/camera/pose', '/push/episode', '/perception/object_mask',
              '/perception/contact', '/push/executed', '/pcom']
    assert spin_until(client.node, subscribed(client.node, needed, 'replay_recorder'), 30), recorder_log.read_text()
    # ... and the PPE subscribed to what it steps on (a /push/executed published before it
    # matched is lost to it: that push would never get its /pcom).
    ppe_inputs = ['/push/episode', '/perception/object_mask', '/perception/contact', '/push/executed']
    assert spin_until(client.node, subscribed(client.node, ppe_inputs, 'ppe'), 30), nodes[2].log()
    reset = client.reset(shape='object6', x=0.0, y=0.0, yaw=0.3, pcom_x=0.008, pcom_y=-0.004)
    assert reset.success
    # The events: the /pcom of the reset's image (stamped as its /push/episode), then of
    # each push's post-push image (its settled stamp). Counting /pcom messages instead
    # let a late start /pcom stand in for the first push's, and the last push's /pcom
    # could then miss the recording.
    def wait_for_pcom_at(stamp):
        assert spin_until(client.node, lambda: stamp in {stamp_of(m) for m in pcoms}, 20), \
            f'no /pcom at {stamp}; {nodes[2].log()}'
    assert spin_until(client.node, lambda: any(e.id == reset.episode for e in episodes), 20)
    wait_for_pcom_at(stamp_of(next(e for e in episodes if e.id == reset.episode)))
    for start, end in PUSHES:
        result = client.push(start, end)
        assert result.success
        wait_for_pcom_at((result.settled_stamp.sec, result.settled_stamp.nanosec))

    # Stop the recorder once its flushed file holds every /pcom the client saw, and every
    # push's contact features, executed push and object masks. The recorder reads over
    # UDP: a sample its socket dropped under load comes again only at the writer's next
    # heartbeat (up to 3 s), so /pcom in the file does not mean the PPE's inputs are
    # (seen once: 1 of the 4 contact features recorded, the replay short of 2 /pcom).
    episode_masks = lambda: [m for m in step_inputs['/perception/object_mask'] if m.episode == reset.episode]
    assert spin_until(client.node, lambda: len(step_inputs['/perception/contact']) >= len(PUSHES)
                      and len(step_inputs['/push/executed']) >= len(PUSHES)
                      and len(episode_masks()) >= len(PUSHES) + 1, 20), \
        {topic: len(messages) for topic, messages in step_inputs.items()}
    wanted = {'/pcom': {stamp_of(m) for m in pcoms},
              **{topic: {stamp_of(m) for m in messages} for topic, messages in step_inputs.items()}}
    kinds = {'/pcom': PointStamped, **STEP_INPUTS}
    missing = lambda: {topic: sorted(wanted[topic] - {stamp_of(m) for m in messages})
                       for topic, messages in flushed_by_topic(bag, kinds).items()}
    assert spin_until(client.node, lambda: not any(missing().values()), 30), (missing(), recorder_log.read_text())
    client.close()
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(30) == 0
    codes = [node.interrupt() for node in nodes]      # every node stopped, whichever fails
    assert codes == [0, 0, 0], '\n'.join(f'{node.name}: {code}\n{node.log()}' for node, code in zip(nodes, codes))
    return bag, logs


def test_replay_through_a_fresh_ppe_reproduces_pcom(recorded_run):
    bag, logs = recorded_run
    expected = recorded_pcom(bag)
    assert len(expected) >= len(PUSHES) + 1, 'the run must have recorded /pcom for the start and every push'
    assert len(expected) <= STATE.depth, 'more /pcom than the PPE keeps for a late-joining listener'
    ppe = NodeProcess('push_planner', 'ppe', log_dir=logs)
    ppe.wait_until_up()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('replay_listener', context=context)
    replayed = {}
    # The whole replay's /pcom comes out within about half a second, a few seconds after
    # the PPE is up: a volatile listener that discovered the PPE later than that (a fresh
    # participant on a loaded machine) got none of it. So listen transient-local (the
    # PPE keeps the last STATE.depth estimates for late joiners) and start the player
    # only once this listener's graph shows the PPE's /pcom publisher.
    node.create_subscription(PointStamped, '/pcom',
                             lambda m: replayed.update({(m.header.stamp.sec, m.header.stamp.nanosec):
                                                        (m.point.x, m.point.y)}), STATE)
    assert spin_until(node, lambda: node.count_publishers('/pcom') > 0, 30), ppe.log()
    # The player publishes once every played topic has a subscriber (the PPE); volatile
    # topics published before the PPE matched would be lost.
    topics = ['/camera/camera_info', '/camera/pose', '/push/episode', '/perception/object_mask',
              '/perception/contact', '/push/executed']
    player = subprocess.Popen([sys.executable, '-m', 'push_bringup.player', str(bag), '--wait-for-subscribers', '60',
                               '--topics', *topics], stdout=open(logs / 'player.log', 'w'), stderr=subprocess.STDOUT)
    try:
        assert spin_until(node, lambda: set(expected) <= set(replayed), 60), \
            f'replayed {sorted(replayed)} of {sorted(expected)}; {ppe.log()}\nplayer (exit {player.poll()}):\n' \
            f'{(logs / "player.log").read_text()}'
        assert player.wait(30) == 0
    finally:
        if player.poll() is None:
            player.kill()
        node.destroy_node()
        rclpy.shutdown(context=context)
        assert ppe.interrupt() == 0
    for stamp, (x, y) in expected.items():
        rx, ry = replayed[stamp]
        assert abs(rx - x) <= 1e-6 and abs(ry - y) <= 1e-6, (stamp, (x, y), (rx, ry))
    assert len({value for value in expected.values()}) > 2, 'PCOM must change over the pushes'
