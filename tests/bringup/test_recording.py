"""A real sim node recorded to MCAP: the file has the form rosbag2 writes and mcap reads."""

import yaml
from geometry_msgs.msg import PointStamped
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import pytest

from conftest import ros2
from ros_helpers import flushed_messages, spin_until
from push_bringup.bag_metadata import parse_metadata_yaml
from push_bringup.bag_reader import BagReader, TruncatedBag
from push_bringup.message_definitions import message_definition
from push_bringup.qos_yaml import profiles_from_yaml
from push_bringup.recorder_supervisor import wait_for_exit

SIM_TOPICS = {
    '/camera/image_raw': 'sensor_msgs/msg/Image',
    '/camera/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/camera/pose': 'geometry_msgs/msg/PoseStamped',
    '/sim/object_pose': 'geometry_msgs/msg/PoseStamped',
    '/sim/pcom': 'geometry_msgs/msg/PointStamped',
    '/push/episode': 'push_msgs/msg/Episode',
    '/push/executed': 'push_msgs/msg/ExecutedPush',
}


@pytest.fixture(scope='module')
def bag(recordings):
    path = recordings.finalised / 'run_0.mcap'
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        header = reader.get_header()
        metadata = list(reader.iter_metadata())
        decoded = list(reader.iter_decoded_messages())
    return dict(path=path, summary=summary, header=header, metadata=metadata, decoded=decoded)


def test_the_header_profile_is_ros2_and_the_file_is_finalised(bag):
    assert bag['header'].profile == 'ros2'
    assert bag['summary'] is not None and bag['summary'].statistics is not None


def test_one_schema_per_type_in_ros2msg_with_the_expanded_definition(bag):
    schemas = bag['summary'].schemas.values()
    names = [schema.name for schema in schemas]
    assert len(names) == len(set(names))
    assert set(SIM_TOPICS.values()) <= set(names)
    for schema in schemas:
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == message_definition(schema.name)


def test_channels_carry_cdr_the_offered_qos_and_the_type_hash(bag):
    channels = {c.topic: c for c in bag['summary'].channels.values()}
    assert set(SIM_TOPICS) <= set(channels)
    for topic, type_name in SIM_TOPICS.items():
        channel = channels[topic]
        assert channel.message_encoding == 'cdr'
        assert bag['summary'].schemas[channel.schema_id].name == type_name
        assert isinstance(yaml.safe_load(channel.metadata['offered_qos_profiles']), list)
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        assert len(channel.metadata['topic_type_hash']) == len('RIHS01_') + 64
    (info,) = profiles_from_yaml(channels['/camera/camera_info'].metadata['offered_qos_profiles'])
    assert info.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert info.reliability == ReliabilityPolicy.RELIABLE
    (image,) = profiles_from_yaml(channels['/camera/image_raw'].metadata['offered_qos_profiles'])
    assert image.durability == DurabilityPolicy.VOLATILE


def test_every_message_decodes_and_the_push_was_recorded(bag):
    topics = {}
    for schema, channel, message, decoded in bag['decoded']:
        assert message.sequence == 0 and message.log_time > 0 and message.publish_time > 0
        topics.setdefault(channel.topic, []).append(decoded)
    assert len(topics['/camera/image_raw']) >= 15
    image = topics['/camera/image_raw'][-1]
    assert (image.encoding, image.width, image.height, len(image.data)) == ('rgb8', 64, 64, 64 * 64 * 3)
    # Latched before the recorder started, delivered by transient-local durability.
    assert topics['/camera/camera_info'][0].width == 64
    assert topics['/push/executed'][0].touched
    assert topics['/sim/pcom'] and topics['/push/episode']


def test_statistics_count_what_is_in_the_file(bag):
    statistics = bag['summary'].statistics
    counted = {}
    for _, channel, message, _ in bag['decoded']:
        counted[channel.id] = counted.get(channel.id, 0) + 1
    assert statistics.message_count == len(bag['decoded'])
    assert {k: v for k, v in statistics.channel_message_counts.items() if v} == counted
    log_times = [message.log_time for _, _, message, _ in bag['decoded']]
    assert (statistics.message_start_time, statistics.message_end_time) == (min(log_times), max(log_times))
    assert statistics.chunk_count >= 1


def test_rosbag2_metadata_is_written_once_at_close_with_the_counts(bag, recordings):
    # No record at open: one with zero counts would make a reader that takes the first
    # record see an empty bag.
    (record,) = [m for m in bag['metadata'] if m.name == 'rosbag2']
    at_close = parse_metadata_yaml(record.metadata['serialized_metadata'])
    statistics = bag['summary'].statistics
    assert at_close['version'] == 9 and at_close['storage_identifier'] == 'mcap'
    assert at_close['ros_distro'] == 'jazzy'
    assert at_close['message_count'] == statistics.message_count
    assert at_close['starting_time']['nanoseconds_since_epoch'] == statistics.message_start_time
    assert at_close['duration']['nanoseconds'] == statistics.message_end_time - statistics.message_start_time
    assert at_close['relative_file_paths'] == ['run_0.mcap']
    by_name = {t['topic_metadata']['name']: t for t in at_close['topics_with_message_count']}
    channels = {c.topic: c for c in bag['summary'].channels.values()}
    for topic in SIM_TOPICS:
        entry = by_name[topic]
        channel = channels[topic]
        assert entry['message_count'] == statistics.channel_message_counts.get(channel.id, 0)
        # As rosbag2 writes it: a string holding YAML, equal to the channel's.
        assert entry['topic_metadata']['offered_qos_profiles'] == channel.metadata['offered_qos_profiles']
        assert entry['topic_metadata']['type_description_hash'] == channel.metadata['topic_type_hash']
    # The bag directory's metadata.yaml is the same document.
    assert parse_metadata_yaml((recordings.finalised / 'metadata.yaml').read_text()) == at_close


def test_a_killed_recorder_leaves_a_file_readable_up_to_its_last_chunk(recordings):
    path = recordings.killed
    # No summary: mcap's seeking reader looks for the footer and fails ...
    with open(path, 'rb') as stream, pytest.raises(Exception):
        list(make_reader(stream).iter_messages())
    # ... a linear scan reads every complete record, then stops at the cut.
    decoded = []
    with open(path, 'rb') as stream:
        reader = NonSeekingReader(stream, decoder_factories=[DecoderFactory()])
        try:
            for _, channel, message, value in reader.iter_decoded_messages(log_time_order=False):
                decoded.append((channel.topic, value))
        except EndOfFile:
            pass
    images = [v for topic, v in decoded if topic == '/camera/image_raw']
    assert len(images) >= 10, recordings.killed_log
    assert all(len(image.data) == 64 * 64 * 3 for image in images)
    with BagReader(path) as reader:
        assert reader.truncated
        summary = reader.summary()
        assert summary.message_count == len(decoded)
        assert sum(1 for _ in reader.messages()) == len(decoded)
    with pytest.raises(TruncatedBag, match=str(path)):
        BagReader(path, allow_truncated=False)


def test_a_killed_supervisor_leaves_a_finalised_bag_and_no_recorder_in_the_graph(recordings, ros_node):
    # The recording process gets SIGTERM from the kernel when its supervisor dies
    # (recorder_supervisor): it finalises the bag and leaves the graph, as on Ctrl-C.
    assert wait_for_exit([recordings.supervised_child], 30), recordings.supervised_log
    with open(recordings.supervised, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None, recordings.supervised_log      # finalised: summary and footer
        images = [value for _, channel, _, value in reader.iter_decoded_messages(topics=['/camera/image_raw'])]
    assert len(images) >= 10 and all(len(image.data) == 64 * 64 * 3 for image in images)
    with BagReader(recordings.supervised) as bag:
        assert not bag.truncated
    assert spin_until(ros_node, lambda: 'supervised_recorder' not in ros_node.get_node_names(), 30)


def test_ctrl_c_finalises_the_bag_too(ros_node, tmp_path, bringup_logs):
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ros_node.create_publisher(PointStamped, '/bringup_test/sigint', latched).publish(PointStamped())
    path = tmp_path / 'ctrl_c.mcap'
    recorder = ros2('bag', 'record', '/bringup_test/sigint', '-o', path, log_dir=bringup_logs)
    # The event: the latched message is in the recorder's flushed file (it flushes every
    # 0.1 s), so what Ctrl-C must keep is there to keep.
    assert spin_until(ros_node, lambda: flushed_messages(path, '/bringup_test/sigint') == 1, 30), recorder.log()
    assert recorder.interrupt() == 0, recorder.log_path.read_text()
    with BagReader(path, allow_truncated=False) as reader:
        summary = reader.summary()
    assert summary.message_count == 1
    assert [t.name for t in summary.topics] == ['/bringup_test/sigint']
