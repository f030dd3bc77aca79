"""`ros2 topic echo` output forms, for every message type the graph publishes, against
texts written out from ros2cli jazzy's documented behaviour (rosidl_runtime_py's
message_to_ordereddict + PyYAML, `print()` for a non-message `--field`):

- `--no-arr`: `<array type: double[9]>` for fixed arrays, `<sequence type: double,
  length: 5>` for unbounded sequences, IDL element names (`uint8`, `float`,
  `geometry_msgs/msg/Point32`), empty ones too;
- `--flow-style`: block mappings, inline lists (a list of messages: inline mappings);
- `--field` on an array: Python's str() of the value (numpy: `[1. 0. 2.]`).
"""
import array
import subprocess

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Point32, PointStamped, PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import Marker, MarkerArray

from push_bringup.executables import find_executable
from push_bringup.message_yaml import echo_text
from push_msgs.msg import ContactFeatures, Episode, ExecutedPush, ObjectObservation, Push

HEADER = "header:\n  stamp:\n    sec: 4\n    nanosec: 25\n  frame_id: table\n"


def stamped(message):
    message.header.stamp.sec, message.header.stamp.nanosec = 4, 25
    message.header.frame_id = 'table'
    return message


def camera_info():
    info = stamped(CameraInfo(height=184, width=184, distortion_model='plumb_bob'))
    info.d = [0.0, 0.0, 0.0, 0.0, 0.0]
    info.k = [240.5, 0.0, 92.0, 0.0, 240.5, 92.0, 0.0, 0.0, 1.0]
    info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.p = [240.5, 0.0, 92.0, 0.0, 0.0, 240.5, 92.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info


CAMERA_INFO_TAIL = ("binning_x: 0\nbinning_y: 0\n"
                    "roi:\n  x_offset: 0\n  y_offset: 0\n  height: 0\n  width: 0\n  do_rectify: false\n---\n")
CAMERA_INFO_HEAD = HEADER + "height: 184\nwidth: 184\ndistortion_model: plumb_bob\n"


def test_camera_info_no_arr_names_fixed_arrays_and_sequences():
    assert echo_text(camera_info(), no_arr=True) == (
        CAMERA_INFO_HEAD
        + "d: '<sequence type: double, length: 5>'\n"
        "k: '<array type: double[9]>'\n"
        "r: '<array type: double[9]>'\n"
        "p: '<array type: double[12]>'\n" + CAMERA_INFO_TAIL)


def test_camera_info_flow_style_keeps_mappings_in_block_and_lists_inline():
    assert echo_text(camera_info(), flow_style=True) == (
        CAMERA_INFO_HEAD
        + "d: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
        "k: [240.5, 0.0, 92.0, 0.0, 240.5, 92.0, 0.0, 0.0, 1.0]\n"
        "r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
        "p: [240.5, 0.0, 92.0, 0.0, 0.0, 240.5, 92.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n" + CAMERA_INFO_TAIL)


def test_field_on_an_array_prints_the_python_value():
    info = camera_info()
    assert echo_text(info.k) == '[240.5   0.   92.    0.  240.5  92.    0.    0.    1. ]\n---\n' == \
        f'{np.array(info.k)}\n---\n'
    assert echo_text(info.d) == "array('d', [0.0, 0.0, 0.0, 0.0, 0.0])\n---\n"
    assert echo_text(info.width) == '184\n---\n' and echo_text(info.distortion_model) == 'plumb_bob\n---\n'


def image():
    message = stamped(Image(height=1, width=2, encoding='rgb8', is_bigendian=0, step=6))
    message.data = array.array('B', [255, 0, 0, 9, 8, 7])
    return message


IMAGE_HEAD = HEADER + "height: 1\nwidth: 2\nencoding: rgb8\nis_bigendian: 0\nstep: 6\n"


def test_image_forms():
    assert echo_text(image(), no_arr=True) == IMAGE_HEAD + "data: '<sequence type: uint8, length: 6>'\n---\n"
    assert echo_text(image(), flow_style=True) == IMAGE_HEAD + "data: [255, 0, 0, 9, 8, 7]\n---\n"
    assert echo_text(image()) == IMAGE_HEAD + "data:\n- 255\n- 0\n- 0\n- 9\n- 8\n- 7\n---\n"
    assert echo_text(image(), no_str=True).startswith(
        "header:\n  stamp:\n    sec: 4\n    nanosec: 25\n  frame_id: '<string length: <5>>'\n")


def observation():
    message = stamped(ObjectObservation(episode=3, status=0, message='ok', area=0.0021, yaw=0.5))
    message.mask = Image(height=0, width=0, encoding='mono8', step=0)
    message.vcom.x, message.vcom.y, message.vcom.z = 0.1, -0.2, 0.01
    message.contour.points = [Point32(x=0.5, y=0.25, z=0.0), Point32(x=-0.5, y=0.25, z=0.0)]
    message.pose.position.x = 0.1
    return message


def _observation_text(mask_data, points):
    return (HEADER + "episode: 3\nstatus: 0\nmessage: ok\n"
            "mask:\n  header:\n    stamp:\n      sec: 0\n      nanosec: 0\n    frame_id: ''\n"
            f"  height: 0\n  width: 0\n  encoding: mono8\n  is_bigendian: 0\n  step: 0\n  data: {mask_data}\n"
            "vcom:\n  x: 0.1\n  y: -0.2\n  z: 0.01\n"
            f"contour:\n  points: {points}\n"
            "area: 0.0021\n"
            "pose:\n  position:\n    x: 0.1\n    y: 0.0\n    z: 0.0\n"
            "  orientation:\n    x: 0.0\n    y: 0.0\n    z: 0.0\n    w: 1.0\n"
            "yaw: 0.5\n---\n")


def test_observation_forms_reach_nested_arrays():
    assert echo_text(observation(), no_arr=True) == _observation_text(
        "'<sequence type: uint8, length: 0>'", "'<sequence type: geometry_msgs/msg/Point32, length: 2>'")
    assert echo_text(observation(), flow_style=True) == _observation_text(
        '[]', '[{x: 0.5, y: 0.25, z: 0.0}, {x: -0.5, y: 0.25, z: 0.0}]')
    block = echo_text(observation())
    assert "contour:\n  points:\n  - x: 0.5\n    y: 0.25\n    z: 0.0\n  - x: -0.5\n" in block


def markers():
    marker = stamped(Marker(ns='candidates', id=7, type=Marker.POINTS, action=Marker.ADD))
    marker.points = [Point(x=0.1, y=0.2, z=0.0)]
    return MarkerArray(markers=[marker])


def test_marker_array_forms():
    assert echo_text(markers(), no_arr=True) == \
        "markers: '<sequence type: visualization_msgs/msg/Marker, length: 1>'\n---\n"
    flow = echo_text(markers(), flow_style=True)
    assert flow.startswith("markers: [{header: {stamp: {sec: 4, nanosec: 25}, frame_id: table}, ns: candidates, "
                           "id: 7, type: 8, action: 0, pose: {position: {x: 0.0, y: 0.0, z: 0.0}, ")
    assert "points: [{x: 0.1, y: 0.2, z: 0.0}], colors: [], texture_resource: ''" in flow
    assert flow.endswith("mesh_file: {filename: '', data: []}, mesh_use_embedded_materials: false}]\n---\n")
    assert flow.count('\n') == 2


PUSH = Push()
PUSH.start.x, PUSH.end.x, PUSH.speed = -0.05, -0.025, 0.05
PUSH_TEXT = "push:\n  start:\n    x: -0.05\n    y: 0.0\n    z: 0.0\n  end:\n    x: -0.025\n    y: 0.0\n    z: 0.0\n  speed: 0.05\n"
NO_ARRAYS = [
    (stamped(PointStamped()), HEADER + "point:\n  x: 0.0\n  y: 0.0\n  z: 0.0\n---\n"),
    (stamped(PoseStamped()), HEADER + "pose:\n  position:\n    x: 0.0\n    y: 0.0\n    z: 0.0\n"
     "  orientation:\n    x: 0.0\n    y: 0.0\n    z: 0.0\n    w: 1.0\n---\n"),
    (stamped(Episode(id=2, shape='object3', active=True, message='')),
     HEADER + "id: 2\nshape: object3\nactive: true\nmessage: ''\n---\n"),
    (stamped(ExecutedPush(before_stamp=Time(sec=3, nanosec=5), episode=2, push=PUSH, touched=True, fell_off=False)),
     HEADER + "before_stamp:\n  sec: 3\n  nanosec: 5\nepisode: 2\n" + PUSH_TEXT + "touched: true\nfell_off: false\n---\n"),
    (stamped(ContactFeatures(push=PUSH, in_contact=True, travel_before_contact=0.004)),
     HEADER + PUSH_TEXT + "in_contact: true\ncontact_point:\n  x: 0.0\n  y: 0.0\n  z: 0.0\n"
     "normal:\n  x: 0.0\n  y: 0.0\n  z: 0.0\ntravel_before_contact: 0.004\n---\n"),
    (Clock(clock=Time(sec=1, nanosec=2)), "clock:\n  sec: 1\n  nanosec: 2\n---\n"),
]


@pytest.mark.parametrize('message, text', NO_ARRAYS, ids=lambda v: type(v).__name__ if not isinstance(v, str) else '')
def test_types_without_arrays_print_the_same_in_every_form(message, text):
    assert echo_text(message) == text
    assert echo_text(message, no_arr=True) == text
    assert echo_text(message, flow_style=True) == text


# ---------------------------------------------------------------- the command itself
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ros2(*args, timeout=60):
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def camera_info_topic(ros_node):
    ros_node.create_publisher(CameraInfo, '/bringup_test/camera_info', LATCHED).publish(camera_info())
    return '/bringup_test/camera_info'


@pytest.mark.parametrize('flags, expected', [
    (['--no-arr'], lambda: echo_text(camera_info(), no_arr=True)),
    (['--flow-style'], lambda: echo_text(camera_info(), flow_style=True)),
    (['--field', 'k'], lambda: echo_text(camera_info().k)),
    (['--field', 'roi.width'], lambda: '0\n---\n'),
])
def test_the_command_prints_the_forms(camera_info_topic, flags, expected):
    result = ros2('topic', 'echo', camera_info_topic, '--once', *flags)
    assert result.returncode == 0, result.stderr
    assert result.stdout == expected()
