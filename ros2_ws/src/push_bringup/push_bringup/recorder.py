"""Record topics to MCAP in the form rosbag2 (jazzy) writes, without rosbag2.

`BagRecorder` is the library: given an rclpy node it discovers topics periodically,
subscribes to each selected one with `raw=True` (the CDR bytes, never deserialised;
`TopicTap`, which the Foxglove bridge shares) and writes with `mcap.writer.Writer`:

- header profile `ros2`; one Schema per type (`pkg/msg/Type`, encoding `ros2msg`, the
  text of `message_definitions.message_definition`); one Channel per topic (encoding
  `cdr`, metadata `offered_qos_profiles` and `topic_type_hash` of its publishers);
- each Message with log time = receive time and publish time = the publisher's source
  timestamp (nanoseconds since the epoch), sequence 0;
- chunks with message indexes, statistics and summary, uncompressed unless a storage
  preset profile or storage config file says otherwise (`storage_options`, as rosbag2's
  MCAP plugin); the bag metadata in a Metadata record `rosbag2` / `serialized_metadata`,
  written once, at close, when its counts and times are known (rosbag2 also writes one
  at open, with zero counts; a reader that took the first record would see an empty
  bag, so this recorder leaves it out).

Crash safety: the chunk in progress is closed and the file flushed every
`flush_period` seconds (and whenever a chunk reaches `chunk_size`), so a recording
process killed with SIGKILL leaves a file that `bag_reader.BagReader` (or mcap's stream
reader, see there) reads up to the last flush. SIGINT and SIGTERM finalise the file
(summary, footer). The CLI records in a child process (`recorder_supervisor`): a SIGKILL
of the process a user started makes the child finalise the bag and leave the graph
cleanly, where a participant that vanished would stall the graph's other readers.

Output: a path ending in `.mcap` is written as that single file (which `ros2 bag info`
and `ros2 bag play` accept); any other path becomes a rosbag2 bag directory,
`<path>/<name>_0.mcap` plus `metadata.yaml`, as `ros2 bag record -o <path>` makes.

CLI: `ros2 bag record` of the project's ros2 command takes rosbag2's (jazzy) flags
with rosbag2's types and defaults (`-p/--polling-interval` in integer milliseconds,
default 100; uncompressed unless `--storage-preset-profile`/`--storage-config-file`);
`python -m push_bringup.recorder` takes the same plus `--flush-period` (seconds between
flushes, the most a crash can lose), which rosbag2 does not have:

    ros2 bag record -a -o runs/episode1
    ros2 bag record --topics /camera/image_raw /push/executed -o run.mcap --storage-preset-profile zstd_fast
    ros2 bag record -e '^/sim/' -o sim_only
    python -m push_bringup.recorder -a -o run.mcap --flush-period 0.3
    python -m push_bringup.recorder -a -o run.mcap --no-supervisor   # record in this process
"""
import argparse
import re
import sys
import threading
import time
from pathlib import Path

from mcap.writer import LIBRARY_IDENTIFIER, Writer

from push_bringup import bag_metadata, qos_yaml, recorder_supervisor, storage_options
from push_bringup.bag_metadata import TopicSummary
from push_bringup.cli_graph import absolute as full_name
from push_bringup.cli_graph import is_hidden, signal_stopped_node, spin_until_set
from push_bringup.message_definitions import (UnknownMessageType, import_message_type,
                                              message_definition)
from push_common import dds_profile

# A SIGKILLed recorder loses at most the messages of the last flush period: 0.1 s keeps
# 99% of what it had received up to 0.2 s before (push_bringup.soak --kill-recorder).
DEFAULT_FLUSH_PERIOD = 0.1
# rosbag2's --polling-interval default: 100 ms between looks for new topics.
DEFAULT_POLLING_INTERVAL_MS = 100
# Subscription depth: deep enough that a burst (an image per push plus re-sends) is not
# dropped while the writer compresses a chunk.
DEFAULT_DEPTH = 100


def bag_paths(output):
    """(mcap file, metadata.yaml or None) for an output path (see the module docstring)."""
    output = Path(output)
    if output.suffix == '.mcap':
        return output, None
    return output / f'{output.name}_0.mcap', output / 'metadata.yaml'


class TopicTap:
    """Subscribes (raw CDR bytes) to the selected topics of the graph `node` sees, as they
    appear: the selection, discovery and QoS of `ros2 bag record`, for any sink.

    topics: exact topic names; regex: the topics it matches (re.search); neither: all
    topics. Hidden topics only when listed or include_hidden. exclude_regex,
    exclude_topics: topics they match never. A subclass opens a channel per topic
    (`_open_channel`) and takes each message (`_take`); `discover` runs every
    discovery_period seconds once `_start_discovery` was called.
    """

    verb = 'recording'

    def __init__(self, node, topics=None, regex=None, exclude_regex=None, exclude_topics=None,
                 include_hidden=False, discovery_period=DEFAULT_POLLING_INTERVAL_MS / 1000.0, depth=DEFAULT_DEPTH,
                 qos_overrides=None):
        self.node = node
        self.topic_names = None if topics is None else {full_name(t) for t in topics}
        self.exclude_topics = {full_name(t) for t in exclude_topics or ()}
        self.regex = re.compile(regex) if regex else None
        self.exclude_regex = re.compile(exclude_regex) if exclude_regex else None
        self.include_hidden = include_hidden
        self.discovery_period, self.depth = float(discovery_period), int(depth)
        self.qos_overrides = dict(qos_overrides or {})    # topic -> policies (qos_yaml.overrides_from_yaml)
        self._channels = {}         # topic name -> the sink's channel
        self._definitions = {}      # type name -> ros2msg schema text
        self._subscriptions = []
        self._skipped = set()       # topics warned about once
        self._timers = []
        self._lock = threading.Lock()   # the sink is shared by callbacks and close()
        self.closed = False

    def _start_discovery(self, *periodic):
        """Subscribe to what is there now, then look again every discovery_period (and run
        the `periodic` (period, callback) pairs too)."""
        self.discover()
        self._timers = [self.node.create_timer(self.discovery_period, self.discover),
                        *(self.node.create_timer(period, callback) for period, callback in periodic)]

    def _stop_discovery(self):
        for timer in self._timers:
            self.node.destroy_timer(timer)
        for subscription in self._subscriptions:
            self.node.destroy_subscription(subscription)

    def wanted(self, topic):
        if topic in self.exclude_topics or (self.exclude_regex and self.exclude_regex.search(topic)):
            return False
        if self.topic_names is not None and topic in self.topic_names:
            return True
        if self.topic_names is not None and self.regex is None:
            return False
        if is_hidden(topic) and not self.include_hidden:
            return False
        return self.regex is None or bool(self.regex.search(topic))

    def discover(self):
        """Subscribe to every selected topic that has publishers and is not tapped yet."""
        if self.closed:
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._channels or topic in self._skipped or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f'it has {len(types)} types ({", ".join(types)})')
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue    # only subscribers so far: the offered QoS is not known yet
            try:
                self._subscribe(topic, types[0], publishers)
            except UnknownMessageType as error:
                self._skip(topic, str(error))

    def _skip(self, topic, reason):
        self._skipped.add(topic)
        self.node.get_logger().warning(f"not {self.verb} topic '{topic}': {reason}")

    def definition(self, type_name):
        """The ros2msg schema text of a type ('' if its definition is not installed here)."""
        if type_name not in self._definitions:
            try:
                self._definitions[type_name] = message_definition(type_name)
            except UnknownMessageType as error:
                # As rosbag2 does: keep the bytes, leave the definition empty.
                self.node.get_logger().warning(f'{error}; its schema is left empty')
                self._definitions[type_name] = ''
        return self._definitions[type_name]

    def _subscribe(self, topic, type_name, publishers):
        message_class = import_message_type(type_name)
        offers = [info.qos_profile for info in publishers]
        with self._lock:
            if self.closed:
                return
            channel = self._open_channel(topic, type_name, self.definition(type_name), publishers)
            self._channels[topic] = channel

        def on_message(data, info, channel=channel, topic=topic):
            # The rmw's receive time is the moment the message arrived, not when the
            # executor got to it; nanoseconds since the epoch (the system clock).
            received = info.get('received_timestamp') or time.time_ns()
            with self._lock:
                if not self.closed:
                    self._take(channel, topic, bytes(data), received, info.get('source_timestamp') or received)

        qos = qos_yaml.with_override(qos_yaml.request_for_offers(offers, self.depth), self.qos_overrides.get(topic))
        self._subscriptions.append(self.node.create_subscription(message_class, topic, on_message, qos, raw=True))
        self.node.get_logger().info(f"Subscribed to topic '{topic}'")

    def _open_channel(self, topic, type_name, definition, publishers):
        raise NotImplementedError

    def _take(self, channel, topic, data, received_ns, published_ns):
        raise NotImplementedError


class BagRecorder(TopicTap):
    """Records the selected topics (see TopicTap) of the graph `node` sees to one MCAP file.

    writer_options: keyword arguments of mcap.writer.Writer (`storage_options.writer_options`;
    default: rosbag2's, uncompressed chunks of 768 KiB).
    """

    def __init__(self, node, output, writer_options=None, flush_period=DEFAULT_FLUSH_PERIOD, **selection):
        super().__init__(node, **selection)
        self.path, self.metadata_path = bag_paths(output)
        self.writer_options = dict(writer_options or storage_options.writer_options())
        self.flush_period = float(flush_period)
        self.topics = {}            # topic name -> TopicSummary
        self.message_count = 0
        self.start_ns = self.end_ns = None
        self._schemas = {}          # type name -> schema id
        self._writer = self._file = None

    # ---------------------------------------------------------------- lifecycle
    def start(self):
        """Open the file, write the header, subscribe to what is there now."""
        target = self.path if self.metadata_path is None else self.path.parent
        if target.exists():
            raise FileExistsError(f"output '{target}' already exists")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, 'wb')
        self._writer = Writer(self._file, **self.writer_options)
        self._writer.start(profile='ros2', library=f'push_bringup recorder; {LIBRARY_IDENTIFIER}')
        self._file.flush()
        self._start_discovery((self.flush_period, self.flush))
        return self

    def close(self):
        """Finalise the file: last chunk, the bag metadata, summary and footer. Idempotent."""
        with self._lock:
            if self.closed or self._writer is None:
                self.closed = True
                return
            self.closed = True
            self._stop_discovery()
            self._write_metadata()
            self._writer.finish()
            self._file.close()
            if self.metadata_path is not None:
                self.metadata_path.write_text(self._metadata_yaml())

    def flush(self):
        """Close the chunk in progress and push the file to the OS (crash safety)."""
        with self._lock:
            if not self.closed and self._writer is not None:
                self._writer.flush()

    # ---------------------------------------------------------------- writing
    def _open_channel(self, topic, type_name, definition, publishers):
        """Schema (once per type) and channel records, with the publishers' QoS and type hash."""
        offered = qos_yaml.profiles_to_yaml([info.qos_profile for info in publishers])
        type_hash = next((h for h in (str(info.topic_type_hash) for info in publishers) if h.startswith('RIHS01_')), '')
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._schemas[type_name] = self._writer.register_schema(type_name, 'ros2msg',
                                                                                definition.encode())
        metadata = {'offered_qos_profiles': offered}
        if type_hash:
            metadata['topic_type_hash'] = type_hash
        self.topics[topic] = TopicSummary(name=topic, type=type_name, offered_qos_profiles=offered,
                                          type_description_hash=type_hash)
        return self._writer.register_channel(topic, 'cdr', schema_id, metadata)

    def _take(self, channel_id, topic, data, received_ns, published_ns):
        self._writer.add_message(channel_id, log_time=received_ns, data=data, publish_time=published_ns, sequence=0)
        self.topics[topic].message_count += 1
        self.message_count += 1
        self.start_ns = received_ns if self.start_ns is None else min(self.start_ns, received_ns)
        self.end_ns = received_ns if self.end_ns is None else max(self.end_ns, received_ns)

    def _metadata_yaml(self):
        return bag_metadata.metadata_yaml(
            self.path.name, list(self.topics.values()), self.start_ns or 0, self.end_ns or 0,
            self.message_count)

    def _write_metadata(self):
        self._writer.add_metadata(bag_metadata.MCAP_METADATA_NAME,
                                  {bag_metadata.MCAP_METADATA_KEY: self._metadata_yaml()})


# -------------------------------------------------------------------- CLI
def add_arguments(parser, project_options=True):
    """The options of `ros2 bag record` (rosbag2 jazzy names, types and defaults) this
    recorder honours; project_options adds `--flush-period`, which rosbag2 lacks."""
    parser.add_argument('-o', '--output', help='destination: a bag directory, or one file ending in .mcap '
                        '(default: a timestamped folder rosbag2_YYYY_MM_DD-HH_MM_SS)')
    parser.add_argument('-s', '--storage', default='mcap', choices=['mcap'], help="storage identifier (default 'mcap')")
    topics = parser.add_mutually_exclusive_group()
    topics.add_argument('topics_positional', nargs='*', default=[], metavar='[Topic ...]',
                        help='space-delimited list of topics to record (deprecated: use --topics)')
    topics.add_argument('--topics', nargs='+', default=[], metavar='Topic', help='space-delimited list of topics to record')
    parser.add_argument('-a', '--all', action='store_true', help='record all topics (hidden ones excluded)')
    parser.add_argument('--all-topics', action='store_true', help='record all topics (hidden ones excluded)')
    parser.add_argument('-e', '--regex', default='', help='record only the topics matching this regular expression')
    parser.add_argument('--exclude-regex', default='', help='exclude the topics matching this regular expression')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='Topic', help='topics not to record')
    parser.add_argument('--include-hidden-topics', action='store_true',
                        help='also record hidden topics (e.g. action internals)')
    parser.add_argument('-p', '--polling-interval', type=int, default=DEFAULT_POLLING_INTERVAL_MS,
                        help='time in ms to wait between querying available topics for recording (default 100)')
    parser.add_argument('--node-name', default='rosbag2_recorder', help='the recorder node name (default rosbag2_recorder)')
    parser.add_argument('--qos-profile-overrides-path', default='', metavar='FILE',
                        help='YAML of QoS profiles by topic that replace the ones the recorder would request '
                             '(keys as in offered_qos_profiles; e.g. "/camera/image_raw: {reliability: best_effort}")')
    parser.add_argument('--storage-preset-profile', default='none', choices=storage_options.PRESET_PROFILES,
                        help="MCAP writer preset: 'zstd_fast' and 'zstd_small' compress chunks with zstd "
                        "(default 'none': uncompressed, as rosbag2)")
    parser.add_argument('--storage-config-file',
                        help='YAML file of MCAP writer options (chunkSize, compression, noChunking, ...) '
                        'overlaid on the preset')
    parser.add_argument('--compression-mode', default='none', choices=storage_options.COMPRESSION_MODES,
                        help="only 'none' (the default) with MCAP here: use a storage preset for chunk compression")
    parser.add_argument('--compression-format', default='', choices=storage_options.COMPRESSION_FORMATS,
                        help='compression algorithm; needs a compression mode')
    if project_options:
        parser.add_argument('--flush-period', type=float, default=DEFAULT_FLUSH_PERIOD,
                            help='seconds between flushes: what a crash can lose at most (default 0.1; not a rosbag2 option)')
        parser.add_argument('--no-supervisor', action='store_true',
                            help='record in this process, not in a child that finalises the bag and leaves the graph '
                                 'cleanly when this one is SIGKILLed (not a rosbag2 option)')


def _validate(args):
    """rosbag2's checks of the parsed arguments: an error text, or None."""
    topics = args.topics or args.topics_positional
    everything = args.all or args.all_topics
    if not (everything or topics or args.regex):
        return 'Need to specify at least one option out of --all, --all-topics, --topics or --regex'
    if (args.exclude_regex or args.exclude_topics) and not (everything or args.regex):
        return '--exclude-regex and --exclude-topics require either --all, --all-topics or --regex'
    if args.polling_interval <= 0:
        return f'--polling-interval: must be a positive number of milliseconds, got {args.polling_interval}'
    if getattr(args, 'flush_period', DEFAULT_FLUSH_PERIOD) <= 0:
        return f'--flush-period: must be > 0 seconds, got {args.flush_period}'
    return None


def run(args):
    """Record until SIGINT or SIGTERM; return the exit code."""
    problem = _validate(args)
    if problem is None:
        try:
            writer_options = storage_options.writer_options(
                args.storage_preset_profile, args.storage_config_file, args.compression_mode, args.compression_format)
        except storage_options.StorageOptionsError as error:
            problem = str(error)
    overrides = {}
    if problem is None and args.qos_profile_overrides_path:
        try:
            path = Path(args.qos_profile_overrides_path)
            overrides = qos_yaml.overrides_from_yaml(path.read_text(), str(path))
        except OSError as error:
            problem = f'--qos-profile-overrides-path: {error.strerror}: {args.qos_profile_overrides_path}'
        except qos_yaml.QosYamlError as error:
            problem = f'--qos-profile-overrides-path: {error}'
    if problem is not None:
        print(f'error: {problem}', file=sys.stderr)
        return 2
    if not (recorder_supervisor.supervised() or getattr(args, 'no_supervisor', False)):
        return recorder_supervisor.supervise(args)
    # The recording process reads over UDP only: stopped while it takes a message, a
    # shared-memory reader would block the graph's writers for seconds (dds_profile).
    dds_profile.apply_recorder_profile()
    everything = args.all or args.all_topics
    topics = None if everything else ((args.topics or args.topics_positional) or None)
    output = args.output or time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
    with signal_stopped_node(args.node_name) as (node, stop):
        recorder = BagRecorder(node, output, topics=topics, regex=None if everything else (args.regex or None),
                               exclude_regex=args.exclude_regex or None, exclude_topics=args.exclude_topics,
                               include_hidden=args.include_hidden_topics, writer_options=writer_options,
                               flush_period=getattr(args, 'flush_period', DEFAULT_FLUSH_PERIOD),
                               discovery_period=args.polling_interval / 1000.0, qos_overrides=overrides)
        try:
            try:
                recorder.start()
            except (FileExistsError, OSError) as error:
                print(f'error: {error}', file=sys.stderr)
                return 1
            node.get_logger().info(f'Recording to {recorder.path}...')
            spin_until_set(node, stop)
            recorder.close()
            node.get_logger().info(f'Recording stopped: {recorder.message_count} messages in {recorder.path}')
            return 0
        finally:
            recorder.close()


def main(argv=None):
    if recorder_supervisor.supervised():        # the recording process of a supervisor
        return run(recorder_supervisor.follow_supervisor())
    parser = argparse.ArgumentParser(prog='recorder', description='Record topics to an MCAP bag (rosbag2 form).')
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(main())
