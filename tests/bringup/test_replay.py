"""A recorded bag played back: original timing, rate factor, topic filter, remap, latching."""
import statistics
import time

import pytest
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image
from geometry_msgs.msg import PoseStamped

from conftest import ros2
from push_bringup.bag_reader import BagReader
from ros_helpers import spin_until

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REMAP = ['--remap', '/camera/image_raw:=/replay/image', '/camera/camera_info:=/replay/camera_info',
         '/camera/pose:=/replay/pose']


@pytest.fixture(scope='module')
def recorded(recordings):
    with BagReader(recordings.finalised) as reader:
        logs = {}
        for channel, message in reader.messages():
            logs.setdefault(channel.topic, []).append(message.log_time)
    return recordings.finalised, logs


def play(bag, node, bringup_logs, images, *options, late_latched=False):
    """Play `bag` (the images and camera info, remapped) and collect what arrives, until
    `images` images have (or the player has exited and 5 s more passed)."""
    # late: when the late subscription's match was seen (ns, at most later than the match),
    # and (camera info, its source timestamp) as they come
    arrived, poses, late = [], [], {'matched_ns': [], 'infos': []}
    node.create_subscription(Image, '/replay/image',
                             lambda m, info: arrived.append(info['received_timestamp']), RELIABLE)
    node.create_subscription(PoseStamped, '/replay/pose', poses.append, LATCHED)
    # --delay: the player's publishers must be discovered by this node before the first
    # (volatile) image goes out; on a loaded 2-core machine that took more than 1.5 s.
    process = ros2('bag', 'play', bag, '--topics', '/camera/image_raw', '/camera/camera_info',
                   *REMAP, '--delay', '4', *options, log_dir=bringup_logs)
    try:
        if late_latched:
            # Join once the camera info of the bag is long published: it must latch. (The
            # sim re-sends it at its stream rate, so later copies follow; the first must be
            # one published before the subscription matched the player, which only the
            # writer's history can deliver. Before the subscription was made is not enough:
            # a copy published while discovery runs is the history's latest when it matches.)
            assert spin_until(node, lambda: len(arrived) >= 10, 20), process.log()
            matched = SubscriptionEventCallbacks(matched=lambda status: late['matched_ns'].append(time.time_ns()))
            node.create_subscription(CameraInfo, '/replay/camera_info',
                                     lambda m, info: late['infos'].append((m, info['source_timestamp'])), LATCHED,
                                     event_callbacks=matched)
        assert spin_until(node, lambda: process.process.poll() is not None, 40), process.log()
        assert process.process.returncode == 0, process.log()
        # The player exits once its messages are acknowledged; the last callbacks here
        # may still be queued.
        spin_until(node, lambda: len(arrived) >= images, 5)
    finally:
        process.close()
    return arrived, poses, late


def test_replay_keeps_the_timing_filters_remaps_and_latches(recorded, ros_node, bringup_logs):
    bag, logs = recorded
    images, info = logs['/camera/image_raw'], logs['/camera/camera_info']
    assert info[0] < images[len(images) // 2]
    arrived, poses, late = play(bag, ros_node, bringup_logs, len(images), late_latched=True)
    assert len(arrived) == len(images)
    recorded_gaps = [(b - a) / 1e9 for a, b in zip(images, images[1:])]
    played_gaps = [(b - a) / 1e9 for a, b in zip(arrived, arrived[1:])]
    errors = [abs(p - r) for p, r in zip(played_gaps, recorded_gaps)]
    assert statistics.median(errors) < 0.015, errors
    assert max(errors) < 0.15, errors
    span, recorded_span = (arrived[-1] - arrived[0]) / 1e9, (images[-1] - images[0]) / 1e9
    assert span == pytest.approx(recorded_span, abs=0.1)
    assert poses == [], 'a topic left out by --topics was played'
    assert late['infos'] and late['infos'][0][0].width == 64, 'no camera info for a late subscriber'
    assert late['matched_ns'], 'the late subscription never saw the player match it'
    first_published = late['infos'][0][1]
    assert first_published < late['matched_ns'][0], \
        'camera info did not latch: the first one was published after the subscription matched the player'


def test_rate_two_plays_twice_as_fast(recorded, ros_node, bringup_logs):
    bag, logs = recorded
    images = logs['/camera/image_raw']
    arrived, _, _ = play(bag, ros_node, bringup_logs, len(images), '--rate', '2')
    assert len(arrived) == len(images)
    span, recorded_span = (arrived[-1] - arrived[0]) / 1e9, (images[-1] - images[0]) / 1e9
    assert span == pytest.approx(recorded_span / 2, abs=0.1)
