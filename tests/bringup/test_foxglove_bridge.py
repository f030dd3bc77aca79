"""The Foxglove live view: `ros2 run push_bringup foxglove_bridge` serves the graph's
topics over Foxglove's WebSocket protocol on loopback; a client receives the channel
advertisements (cdr, with the ros2msg schema a bag stores) and decodes an image of the
sim and a /pcom message from the CDR bytes it is sent. The shipped layout is the one
foxglove-sdk's layout model builds."""
import json
import socket
import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import PointStamped
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image

from conftest import SIM_PARAMS
from foxglove_ws_client import MESSAGE_DATA, FoxgloveClient, message_data
from push_bringup import foxglove_layout
from push_bringup.foxglove_bridge import ANNOTATED_IMAGE_TOPIC
from push_bringup.message_definitions import message_definition
from ros_helpers import Endpoints, NodeProcess

REPO = Path(__file__).resolve().parents[2]
WANTED = {'/camera/image_raw': 'sensor_msgs/msg/Image', '/pcom': 'geometry_msgs/msg/PointStamped',
          '/live_view/annotated_image': 'sensor_msgs/msg/Image'}
CAMERA_FRAME = b'overhead_camera_optical'      # the sim's camera info frame


def free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def connect(port, bridge, timeout=60):
    """A client, once the bridge serves: its process starts the server before it creates
    its annotated-image publisher, so that publisher in the graph is the event (no retry
    loop on the socket)."""
    bridge.wait_until_up(timeout, Endpoints('foxglove_bridge', publishers=[ANNOTATED_IMAGE_TOPIC]))
    return FoxgloveClient('127.0.0.1', port, timeout=timeout)


@pytest.fixture(scope='module')
def sim_here(ros_domain_id, bringup_logs):
    """A sim node in this module's DDS domain (the session's `sim` lives in the first one)."""
    node = NodeProcess('push_sim', 'sim', params=SIM_PARAMS, log_dir=bringup_logs)
    yield node
    assert node.interrupt() == 0, node.log()


@pytest.fixture
def pcom_publisher(ros_node):
    """Publishes /pcom at 10 Hz (the bridge forwards what arrives once a client subscribed)."""
    publisher = ros_node.create_publisher(PointStamped, '/pcom', 10)
    message = PointStamped()
    message.header.frame_id = 'table'
    message.point.x, message.point.y = 0.031, -0.042
    done = threading.Event()

    def publish():
        while not done.wait(0.1):
            publisher.publish(message)

    thread = threading.Thread(target=publish)
    thread.start()
    yield message
    done.set()
    thread.join()


def test_the_bridge_serves_images_and_pcom_to_a_websocket_client(sim_here, pcom_publisher, bringup_logs):
    port = free_port()
    bridge = NodeProcess('push_bringup', 'foxglove_bridge', args=['--port', str(port)], log_dir=bringup_logs)
    client = None
    try:
        client = connect(port, bridge)
        assert client.protocol == 'foxglove.sdk.v1'
        info = client.receive()
        assert info['op'] == 'serverInfo' and info['name'] == 'push_bringup'
        channels = {}
        deadline = time.monotonic() + 60
        while not {*WANTED, '/tf'} <= set(channels):          # advertised as the bridge discovers them
            assert time.monotonic() < deadline, f'advertised only {sorted(channels)}; {bridge.log()}'
            message = client.receive()
            if isinstance(message, dict) and message['op'] == 'advertise':
                channels.update({channel['topic']: channel for channel in message['channels']})
        for topic, type_name in WANTED.items():
            channel = channels[topic]
            assert (channel['encoding'], channel['schemaName'], channel['schemaEncoding']) == \
                ('cdr', type_name, 'ros2msg')
            assert channel['schema'] == message_definition(type_name)
        assert all(channel['encoding'] == 'cdr' for topic, channel in channels.items() if topic != '/tf')
        # The camera's extrinsics (from /camera/pose) as a Foxglove transform.
        assert channels['/tf']['schemaName'] == 'foxglove.FrameTransforms'
        subscriptions = {1: '/camera/image_raw', 2: '/pcom', 3: '/tf', 4: '/live_view/annotated_image'}
        client.send_json({'op': 'subscribe', 'subscriptions': [
            {'id': sid, 'channelId': channels[topic]['id']} for sid, topic in subscriptions.items()]})
        decoded = {}
        deadline = time.monotonic() + 60
        types = {'/camera/image_raw': Image, '/pcom': PointStamped, '/live_view/annotated_image': Image}
        while len(decoded) < len(subscriptions):
            assert time.monotonic() < deadline, f'received only {sorted(decoded)}; {bridge.log()}'
            message = client.receive()
            if isinstance(message, tuple) and message[0] == MESSAGE_DATA:
                subscription, log_time, data = message_data(message[1])
                topic = subscriptions[subscription]
                decoded[topic] = deserialize_message(data, types[topic]) if topic in types else data
                assert log_time > 0
        assert CAMERA_FRAME in decoded['/tf'] and b'table' in decoded['/tf']
        size = SIM_PARAMS['world.image_size']
        for topic in ('/camera/image_raw', '/live_view/annotated_image'):
            image = decoded[topic]
            assert (image.width, image.height, image.encoding, len(image.data)) == (size, size, 'rgb8', size * size * 3)
            assert image.header.frame_id == CAMERA_FRAME.decode()
        pcom = decoded['/pcom']
        assert (pcom.header.frame_id, pcom.point.x, pcom.point.y) == ('table', 0.031, -0.042)
    finally:
        if client is not None:
            client.close()
        code = bridge.interrupt()      # kills it if SIGINT does not stop it in 10 s
    assert code == 0, bridge.log()


def test_the_bridge_names_a_port_it_cannot_have(bringup_logs):
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        bridge = NodeProcess('push_bringup', 'foxglove_bridge', args=['--port', str(port)], log_dir=bringup_logs)
        assert bridge.process.wait(60) == 1
        log = bridge.log()
        bridge.close()
    assert f'error: cannot serve on 127.0.0.1:{port}: ' in log and 'Address already in use' in log


def test_the_shipped_layout_is_the_sdks_and_shows_the_image_markers_and_pcom():
    source = REPO / 'ros2_ws' / 'src' / 'push_bringup' / 'layouts' / foxglove_layout.LAYOUT_NAME
    shipped = source.read_text()
    assert shipped == foxglove_layout.layout_text(), f'regenerate it: python -m push_bringup.foxglove_layout {source}'
    assert foxglove_layout.installed_layout().read_text() == shipped
    layout = json.loads(shipped)
    panels = {}

    def walk(node):
        if node.get('type') == 'panel':
            panels[node['panelType']] = node['config']
        for item in node.get('items', []):
            walk(item['content'])

    walk(layout['content'])
    assert set(panels) == {'Image', 'ThreeDee', 'Plot'}
    assert panels['Image']['imageMode'] == {'imageTopic': '/live_view/annotated_image',
                                            'calibrationTopic': '/camera/camera_info'}
    assert panels['Image']['topics'] == panels['ThreeDee']['topics'] == {'/planner/markers': {'visible': True}}
    assert [series['value'] for series in panels['Plot']['paths']][:2] == ['/pcom.point.x', '/pcom.point.y']
