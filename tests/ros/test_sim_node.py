"""The sim node through rclpy: reset, images, pushes, ground truth, and every bad input."""
import math

import numpy as np
import pytest

from ros_helpers import NodeProcess, spin_until
from sim_client import SimClient


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    node = NodeProcess('push_sim', 'sim', params={'world.image_size': 160, 'publish_rate': 5.0},
                       log_dir=tmp_path_factory.mktemp('sim'))
    node.wait_until_up()
    client = SimClient()
    assert client.wait_ready(), node.log()
    yield node, client
    client.close()
    assert node.interrupt() == 0, node.log()


def test_reset_then_an_rgb8_image_of_the_configured_size(sim):
    _, client = sim
    response = client.reset(shape='object3', x=0.05, y=-0.02, yaw=0.3)
    assert response.success, response.message
    assert response.episode >= 1 and response.area > 0
    assert spin_until(client.node, lambda: client.images and client.infos, 10)
    image = client.images[-1]
    assert (image.encoding, image.width, image.height) == ('rgb8', 160, 160)
    assert len(image.data) == 160 * 160 * 3
    assert client.infos[-1].width == 160 and client.infos[-1].k[0] > 0


def test_the_camera_model_is_sent_again_with_the_stream(sim):
    # What reaches a reader that missed the latched copy (sim_node.publish_camera_model).
    _, client = sim
    assert spin_until(client.node, lambda: client.infos, 10)
    seen = len(client.infos)
    assert spin_until(client.node, lambda: len(client.infos) >= seen + 2, 10)   # once a second
    assert all(info == client.infos[0] for info in client.infos)


def test_a_push_succeeds_and_the_ground_truth_pose_changes(sim):
    _, client = sim
    assert client.reset(shape='object3', x=0.0, y=0.0, yaw=0.0).success
    assert spin_until(client.node, lambda: client.poses, 10)
    before = client.poses[-1].pose.position
    n_images = len(client.images)
    result = client.push((-0.08, 0.0), (-0.005, 0.0))
    assert result.success and result.touched, result.message
    assert 0.0 < result.contact_travel < 0.075      # reported where the pusher met the object
    assert spin_until(client.node, lambda: client.poses[-1].pose.position.x > before.x + 1e-3, 10)
    assert spin_until(client.node, lambda: len(client.images) > n_images and client.executed, 10)
    # The post-push image and /push/executed carry the settled stamp of the result.
    stamps = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in client.images}
    settled = (result.settled_stamp.sec, result.settled_stamp.nanosec)
    assert settled in stamps
    assert (client.executed[-1].header.stamp.sec, client.executed[-1].header.stamp.nanosec) == settled


BAD_PUSHES = [
    (((math.nan, 0.0), (0.0, 0.0)), 'start'),
    (((-0.1, 0.0), (-0.1, 0.0)), 'length is zero'),
    (((-0.35, 0.0), (-0.2, 0.0)), 'off the table'),
    (((0.0, 0.0), (0.02, 0.0)), 'overlaps the object'),
    (((-0.25, 0.0), (-0.05, 0.0)), 'exceeds the allowed range'),
    (((-0.08, 0.0), (-0.055, 0.0), -1.0), 'speed: -1.0 m/s'),
    (((-0.08, 0.0), (-0.055, 0.0), math.nan), 'speed: nan'),
    (((-0.08, 0.0), (-0.055, 0.0), 3.0), 'speed: must be in [0.001, 0.5]'),
]


@pytest.mark.parametrize('push,expected', BAD_PUSHES, ids=[e for _, e in BAD_PUSHES])
def test_bad_pushes_are_rejected_with_a_message_and_the_node_stays_up(sim, push, expected):
    node, client = sim
    assert client.reset(shape='object3').success
    result = client.push(*push)
    assert not result.success
    assert expected in result.message
    assert node.process.poll() is None
    assert client.push((-0.08, 0.0), (-0.055, 0.0)).success, 'the node must keep serving'


BAD_RESETS = [
    (dict(shape='no_such_shape'), 'shape'),
    (dict(polygon=[(0, 0), (0.05, 0.05), (0.05, 0), (0, 0.05)]), 'self-intersect'),
    (dict(polygon=[(0, 0), (0.05, 0)]), 'at least 3'),
    (dict(polygon=[(0, 0), (0.005, 0), (0, 0.005)]), 'area'),
    (dict(polygon=[(0, 0), (0.5, 0), (0, 0.5)]), ''),
    (dict(shape='object3', pcom_x=0.2), 'pcom_offset'),
    (dict(shape='object3', x=0.5), 'pose'),
    (dict(shape='object3', scale=-1.0), 'scale'),
    (dict(shape='object3', friction=math.nan), 'friction: nan'),
    (dict(shape='object3', friction=-0.5), 'friction: -0.5'),
    (dict(shape='object3', friction=7.0), 'friction: must be in [0, 2]'),
    (dict(shape='object3', yaw=1e300), 'yaw: 1e+300 rad'),
    (dict(shape='object3', yaw=math.nan), 'yaw: nan'),
    (dict(shape='object3', randomize=True, seed=-1), 'seed: -1'),
]


@pytest.mark.parametrize('fields,expected', BAD_RESETS, ids=[str(i) for i in range(len(BAD_RESETS))])
def test_bad_resets_are_rejected_with_a_message_and_the_node_stays_up(sim, fields, expected):
    from geometry_msgs.msg import Point32, Polygon
    node, client = sim
    if 'polygon' in fields:
        fields['polygon'] = Polygon(points=[Point32(x=float(x), y=float(y)) for x, y in fields['polygon']])
    response = client.reset(**fields)
    assert not response.success
    assert response.message.startswith('reset rejected') and expected in response.message
    assert node.process.poll() is None
    assert client.reset(shape='object3').success


def test_randomized_reset_is_deterministic_per_seed(sim):
    _, client = sim
    a = client.reset(shape='object5', randomize=True, seed=7)
    b = client.reset(shape='object5', randomize=True, seed=7)
    c = client.reset(shape='object5', randomize=True, seed=8)
    assert a.success and b.success and c.success
    assert (a.x, a.y, a.yaw, a.pcom_x, a.pcom_y) == (b.x, b.y, b.yaw, b.pcom_x, b.pcom_y)
    assert (a.x, a.y) != (c.x, c.y)
    assert max(abs(a.x), abs(a.y)) <= 0.28


def test_an_object_pushed_off_the_table_ends_the_episode(sim):
    _, client = sim
    assert client.reset(shape='object1', x=0.26, y=0.0, yaw=0.0).success
    outcome = client.push((0.2, 0.0), (0.3, 0.0), speed=0.2)
    assert outcome.success and outcome.fell_off, outcome.message
    assert 'fell off' in outcome.message
    after = client.push((0.0, 0.1), (0.0, 0.12))
    assert not after.success and 'reset' in after.message
