"""`ros2 bag record` and `ros2 bag play` take rosbag2's (jazzy) flags, with rosbag2's types
and defaults, and write what rosbag2's MCAP plugin writes by default: uncompressed chunks."""
import subprocess

import pytest
from geometry_msgs.msg import PointStamped
from mcap.reader import make_reader
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ros_helpers import flushed_messages, spin_until
from conftest import ros2 as ros2_process
from push_bringup import ros2cli, storage_options
from push_bringup.bag_reader import BagReader
from push_bringup.executables import find_executable

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ros2(*args, timeout=60):
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def parse(*args):
    return ros2cli.make_parser().parse_args(['bag', *args])


def test_record_defaults_are_rosbag2s():
    args = parse('record', '-a')
    assert args.polling_interval == 100 and isinstance(args.polling_interval, int)
    assert (args.storage, args.storage_preset_profile, args.compression_mode, args.compression_format) == \
        ('mcap', 'none', 'none', '')
    assert args.node_name == 'rosbag2_recorder'
    assert parse('record', '-p', '250', '-a').polling_interval == 250
    assert parse('record', '--topics', '/a', '/b').topics == ['/a', '/b']
    assert parse('record', '/a', '/b').topics_positional == ['/a', '/b']
    options = storage_options.writer_options()
    assert options['compression'].name == 'NONE' and options['chunk_size'] == 786432


@pytest.mark.parametrize('args, message', [
    (['-p', '0.5', '-a'], "invalid int value: '0.5'"),
    (['--compression', 'zstd', '-a'], 'ambiguous option: --compression could match --compression-mode'),
    (['--compression-mode', 'gzip', '-a'], "invalid choice: 'gzip'"),
    (['--storage-preset-profile', 'tiny', '-a'], "invalid choice: 'tiny'"),
    (['--flush-period', '0.3', '-a'], 'unrecognized arguments: --flush-period'),
    (['-x', 'sim', '-a'], 'unrecognized arguments'),
    (['/a', '--topics', '/b'], 'not allowed with argument'),
])
def test_record_refuses_flags_rosbag2_lacks_or_types_it_does_not_take(args, message):
    result = ros2('bag', 'record', *args)
    assert result.returncode == 2 and message in result.stderr, result.stderr


@pytest.mark.parametrize('args, message', [
    (['-a', '--compression-mode', 'message', '--compression-format', 'zstd'],
     'MCAP storage does not support message compression'),
    (['-a', '--compression-mode', 'file', '--compression-format', 'zstd'], '--compression-mode file: not implemented'),
    (['-a', '--compression-format', 'zstd'], 'Cannot specify compression format without a compression mode'),
    (['-p', '0', '-a'], '--polling-interval: must be a positive number of milliseconds, got 0'),
    (['--exclude-regex', 'sim', '--topics', '/a'], '--exclude-regex and --exclude-topics require'),
])
def test_record_explains_options_it_cannot_honour(tmp_path, args, message):
    result = ros2('bag', 'record', *args, '-o', tmp_path / 'never')
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not (tmp_path / 'never').exists()


def test_qos_overrides_file_is_checked_before_recording(tmp_path):
    missing = ros2('bag', 'record', '-a', '--qos-profile-overrides-path', tmp_path / 'none.yaml', '-o', tmp_path / 'a')
    assert missing.returncode == 2 and '--qos-profile-overrides-path: No such file or directory' in missing.stderr
    bad = tmp_path / 'qos.yaml'
    bad.write_text('/camera/image_raw: {reliability: maybe}\n')
    result = ros2('bag', 'record', '-a', '--qos-profile-overrides-path', bad, '-o', tmp_path / 'b')
    assert result.returncode == 2 and "/camera/image_raw: reliability 'maybe'" in result.stderr, result.stderr
    assert not (tmp_path / 'a').exists() and not (tmp_path / 'b').exists()


def test_recording_with_a_best_effort_override_subscribes_best_effort(ros_node, tmp_path, bringup_logs):
    overrides = tmp_path / 'qos.yaml'
    overrides.write_text('/bringup_test/best_effort: {reliability: best_effort}\n')
    ros_node.create_publisher(PointStamped, '/bringup_test/best_effort', LATCHED).publish(PointStamped())
    recorder = ros2_process('bag', 'record', '/bringup_test/best_effort', '--node-name', 'qos_override_recorder',
                            '--qos-profile-overrides-path', overrides, '-o', tmp_path / 'be.mcap', log_dir=bringup_logs)
    try:
        def subscription():
            return [info for info in ros_node.get_subscriptions_info_by_topic('/bringup_test/best_effort')
                    if info.node_name == 'qos_override_recorder']
        assert spin_until(ros_node, lambda: subscription(), 30), recorder.log()
        assert subscription()[0].qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        assert recorder.interrupt() == 0, recorder.log()
    finally:
        recorder.close()


def test_storage_config_file_fields_are_checked_by_name(tmp_path):
    config = tmp_path / 'mcap.yaml'
    config.write_text('chunkSize: 4096\ncompression: Zstd\nnoChunking: false\n')
    options = storage_options.writer_options(config_file=config)
    assert (options['chunk_size'], options['compression'].name, options['use_chunking']) == (4096, 'ZSTD', True)
    config.write_text('compressionLevel: Fastest\n')
    with pytest.raises(storage_options.StorageOptionsError, match='compressionLevel: not supported'):
        storage_options.writer_options(config_file=config)
    config.write_text('chunkSize: -3\n')
    with pytest.raises(storage_options.StorageOptionsError, match=r'chunkSize: must be a positive integer'):
        storage_options.writer_options(config_file=config)
    config.write_text('compression: gzip\n')
    with pytest.raises(storage_options.StorageOptionsError, match="compression: must be one of None, Lz4, Zstd"):
        storage_options.writer_options(config_file=config)


def test_play_flags_are_rosbag2s():
    args = parse('play', 'x.mcap')
    assert (args.bag_path, args.rate, args.delay, args.topics, args.remap) == ('x.mcap', 1.0, 0.0, [], [])
    assert parse('play', 'x.mcap', '-x', '^/sim/', '-e', 'camera').exclude_regex == '^/sim/'
    for bad in (['--rate', '0'], ['--rate', 'fast'], ['--delay', '-1'], ['--allow-truncated']):
        result = ros2('bag', 'play', 'x.mcap', *bad)
        assert result.returncode == 2 and result.stderr.startswith('usage: ros2'), (bad, result.stderr)


def _chunk_compressions(path):
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    return {index.compression for index in summary.chunk_indexes}


def _record_until_written(ros_node, topic, path, *flags, log_dir):
    """Record `topic` (one latched message) with `flags`, stop it once the message is in the file."""
    ros_node.create_publisher(PointStamped, topic, LATCHED).publish(PointStamped())
    recorder = ros2_process('bag', 'record', '--topics', topic, '-p', '50', *flags, '-o', path, log_dir=log_dir)
    try:
        # The event: the message in the recorder's flushed file (or the recorder gone).
        assert spin_until(ros_node, lambda: recorder.process.poll() is not None or flushed_messages(path, topic),
                          30), recorder.log()
        assert recorder.process.poll() is None, recorder.log()
        assert recorder.interrupt() == 0, recorder.log()
    finally:
        recorder.close()


def test_recording_is_uncompressed_by_default_and_zstd_with_a_preset(ros_node, tmp_path, bringup_logs):
    plain, packed = tmp_path / 'plain.mcap', tmp_path / 'packed.mcap'
    _record_until_written(ros_node, '/bringup_test/plain', plain, log_dir=bringup_logs)
    _record_until_written(ros_node, '/bringup_test/packed', packed, '--storage-preset-profile', 'zstd_fast',
                          log_dir=bringup_logs)
    assert _chunk_compressions(plain) == {''}
    assert _chunk_compressions(packed) == {'zstd'}
    with BagReader(packed) as reader:
        assert [(t.name, t.message_count) for t in reader.summary().topics] == [('/bringup_test/packed', 1)]
