"""Every push_msgs type survives a trip through DDS between two processes."""
from pathlib import Path

import pytest
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

from interface_types import fill_message, push_msgs_types, type_name
from relay_types import topic_suffix
from ros_helpers import Endpoints, python_process, spin_until

TYPES = push_msgs_types()


def test_push_msgs_defines_the_interfaces_the_graph_needs():
    names = {type_name(t) for t in TYPES}
    for expected in ('push_msgs/Push', 'push_msgs/ContactFeatures', 'push_msgs/ObjectObservation',
                     'push_msgs/Episode', 'push_msgs/ExecutePush_Goal', 'push_msgs/PushToPose_Goal',
                     'push_msgs/PushToPose_Feedback', 'push_msgs/ResetScene_Request'):
        assert expected in names


@pytest.fixture(scope='module')
def relay(tmp_path_factory):
    proc = python_process(Path(__file__).with_name('relay_types.py'),
                          log_dir=tmp_path_factory.mktemp('relay'))
    proc.wait_until_up(30, Endpoints('type_relay', subscriptions=[f'/roundtrip/in/{topic_suffix(t)}' for t in TYPES]))
    yield proc
    assert proc.interrupt() == 0, proc.log()


@pytest.fixture(scope='module')
def node():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('roundtrip_test', context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.mark.parametrize('msg_type', TYPES, ids=type_name)
def test_round_trip_through_another_process(relay, node, msg_type):
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    suffix = topic_suffix(msg_type)
    sent = fill_message(msg_type(), seed=3)
    assert sent != msg_type(), 'the sample must differ from the default message'
    received = []
    sub = node.create_subscription(msg_type, f'/roundtrip/out/{suffix}', received.append, qos)
    pub = node.create_publisher(msg_type, f'/roundtrip/in/{suffix}', qos)
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0, 20)
        pub.publish(sent)
        assert spin_until(node, lambda: received, 10), f'no echo of {type_name(msg_type)}'
        assert received[0] == sent
    finally:
        node.destroy_subscription(sub)
        node.destroy_publisher(pub)
