"""Schema text as rosbag2 builds it, QoS YAML both ways, messages as `topic echo` YAML."""
import array

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PointStamped, Polygon, Point32
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Empty

from push_bringup import message_yaml, qos_yaml
from push_bringup.executables import package_prefix
from push_bringup.message_definitions import (SEPARATOR, UnknownMessageType, import_message_type,
                                              message_definition, msg_dependencies, msg_file_text)


def msg(package, name):
    return (package_prefix(package) / 'share' / package / 'msg' / f'{name}.msg').read_text()


def test_point_stamped_is_its_file_then_each_dependency_depth_first():
    expected = (msg('geometry_msgs', 'PointStamped')
                + f'\n{SEPARATOR}\nMSG: geometry_msgs/Point\n' + msg('geometry_msgs', 'Point')
                + f'\n{SEPARATOR}\nMSG: std_msgs/Header\n' + msg('std_msgs', 'Header')
                + f'\n{SEPARATOR}\nMSG: builtin_interfaces/Time\n' + msg('builtin_interfaces', 'Time'))
    assert message_definition('geometry_msgs/msg/PointStamped') == expected
    assert len(SEPARATOR) == 80 and set(SEPARATOR) == {'='}


def test_push_msgs_dependencies_each_once_sorted():
    text = message_definition('push_msgs/msg/ExecutedPush')
    headers = [line for line in text.splitlines() if line.startswith('MSG: ')]
    # sorted at each level, nested ones right after their parent, each type once
    assert headers == ['MSG: builtin_interfaces/Time', 'MSG: push_msgs/Push', 'MSG: geometry_msgs/Point',
                       'MSG: std_msgs/Header']


@pytest.fixture
def fake_prefix(tmp_path):
    """An install prefix with a package fake_msgs, found through its ament index marker."""
    (tmp_path / 'share/ament_index/resource_index/packages').mkdir(parents=True)
    (tmp_path / 'share/ament_index/resource_index/packages/fake_msgs').write_text('')
    (tmp_path / 'share/fake_msgs/msg').mkdir(parents=True)
    (tmp_path / 'share/fake_msgs/msg/A.msg').write_text(
        '# Foo comment_not_a_field\nHeader header\nB b\nfake_msgs/B[] bs\nB[<=3] bounded\n'
        'string<=5 s\nuint8 X=1\nint32[4] fixed 0\n')
    (tmp_path / 'share/fake_msgs/msg/B.msg').write_text('float64 x\r\n')
    return str(tmp_path)


def test_local_types_belong_to_the_package_and_plain_header_is_std_msgs(fake_prefix):
    text = msg_file_text('fake_msgs', 'A', fake_prefix)
    assert msg_dependencies(text, 'fake_msgs') == ['fake_msgs/B', 'std_msgs/Header']
    # verbatim: the CR LF of B.msg is kept
    assert msg_file_text('fake_msgs', 'B', fake_prefix) == 'float64 x\r\n'


def test_unknown_types_name_what_is_missing(fake_prefix):
    with pytest.raises(UnknownMessageType, match="Package 'no_such_msgs' not found"):
        message_definition('no_such_msgs/msg/Thing')
    with pytest.raises(UnknownMessageType, match='no definition .*Nope.msg'):
        message_definition('fake_msgs/msg/Nope', fake_prefix)
    with pytest.raises(UnknownMessageType, match="expected 'package/msg/Type'"):
        message_definition('not a type')
    with pytest.raises(UnknownMessageType, match='not installed'):
        import_message_type('no_such_msgs/msg/Thing')
    with pytest.raises(UnknownMessageType, match='has no message Nope'):
        import_message_type('geometry_msgs/msg/Nope')
    assert import_message_type('push_msgs/msg/ExecutedPush').__name__ == 'ExecutedPush'
    # the types of hidden action topics, e.g. /execute_push/_action/feedback
    assert import_message_type('push_msgs/action/ExecutePush_FeedbackMessage').__name__ == \
        'ExecutePush_FeedbackMessage'
    assert import_message_type('push_msgs/srv/ResetScene_Request').__name__ == 'ResetScene_Request'


def test_qos_yaml_is_rosbag2s_jazzy_form_and_reads_back():
    offered = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(nanoseconds=qos_yaml.INFINITE_NS),
                         lifespan=Duration(seconds=10))
    text = qos_yaml.profiles_to_yaml([offered, qos_profile_sensor_data])
    lines = text.splitlines()
    assert lines[:7] == ['- history: keep_last', '  depth: 1', '  reliability: reliable',
                         '  durability: transient_local', '  deadline:', '    sec: 9223372036',
                         '    nsec: 854775807']
    assert lines[-1] == '  avoid_ros_namespace_conventions: false' and not text.endswith('\n')
    assert yaml.safe_load(text)[1]['reliability'] == 'best_effort'
    back = qos_yaml.profiles_from_yaml(text)
    assert [qos_yaml.profile_to_dict(p) for p in back] == yaml.safe_load(text)
    assert qos_yaml.profiles_from_yaml('[]') == [] and qos_yaml.profiles_from_yaml('') == []


def test_qos_yaml_of_older_bags_and_bad_text():
    (old,) = qos_yaml.profiles_from_yaml('- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n')
    assert (old.history, old.reliability, old.durability) == (
        HistoryPolicy.KEEP_LAST, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.TRANSIENT_LOCAL)
    with pytest.raises(qos_yaml.QosYamlError, match='reliability'):
        qos_yaml.profiles_from_yaml('- reliability: sometimes\n')
    with pytest.raises(qos_yaml.QosYamlError, match='sequence'):
        qos_yaml.profiles_from_yaml('history: keep_last\n')


def test_playback_offers_the_recorded_qos_when_publishers_agreed():
    latched = QoSProfile(depth=0, history=HistoryPolicy.UNKNOWN, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    qos, warning = qos_yaml.playback_qos(qos_yaml.profiles_from_yaml(qos_yaml.profiles_to_yaml([latched])))
    assert warning is None
    assert (qos.history, qos.depth, qos.durability) == (HistoryPolicy.KEEP_LAST, 10, DurabilityPolicy.TRANSIENT_LOCAL)
    qos, warning = qos_yaml.playback_qos([latched, qos_profile_sensor_data])
    assert 'different QoS' in warning and qos.durability == DurabilityPolicy.VOLATILE


def test_qos_overrides_by_topic_replace_only_the_keys_given():
    overrides = qos_yaml.overrides_from_yaml('/camera/image_raw:\n  reliability: best_effort\n  depth: 5\n'
                                             '/pcom: {durability: volatile, deadline: {sec: 1, nsec: 0}}\n')
    requested = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
    image = qos_yaml.with_override(requested, overrides['/camera/image_raw'])
    assert (image.reliability, image.depth, image.durability) == (
        ReliabilityPolicy.BEST_EFFORT, 5, DurabilityPolicy.TRANSIENT_LOCAL)
    pcom = qos_yaml.with_override(requested, overrides['/pcom'])
    assert (pcom.durability, pcom.deadline, pcom.reliability) == (
        DurabilityPolicy.VOLATILE, Duration(seconds=1), ReliabilityPolicy.RELIABLE)
    assert qos_yaml.with_override(requested, None) == requested


@pytest.mark.parametrize('text,message', [
    ('/a: {reliability: sometimes}', "/a: reliability 'sometimes' is not one of"),
    ('/a: {relaibility: best_effort}', r"/a: unknown QoS key\(s\) \['relaibility'\]"),
    ('/a: {depth: -1}', '/a: depth must be a non-negative integer'),
    ('- /a', 'expected a mapping of topic names to QoS profiles'),
    ('/a: [1', 'not YAML'),
])
def test_bad_qos_overrides_name_the_topic_and_key(text, message):
    with pytest.raises(qos_yaml.QosYamlError, match=message):
        qos_yaml.overrides_from_yaml(text, 'overrides.yaml')


def test_echo_yaml_of_a_stamped_point():
    point = PointStamped()
    point.header.stamp.sec, point.header.stamp.nanosec = 3, 7
    point.header.frame_id = 'table'
    point.point.x, point.point.y = 0.5, -1e-05
    assert message_yaml.echo_text(point) == (
        'header:\n  stamp:\n    sec: 3\n    nanosec: 7\n  frame_id: table\n'
        'point:\n  x: 0.5\n  y: -1.0e-05\n  z: 0.0\n---\n')


def test_echo_yaml_cuts_long_arrays_and_handles_numpy_and_quoting():
    image = Image(height=1, width=200, encoding='rgb8', step=600)
    image.data = array.array('B', range(200))
    text = message_yaml.to_yaml(image)
    lines = text.splitlines()
    data = lines.index('data:')
    assert lines[data + 1:data + 3] == ['- 0', '- 1']
    assert lines[data + 128] == '- 127' and lines[data + 129] == "- '...'"
    assert len(message_yaml.to_yaml(image, truncate_length=None).splitlines()) == len(lines) + 200 - 129
    info = CameraInfo(k=np.arange(9, dtype=float), distortion_model='plumb_bob')
    parsed = yaml.safe_load(message_yaml.to_yaml(info))
    assert parsed['k'] == list(map(float, range(9))) and parsed['d'] == []
    assert parsed['header']['frame_id'] == ''
    assert "frame_id: ''" in message_yaml.to_yaml(info)
    polygon = Polygon(points=[Point32(x=1.0), Point32(y=2.0)])
    assert message_yaml.to_yaml(polygon).startswith('points:\n- x: 1.0\n  y: 0.0\n  z: 0.0\n- x: 0.0\n')
    assert message_yaml.to_yaml(Empty()) == '{}\n'
    assert message_yaml.echo_text(0.25) == '0.25\n---\n'
