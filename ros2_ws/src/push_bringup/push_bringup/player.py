"""Play an MCAP bag back onto topics, as `ros2 bag play` does, without rosbag2.

`BagPlayer` is the library: given an rclpy node and a bag (a `.mcap` file or a bag
directory), it creates one publisher per recorded topic, of the recorded type and with
the QoS the recorded publishers offered (`offered_qos_profiles`, see `qos_yaml`), so
transient-local topics latch again for late subscribers. It then publishes each
message's CDR bytes as they are (rclpy publishers accept serialised bytes), paced on the
log times of the bag: message k goes out at (log_time_k - log_time_0) / rate after the
start.

Errors name the file (and the type): a file that is not MCAP, a truncated file (a
killed recording: refused unless allow_truncated, then played up to its last complete
chunk), a type that is not installed here.

CLI: `ros2 bag play` of the project's ros2 command takes the rosbag2 (jazzy) flags this
player honours, with rosbag2's names, types and defaults; `python -m push_bringup.player`
takes the same plus `--allow-truncated` and `--wait-for-subscribers SECONDS` (play once
every played topic has a subscriber: an event, where `--delay` is a guess), which
rosbag2 does not have:

    ros2 bag play runs/episode1
    ros2 bag play run.mcap --rate 2 --topics /camera/image_raw --remap /camera/image_raw:=/replay/image
    ros2 bag play run.mcap -e '^/camera/' --exclude-topics /camera/pose
    python -m push_bringup.player killed.mcap --allow-truncated
    python -m push_bringup.player run.mcap --wait-for-subscribers 30
"""
import argparse
import re
import sys
import threading
import time


from push_bringup import qos_yaml
from push_bringup.bag_reader import BagError, BagReader, TruncatedBag
from push_bringup.cli_graph import signal_stopped_node
from push_bringup.cli_types import non_negative_float, positive_float
from push_bringup.message_definitions import UnknownMessageType, import_message_type


def parse_remaps(remaps):
    """{from: to} of 'from:=to' strings."""
    mapping = {}
    for remap in remaps or ():
        source, sep, target = remap.partition(':=')
        if not sep or not source or not target:
            raise ValueError(f"remap '{remap}': expected FROM:=TO")
        mapping[source] = target
    return mapping


class BagPlayer:
    """Publishes a bag's messages on `node` with their original timing (scaled by `rate`).

    topics: play only these recorded topics; regex: only the topics it matches (re.search;
    with topics, either selects); exclude_regex, exclude_topics: never these;
    remap: {recorded topic: topic to publish on};
    allow_truncated: play a killed recording up to its last complete chunk.
    """

    def __init__(self, node, bag, rate=1.0, topics=None, remap=None, allow_truncated=False, regex=None,
                 exclude_regex=None, exclude_topics=None):
        if not rate > 0:
            raise ValueError(f'rate: must be > 0, got {rate}')
        self.node, self.rate = node, float(rate)
        self.reader = BagReader(bag, allow_truncated=allow_truncated)
        self.remap = dict(remap or {})
        channels = self.reader.channels
        recorded = {channel.topic for channel in channels.values()}
        missing = sorted(set(topics or ()) - recorded)
        if missing:
            node.get_logger().warning(f"{self.reader.path}: no topic {', '.join(missing)} in the bag")
        regex = re.compile(regex) if regex else None
        exclude_regex = re.compile(exclude_regex) if exclude_regex else None
        selected = recorded if topics is None and regex is None else (
            recorded & set(topics or ()) | {t for t in recorded if regex and regex.search(t)})
        self.topics = sorted(t for t in selected if t not in set(exclude_topics or ())
                             and not (exclude_regex and exclude_regex.search(t)))
        self.publishers = {}       # recorded topic -> publisher
        self.published = 0
        for channel in channels.values():
            if channel.topic in self.topics and channel.topic not in self.publishers:
                self.publishers[channel.topic] = self._publisher(channel)

    def _publisher(self, channel):
        schema = self.reader.schemas.get(channel.schema_id)
        if channel.message_encoding != 'cdr' or schema is None:
            raise BagError(f'{self.reader.path}: topic {channel.topic} is not ROS 2 CDR '
                           f'(message encoding {channel.message_encoding!r})')
        try:
            message_class = import_message_type(schema.name)
        except UnknownMessageType as error:
            raise BagError(f'{self.reader.path}: topic {channel.topic}: {error}') from None
        try:
            offers = qos_yaml.profiles_from_yaml(channel.metadata.get('offered_qos_profiles', ''))
        except qos_yaml.QosYamlError as error:
            raise BagError(f'{self.reader.path}: topic {channel.topic}: {error}') from None
        qos, warning = qos_yaml.playback_qos(offers)
        if warning:
            self.node.get_logger().warning(f'{channel.topic}: {warning}')
        return self.node.create_publisher(message_class, self.remap.get(channel.topic, channel.topic), qos)

    def play(self, stop=None):
        """Publish every selected message on time; return how many went out.

        stop: a threading.Event that ends playback early when set."""
        stop = stop or threading.Event()
        start = time.monotonic()
        first = None
        for channel, message in self.reader.messages(self.topics):
            if first is None:
                first = message.log_time
            delay = start + (message.log_time - first) / 1e9 / self.rate - time.monotonic()
            if delay > 0 and stop.wait(delay):
                break
            if stop.is_set():
                break
            self.publishers[channel.topic].publish(message.data)
            self.published += 1
        return self.published

    def wait_for_subscribers(self, timeout, stop=None):
        """Wait until every publisher has a matched subscription (at most `timeout` s, or
        until `stop` is set); return the topics still without one."""
        stop = stop or threading.Event()
        deadline = time.monotonic() + timeout
        while True:
            missing = sorted(t for t, p in self.publishers.items() if p.get_subscription_count() == 0)
            if not missing or time.monotonic() >= deadline or stop.wait(0.02):
                return missing

    def wait_for_delivery(self, timeout=5.0):
        """Wait until the subscribers have acknowledged every message published (reliable
        topics): a publisher destroyed at once may drop the last ones still in flight."""
        from rclpy.duration import Duration
        return all(p.wait_for_all_acked(Duration(seconds=timeout)) for p in self.publishers.values())

    def close(self):
        for publisher in self.publishers.values():
            self.node.destroy_publisher(publisher)
        self.reader.close()


# -------------------------------------------------------------------- CLI
def add_arguments(parser, project_options=True):
    """The options of `ros2 bag play` (rosbag2 jazzy names, types and defaults) this player
    honours; project_options adds `--allow-truncated`, which rosbag2 lacks."""
    parser.add_argument('bag_path', help='bag to open: a .mcap file or a bag directory')
    parser.add_argument('-s', '--storage', default='mcap', choices=['mcap'], help="storage identifier (default 'mcap')")
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='rate at which to play back messages (> 0, default 1)')
    parser.add_argument('--topics', nargs='+', default=[], metavar='topic', help='space-delimited list of topics to play')
    parser.add_argument('-e', '--regex', default='', help='play only the topics matching this regular expression')
    parser.add_argument('-x', '--exclude-regex', default='', help='exclude the topics matching this regular expression')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='topic', help='topics not to play')
    parser.add_argument('-m', '--remap', nargs='+', default=[], metavar='FROM:=TO',
                        help='topics to remap: old_topic1:=new_topic1 old_topic2:=new_topic2 ...')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0,
                        help='sleep duration before play, in seconds (e.g. for subscribers to connect)')
    if project_options:
        parser.add_argument('--allow-truncated', action='store_true',
                            help='play a file without summary (a killed recording) up to its last complete chunk '
                            '(not a rosbag2 option)')
        parser.add_argument('--wait-for-subscribers', type=non_negative_float, default=0.0, metavar='SECONDS',
                            help='before playing, wait up to SECONDS until every played topic has a subscriber '
                            '(not a rosbag2 option; rosbag2 has only --delay)')


def run(args):
    """Play the bag; return the exit code (1 with a one-line message on a bad bag)."""
    try:
        remap = parse_remaps(args.remap)
    except ValueError as error:
        print(f'error: {error}', file=sys.stderr)
        return 2
    with signal_stopped_node('rosbag2_player') as (node, stop):
        player = None
        try:
            player = BagPlayer(node, args.bag_path, rate=args.rate, topics=args.topics or None, remap=remap,
                               allow_truncated=getattr(args, 'allow_truncated', False), regex=args.regex or None,
                               exclude_regex=args.exclude_regex or None, exclude_topics=args.exclude_topics)
            node.get_logger().info(f'Playing {player.reader.path} ({len(player.topics)} topics) at rate {args.rate}')
            if args.delay > 0:
                stop.wait(args.delay)
            wait = getattr(args, 'wait_for_subscribers', 0.0)
            if wait > 0:
                missing = player.wait_for_subscribers(wait, stop)
                if missing:
                    node.get_logger().warning(f"no subscriber after {wait:g} s on {', '.join(missing)}; playing anyway")
            count = player.play(stop)
            if not player.wait_for_delivery():
                node.get_logger().warning('some subscribers did not acknowledge the last messages within 5 s')
            node.get_logger().info(f'Played {count} messages')
            return 0
        except TruncatedBag as error:
            print(f'error: {error} (python -m push_bringup.player --allow-truncated plays it)', file=sys.stderr)
            return 1
        except BagError as error:
            print(f'error: {error}', file=sys.stderr)
            return 1
        finally:
            if player is not None:
                player.close()


def main(argv=None):
    parser = argparse.ArgumentParser(prog='player', description='Play an MCAP bag back (ros2 bag play).')
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == '__main__':
    sys.exit(main())
