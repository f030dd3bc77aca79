"""The wheel install's `ros2` command: run, topic list/echo/hz, bag info, usage errors."""
import re
import subprocess
import threading
import time

import pytest
from geometry_msgs.msg import PointStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import ros2 as ros2_process
from ros_helpers import Endpoints, spin_until
from push_bringup.bag_reader import BagReader
from push_bringup.executables import find_executable

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TOPIC = '/bringup_test/point'


def ros2(*args, timeout=60):
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def point_publisher(ros_node):
    publisher = ros_node.create_publisher(PointStamped, TOPIC, LATCHED)
    message = PointStamped()
    message.header.stamp.sec, message.header.stamp.nanosec = 12, 500000000
    message.header.frame_id = 'table'
    message.point.x, message.point.y = 0.1, -0.25
    publisher.publish(message)
    return ros_node


def test_echo_once_prints_the_message_as_ros2cli_does(point_publisher):
    result = ros2('topic', 'echo', TOPIC, '--once', '--timeout', '30')
    assert result.returncode == 0, result.stderr
    assert result.stdout == (
        'header:\n'
        '  stamp:\n'
        '    sec: 12\n'
        '    nanosec: 500000000\n'
        '  frame_id: table\n'
        'point:\n'
        '  x: 0.1\n'
        '  y: -0.25\n'
        '  z: 0.0\n'
        '---\n')
    field = ros2('topic', 'echo', TOPIC, 'geometry_msgs/msg/PointStamped', '--once', '--field', 'point.x',
                 '--timeout', '30')
    assert (field.returncode, field.stdout) == (0, '0.1\n---\n'), field.stderr
    bad = ros2('topic', 'echo', TOPIC, '--once', '--field', 'point.w', '--timeout', '30')
    assert bad.returncode == 1 and "invalid field 'point.w'" in bad.stderr


def listing_with(line, *args, deadline_s=30.0):
    """`ros2 topic list ARGS` run until its output has `line`: a run's --spin-time is
    how long it waits for discovery, which a loaded machine can outlast (as ros2cli)."""
    deadline = time.monotonic() + deadline_s
    while True:
        result = ros2('topic', 'list', *args, '--spin-time', '2')
        assert result.returncode == 0, result.stderr
        lines = result.stdout.splitlines()
        if line in lines or time.monotonic() > deadline:
            return lines


def test_topic_list_shows_names_and_types(point_publisher):
    assert f'{TOPIC} [geometry_msgs/msg/PointStamped]' in listing_with(f'{TOPIC} [geometry_msgs/msg/PointStamped]',
                                                                        '-t')
    names = listing_with(TOPIC)
    assert TOPIC in names and names == sorted(names)


def test_topic_hz_reports_the_rate_in_ros2clis_form(ros_node, bringup_logs):
    publisher = ros_node.create_publisher(PointStamped, '/bringup_test/hz', 10)
    done = threading.Event()

    def publish():
        while not done.wait(0.05):
            publisher.publish(PointStamped())

    thread = threading.Thread(target=publish)
    thread.start()
    hz = ros2_process('topic', 'hz', '/bringup_test/hz', '--window', '20', log_dir=bringup_logs)

    def reports():
        return re.findall(r'average rate: (\d+\.\d{3})\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s '
                          r'std dev: \d+\.\d{5}s window: (\d+)\n', hz.log())
    try:
        # What is under test is hz's report: wait for one over a full window of 20.
        assert spin_until(ros_node, lambda: any(int(window) == 20 for _, window in reports()), 30), hz.log()
        assert hz.interrupt() == 0, hz.log()
    finally:
        done.set()
        thread.join()
    rate, window = reports()[-1]
    assert 12 < float(rate) < 25 and int(window) == 20, hz.log()


def test_bag_info_summarises_the_bag_in_ros2_bag_infos_form(recordings):
    result = ros2('bag', 'info', recordings.finalised)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.split('\n')
    assert lines[0] == ''
    labels = ['Files:', 'Bag size:', 'Storage id:', 'ROS Distro:', 'Duration:', 'Start:', 'End:',
              'Messages:', 'Topic information:']
    for line, label in zip(lines[1:], labels):
        assert line.startswith(label) and line[19] != ' ' and line[len(label):19].strip() == '', line
    values = {label: line[19:] for line, label in zip(lines[1:], labels)}
    assert values['Files:'] == 'run_0.mcap'
    assert values['Storage id:'] == 'mcap' and values['ROS Distro:'] == 'jazzy'
    assert re.fullmatch(r'\d+\.\d{9}s', values['Duration:'])
    assert re.fullmatch(r'\w{3} [ \d]\d \d{4} \d\d:\d\d:\d\d\.\d{9} \(\d+\.\d{9}\)', values['Start:'])
    with BagReader(recordings.finalised) as reader:
        summary = reader.summary()
    assert values['Messages:'] == str(summary.message_count)
    topic_lines = [values['Topic information:']] + [line[19:] for line in lines[10:10 + len(summary.topics) - 1]]
    assert all(line.startswith(' ' * 19) for line in lines[10:10 + len(summary.topics) - 1])
    assert topic_lines == [f'Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | '
                           'Serialization Format: cdr' for t in summary.topics]
    assert '| Type: sensor_msgs/msg/Image |' in result.stdout


def test_run_starts_a_node_that_stops_on_ctrl_c(bringup_logs):
    node = ros2_process('run', 'push_sim', 'sim', '--ros-args', '-r', '__node:=sim_via_ros2_run',
                        '-p', 'world.image_size:=64', '-p', 'publish_rate:=0.0',
                        log_dir=bringup_logs)
    node.wait_until_up(endpoints=Endpoints('sim_via_ros2_run', services=['/sim/reset'],
                                           action_servers=['/execute_push']))
    assert node.interrupt() == 0, node.log()


@pytest.mark.parametrize('args', [[], ['nonsense'], ['topic', 'frobnicate'], ['bag', 'play'],
                                  ['topic', 'hz', '/x', '--window', 'many']])
def test_unknown_verbs_and_bad_arguments_print_the_usage_and_exit_2(args):
    result = ros2(*args)
    assert result.returncode == 2
    assert result.stderr.startswith('usage: ros2') and result.stdout == ''


def test_run_names_a_missing_executable():
    result = ros2('run', 'push_sim', 'no_such_exe')
    assert result.returncode == 1 and "No executable 'no_such_exe'" in result.stderr


def test_record_without_topics_is_refused(tmp_path):
    result = ros2('bag', 'record', '-o', tmp_path / 'x')
    assert result.returncode == 2 and 'Need to specify at least one option out of --all' in result.stderr


def test_a_cli_request_without_an_answer_is_sent_again():
    """CliGraph.call_until_answered: a request whose reply never comes (rmw_fastrtps
    drops a reply to a participant it has not matched yet) is sent again."""
    from rclpy.task import Future
    from push_bringup.cli_graph import CliGraph
    sent = []

    def send():
        sent.append(Future())
        if len(sent) == 3:
            sent[-1].set_result('answered')
        return sent[-1]
    with CliGraph() as graph:
        assert graph.call_until_answered(send, resend_after=0.05).result() == 'answered'
    assert len(sent) == 3 and not any(future.done() for future in sent[:2])
