"""`ros2 interface list|show` in ros2cli jazzy's form, and how values typed on the command
line fill a message (service call, send_goal, topic pub): no graph needed."""
import subprocess

import pytest
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import CameraInfo

from push_bringup.executables import find_executable
from push_bringup.message_fill import MessageFieldError, fill_message, parse_values
from push_msgs.action import PushToPose
from push_msgs.srv import ResetScene


def ros2(*args, stdin=None):
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=60, input=stdin)


def test_interface_list_groups_the_installed_types():
    result = ros2('interface', 'list')
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    messages, services, actions = (lines.index(title) for title in ('Messages:', 'Services:', 'Actions:'))
    assert messages == 0 < services < actions
    assert '    push_msgs/msg/ObjectObservation' in lines[messages:services]
    assert '    geometry_msgs/msg/PointStamped' in lines[messages:services]
    assert '    push_msgs/srv/ResetScene' in lines[services:actions]
    assert lines[actions + 1:] == ['    push_msgs/action/ExecutePush', '    push_msgs/action/PushToPose']
    assert all(line.startswith('    ') for i, line in enumerate(lines) if i not in (messages, services, actions))
    assert ros2('interface', 'list', '-a').stdout == \
        'Actions:\n    push_msgs/action/ExecutePush\n    push_msgs/action/PushToPose\n'


def test_interface_show_expands_nested_types_by_tabs_without_their_comments():
    result = ros2('interface', 'show', 'geometry_msgs/msg/PointStamped')
    assert result.stdout == (
        '# This represents a Point with reference coordinate frame and timestamp\n'
        '\n'
        'std_msgs/Header header\n'
        '\tbuiltin_interfaces/Time stamp\n'
        '\t\tint32 sec\n'
        '\t\tuint32 nanosec\n'
        '\tstring frame_id\n'
        'Point point\n'
        '\tfloat64 x\n'
        '\tfloat64 y\n'
        '\tfloat64 z\n')


def test_interface_show_of_a_service_without_comments():
    result = ros2('interface', 'show', 'push_msgs/srv/ResetScene', '--no-comments')
    lines = result.stdout.splitlines()
    assert lines[:6] == ['string shape', 'geometry_msgs/Polygon polygon', '\tPoint32[] points',
                         '\t\tfloat32 x', '\t\tfloat32 y', '\t\tfloat32 z']
    assert lines.count('---') == 1 and not any('#' in line or not line for line in lines)
    assert lines[-1] == 'uint32 episode'


def test_interface_show_of_an_action_keeps_its_comments_and_reads_stdin():
    result = ros2('interface', 'show', '-', stdin='push_msgs/action/PushToPose\n')
    lines = result.stdout.splitlines()
    assert lines.count('---') == 2
    assert lines[0].startswith('# ') and 'uint8 GOAL_POSE = 0' in lines
    position = lines.index('geometry_msgs/Point target_position')
    assert lines[position + 1:position + 4] == ['\tfloat64 x', '\tfloat64 y', '\tfloat64 z']
    push = lines.index('Push push')
    assert lines[push + 1] == '\tgeometry_msgs/Point start' and lines[push + 2] == '\t\tfloat64 x'


@pytest.mark.parametrize('name, message', [
    ('push_msgs/msg/Nope', "Could not find the interface '"),
    ('nobody_msgs/msg/Thing', "Unknown package 'nobody_msgs'"),
    ('push_msgs/Push', "Invalid name 'push_msgs/Push'. Expected three parts separated by '/'"),
])
def test_interface_show_names_what_it_cannot_find(name, message):
    result = ros2('interface', 'show', name)
    assert result.returncode == 1 and result.stderr.startswith(message), result.stderr


def test_values_fill_nested_fields_sequences_and_arrays():
    goal = PushToPose.Goal()
    fill_message(goal, parse_values('{target_position: {x: 0.1, y: -0.2}, target_rotation: 3, num_samples: 50}'))
    assert (goal.target_position.x, goal.target_position.y, goal.target_rotation, goal.num_samples) == \
        (0.1, -0.2, 3.0, 50)
    request = ResetScene.Request()
    fill_message(request, parse_values('{shape: object3, polygon: {points: [{x: 1, y: 2}, {x: -1}]}}'))
    assert [(p.x, p.y) for p in request.polygon.points] == [(1.0, 2.0), (-1.0, 0.0)]
    info = CameraInfo()
    fill_message(info, {'k': [1, 0, 2, 0, 1, 3, 0, 0, 1], 'd': [0.5]})
    assert info.k.tolist() == [1.0, 0.0, 2.0, 0.0, 1.0, 3.0, 0.0, 0.0, 1.0] and list(info.d) == [0.5]
    point = PointStamped()
    (setter,) = fill_message(point, {'header': 'auto'}, expand_header_auto=True)
    setter(type(point.header.stamp)(sec=5, nanosec=6))
    assert (point.header.stamp.sec, point.header.stamp.nanosec) == (5, 6)
    assert parse_values('') == {} and parse_values('   ') == {}


@pytest.mark.parametrize('values, message', [
    ({'num_samples': 1.5}, 'num_samples: expected an integer (uint32), got 1.5'),
    ({'mode': 300}, 'mode: 300 is out of range for uint8 [0, 255]'),
    ({'target_position': {'w': 1}}, "target_position.w: geometry_msgs/msg/Point has no field 'w' (fields: x, y, z)"),
    ({'target_rotation': 'half'}, "target_rotation: expected a number (double), got 'half'"),
    ({'target_rotation': True}, 'target_rotation: expected a number (double), got True'),
    ({'target_mask': {'data': 'x'}}, "target_mask.data: expected a list, got 'x'"),
    ({'target_mask': {'data': [1, 256]}}, 'target_mask.data[1]: 256 is out of range for uint8 [0, 255]'),
])
def test_values_that_do_not_fit_name_the_field(values, message):
    with pytest.raises(MessageFieldError) as error:
        fill_message(PushToPose.Goal(), values)
    assert str(error.value) == message


def test_fixed_arrays_take_exactly_their_size():
    with pytest.raises(MessageFieldError, match=r'^k: expected 9 values, got 2$'):
        fill_message(CameraInfo(), {'k': [1.0, 2.0]})
    with pytest.raises(MessageFieldError, match=r"^values: expected a YAML mapping"):
        parse_values('[1, 2]')
    with pytest.raises(MessageFieldError, match=r'^goal: not valid YAML'):
        parse_values('{a: [', 'goal')
