"""The bag metadata of rosbag2 (version 9): its YAML, and the `ros2 bag info` summary.

The same YAML is the `serialized_metadata` entry of the MCAP Metadata record `rosbag2`
and, for a bag directory, its `metadata.yaml`:

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration:
        nanoseconds: ...
      starting_time:
        nanoseconds_since_epoch: ...
      message_count: ...
      topics_with_message_count:
        - topic_metadata:
            name: /camera/camera_info
            type: sensor_msgs/msg/CameraInfo
            serialization_format: cdr
            offered_qos_profiles: "- history: unknown\\n  depth: 0\\n ..."
            type_description_hash: RIHS01_...
          message_count: 1
      compression_format: ""
      compression_mode: ""
      relative_file_paths:
        - run_0.mcap
      files:
        - path: run_0.mcap
          starting_time: ...
          duration: ...
          message_count: ...
      custom_data: ~
      ros_distro: jazzy

(offered_qos_profiles is a string holding YAML, as rosbag2 writes it.)
"""
import dataclasses
import time

import yaml

METADATA_VERSION = 9
STORAGE_ID = 'mcap'
ROS_DISTRO = 'jazzy'
# Name and key of the MCAP Metadata record rosbag2 keeps the bag metadata in.
MCAP_METADATA_NAME = 'rosbag2'
MCAP_METADATA_KEY = 'serialized_metadata'
# `ros2 bag info` pads its labels to this column.
INFO_COLUMN = 19


@dataclasses.dataclass
class TopicSummary:
    """One topic of a bag: what rosbag2 calls topic metadata, plus its message count."""
    name: str
    type: str
    message_count: int = 0
    offered_qos_profiles: str = '[]'
    type_description_hash: str = ''
    serialization_format: str = 'cdr'


@dataclasses.dataclass
class BagSummary:
    """What `ros2 bag info` shows of a bag."""
    files: list
    size: int
    start_ns: int
    end_ns: int
    message_count: int
    topics: list
    storage_id: str = STORAGE_ID
    ros_distro: str = ROS_DISTRO
    truncated: bool = False

    @property
    def duration_ns(self):
        return self.end_ns - self.start_ns if self.message_count else 0


class _Dumper(yaml.SafeDumper):
    """Block YAML laid out like yaml-cpp's: sequences indented under their key, and
    multi-line strings double-quoted with escapes (the offered_qos_profiles text)."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


def _represent_str(dumper, value):
    style = '"' if '\n' in value or value == '' else None
    return dumper.represent_scalar('tag:yaml.org,2002:str', value, style=style)


_Dumper.add_representer(str, _represent_str)


def metadata_yaml(file_name, topics, start_ns, end_ns, message_count):
    """The version-9 bag metadata YAML of a one-file MCAP bag."""
    duration = {'nanoseconds': end_ns - start_ns if message_count else 0}
    starting = {'nanoseconds_since_epoch': start_ns if message_count else 0}
    document = {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': STORAGE_ID,
        'duration': duration,
        'starting_time': starting,
        'message_count': message_count,
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': topic.name,
                'type': topic.type,
                'serialization_format': topic.serialization_format,
                'offered_qos_profiles': topic.offered_qos_profiles,
                'type_description_hash': topic.type_description_hash,
            }, 'message_count': topic.message_count}
            for topic in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': dict(starting),
                   'duration': dict(duration), 'message_count': message_count}],
        'custom_data': None,
        'ros_distro': ROS_DISTRO,
    }}
    return yaml.dump(document, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     width=1 << 30, allow_unicode=True)


def parse_metadata_yaml(text):
    """The `rosbag2_bagfile_information` mapping of a metadata YAML text."""
    document = yaml.safe_load(text)
    if not isinstance(document, dict) or 'rosbag2_bagfile_information' not in document:
        raise ValueError('not rosbag2 bag metadata: no rosbag2_bagfile_information')
    return document['rosbag2_bagfile_information']


def format_size(size):
    """A size in bytes as `ros2 bag info` writes it: '812 B', '24.1 KiB', '3.0 MiB'."""
    value, units = float(size), ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    index = 0
    while value >= 1024 and index < len(units) - 1:
        value /= 1024
        index += 1
    return f'{value:.0f} {units[index]}' if index == 0 else f'{value:.1f} {units[index]}'


def format_time(nanoseconds):
    """'Jun  5 2024 16:57:11.263376357 (1717599431.263376357)', in local time."""
    seconds, fraction = divmod(nanoseconds, 10**9)
    local = time.strftime('%b %e %Y %H:%M:%S', time.localtime(seconds))
    return f'{local}.{fraction:09d} ({seconds}.{fraction:09d})'


def format_info(summary):
    """The text of `ros2 bag info` for a bag (ends with a newline)."""
    def label(text):
        return f'{text:<{INFO_COLUMN}}'
    indent = ' ' * INFO_COLUMN
    lines = ['']
    lines.append(label('Files:') + (f'\n{indent}'.join(summary.files)))
    lines.append(label('Bag size:') + format_size(summary.size))
    lines.append(label('Storage id:') + summary.storage_id)
    lines.append(label('ROS Distro:') + summary.ros_distro)
    duration = summary.duration_ns
    lines.append(label('Duration:') + f'{duration // 10**9}.{duration % 10**9:09d}s')
    lines.append(label('Start:') + format_time(summary.start_ns))
    lines.append(label('End:') + format_time(summary.end_ns))
    lines.append(label('Messages:') + str(summary.message_count))
    topic_lines = [f'Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | '
                   f'Serialization Format: {t.serialization_format}' for t in summary.topics]
    lines.append(label('Topic information:') + (f'\n{indent}'.join(topic_lines)))
    # rosbag2 (jazzy) also records services; this recorder records topics only.
    lines.append(label('Services:') + '0')
    lines.append('Service information: ')
    return '\n'.join(lines) + '\n'
