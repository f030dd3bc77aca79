"""Bags the player and `ros2 bag info` refuse: one line naming the file or type, exit 1."""
import subprocess
import sys

import pytest
from mcap.writer import Writer

from push_bringup.executables import find_executable


def ros2(*args, timeout=60):
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def one_line_error(result):
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 1, result
    assert len(lines) == 1 and lines[0].startswith('error: '), result.stderr
    return lines[0]


@pytest.mark.parametrize('verb', ['play', 'info'])
def test_a_file_that_is_not_mcap(tmp_path, verb):
    path = tmp_path / 'notes.mcap'
    path.write_text('not a bag\n' * 10)
    line = one_line_error(ros2('bag', verb, path))
    assert str(path) in line and 'not an MCAP file' in line


def test_a_missing_bag(tmp_path):
    line = one_line_error(ros2('bag', 'play', tmp_path / 'nothing'))
    assert 'no such file' in line


def test_a_truncated_file_is_refused_unless_allowed(recordings, tmp_path):
    data = (recordings.finalised / 'run_0.mcap').read_bytes()
    path = tmp_path / 'cut.mcap'
    path.write_bytes(data[:len(data) * 2 // 3])
    line = one_line_error(ros2('bag', 'play', path))
    assert str(path) in line and 'truncated' in line and 'python -m push_bringup.player --allow-truncated' in line
    # --allow-truncated is the project's player's, not a rosbag2 flag: `ros2 bag play` lacks it.
    assert ros2('bag', 'play', path, '--allow-truncated').returncode == 2
    played = subprocess.run([sys.executable, '-m', 'push_bringup.player', str(path), '--rate', '20',
                             '--allow-truncated'], capture_output=True, text=True, timeout=60)
    assert played.returncode == 0, played.stderr
    info = ros2('bag', 'info', path)
    assert info.returncode == 0 and 'truncated' in info.stderr


def test_a_type_that_is_not_installed(tmp_path):
    path = tmp_path / 'foreign.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2')
        schema = writer.register_schema('nonexistent_msgs/msg/Thing', 'ros2msg', b'int32 x\n')
        channel = writer.register_channel('/thing', 'cdr', schema, {'offered_qos_profiles': '[]'})
        writer.add_message(channel, log_time=1, data=b'\x00\x01\x00\x00\x05\x00\x00\x00', publish_time=1)
        writer.finish()
    line = one_line_error(ros2('bag', 'play', path))
    assert str(path) in line and "'nonexistent_msgs/msg/Thing'" in line and 'not installed' in line


@pytest.mark.parametrize('kept', [1, 4, 8])
def test_a_cut_inside_a_record_header_reads_as_truncated(tmp_path, kept):
    """A killed recording can end within the 1 + 8 bytes that open a record (opcode,
    length): the messages before it are read, as for any other cut."""
    from push_bringup.bag_reader import BagReader
    path = tmp_path / 'cut.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start(profile='ros2')
        schema = writer.register_schema('std_msgs/msg/Int32', 'ros2msg', b'int32 data\n')
        channel = writer.register_channel('/count', 'cdr', schema, {'offered_qos_profiles': '[]'})
        starts = []
        for k in range(3):
            starts.append(stream.tell())
            writer.add_message(channel, log_time=k + 1, data=b'\x00\x01\x00\x00' + bytes([k, 0, 0, 0]),
                               publish_time=k + 1)
        writer.finish()
    path.write_bytes(path.read_bytes()[:starts[2] + kept])
    with BagReader(path) as reader:
        assert reader.truncated
        assert [message.log_time for _, message in reader.messages()] == [1, 2]
