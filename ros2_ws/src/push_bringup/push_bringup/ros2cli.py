"""A `ros2` command for the wheel install, which has no ros2cli, rosbag2 or launch.

It offers the verbs this project uses, with ros2cli's (jazzy) arguments and output forms:

    ros2 run PKG EXE [args...]          exec the executable `ros2 run` would find
    ros2 topic list [-t]                topic names (and types), sorted
    ros2 topic echo TOPIC [TYPE] [--once] [--field a.b] [--qos-reliability R] ...
                                        each message as block YAML, then '---'
    ros2 topic hz TOPIC [--window N]    'average rate: X' and min/max/std dev/window, each second
    ros2 topic info TOPIC [-v] / ros2 topic pub TOPIC TYPE [VALUES] [-1]
    ros2 bag record [-a | --topics T...] [-e REGEX] [-o OUT] [-p MS] [--storage-preset-profile P]
    ros2 bag play BAG [--rate R] [--topics T...] [--remap FROM:=TO...]
    ros2 bag info BAG
    ros2 node list|info, ros2 param list|get|set|dump, ros2 service list|call,
    ros2 action list|info|send_goal [--feedback], ros2 interface list|show
                                        (push_bringup.ros2cli_verbs)

Unknown verbs and bad arguments print the usage on stderr and exit 2. The bag verbs are
the CLIs of `push_bringup.recorder` and `push_bringup.player` (the libraries
`BagRecorder`, `BagPlayer`); the YAML of `topic echo` is `push_bringup.message_yaml`.

Differences from ros2cli, by design: there is no daemon, so the list verbs listen
`--spin-time` seconds (3: one DDS announcement period) for discovery, and the verbs
about one node, topic or action wait up to `--spin-time` for it to appear (see
`cli_graph`); `topic echo --timeout` ends a wait for a message. Each command is a fresh
participant, whose reply rmw_fastrtps can drop right after discovery: the parameter
verbs send their request again after `REPLY_LOST_AFTER` s without an answer, and
`action send_goal` takes a listed goal as accepted and asks for its result again once
the server lists it as ended (`ros2cli_verbs`); `service call` sends once, since a
generic request may not bear being served twice.

Where this is installed: ament_python puts console scripts in
`install/push_bringup/lib/push_bringup/`, which is not on PATH, so that with a full
ROS 2 install (`source /opt/ros/jazzy/setup.bash`, the Docker image) the real `ros2` is
the one that runs. Only the wheel install's `env.bash` puts that directory on PATH.
"""
import argparse
import os
import shlex
import statistics
import sys
import time

from push_bringup import message_yaml, player, qos_yaml, recorder, ros2cli_verbs
from push_bringup.cli_graph import CliGraph, absolute
from push_bringup.bag_metadata import format_info
from push_bringup.bag_reader import BagError, BagReader
from push_bringup.executables import ExecutableNotFound, find_executable
from push_bringup.message_definitions import UnknownMessageType, import_message_type


# -------------------------------------------------------------------- run
def cmd_run(args):
    try:
        path = find_executable(args.package, args.executable)
    except ExecutableNotFound as error:
        print(error, file=sys.stderr)
        return 1
    command = shlex.split(args.prefix) + [str(path)] if args.prefix else [str(path)]
    # exec: the node becomes this process, so signals (Ctrl-C, kill) and the exit code
    # are the node's own, as with ros2cli's forwarding.
    os.execvp(command[0], command + list(args.argv))


# -------------------------------------------------------------------- topic
def cmd_topic_list(args):
    return ros2cli_verbs.list_names(args, lambda node: node.get_topic_names_and_types(), args.include_hidden_topics,
                                    args.count_topics)


def _message_class(graph, topic, type_name, spin_time):
    """The class of `type_name`, or of the topic's type once it appears in the graph.

    Either way it waits (up to spin_time) for a publisher, so that the QoS chosen from
    the publishers' offers sees them (a latched topic is only heard as transient local)."""
    graph.spin_for(spin_time, lambda: graph.node.get_publishers_info_by_topic(topic))
    if type_name is None:
        types = graph.topic_types(topic)
        if not types:
            raise LookupError(f'topic [{topic}] does not appear to be published yet: '
                              'could not determine its type (give it: ros2 topic echo TOPIC TYPE)')
        if len(types) > 1:
            raise LookupError(f"topic [{topic}] has several types: {', '.join(types)}")
        type_name = types[0]
    return import_message_type(type_name)


def _echo_qos(graph, topic, args):
    """ros2cli's choice: sensor data (depth 5), made reliable / transient local when every
    publisher is, unless given on the command line."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    offers = [info.qos_profile for info in graph.node.get_publishers_info_by_topic(topic)]
    qos = qos_yaml.request_for_offers(offers, depth=args.qos_depth)
    if args.qos_reliability:
        qos.reliability = ReliabilityPolicy[args.qos_reliability.upper()]
    if args.qos_durability:
        qos.durability = DurabilityPolicy[args.qos_durability.upper()]
    return qos


def _message_class_or_report(graph, topic, args):
    """The topic's message class, or None after printing why it cannot be had."""
    try:
        return _message_class(graph, topic, args.message_type, args.spin_time)
    except (LookupError, UnknownMessageType) as error:
        print(f'error: {error}', file=sys.stderr)
        return None


def cmd_topic_echo(args):
    topic = absolute(args.topic_name)
    truncate = None if args.full_length else args.truncate_length
    fields = [name for name in (args.field or '').split('.') if name]
    if args.field is not None and not fields:
        print(f"error: invalid field value '{args.field}'", file=sys.stderr)
        return 1
    with CliGraph() as graph:
        message_class = _message_class_or_report(graph, topic, args)
        if message_class is None:
            return 1
        pending, printed = [], 0
        graph.node.create_subscription(message_class, topic, pending.append, _echo_qos(graph, topic, args))
        deadline = time.monotonic() + args.timeout if args.timeout else None
        try:
            while not (args.once and printed):
                if not pending:
                    if deadline is not None and time.monotonic() > deadline:
                        print(f'error: no message on {topic} in {args.timeout} s', file=sys.stderr)
                        return 1
                    graph.executor.spin_once(timeout_sec=0.1)
                    continue
                value = pending.pop(0)
                for field in fields:
                    if field not in getattr(value, 'get_fields_and_field_types', dict)():
                        print(f"error: invalid field '{args.field}': {type(value).__name__} has no "
                              f"field '{field}'", file=sys.stderr)
                        return 1
                    value = getattr(value, field)
                sys.stdout.write(message_yaml.echo_text(value, truncate, args.no_arr, args.no_str,
                                                        args.flow_style))
                sys.stdout.flush()
                printed += 1
        except KeyboardInterrupt:
            pass
    return 0


def hz_line(arrivals_ns):
    """ros2cli's rate report of arrival times (ns), or None with fewer than 2."""
    if len(arrivals_ns) < 2:
        return None
    intervals = [(b - a) / 1e9 for a, b in zip(arrivals_ns, arrivals_ns[1:])]
    mean = sum(intervals) / len(intervals)
    std_dev = statistics.pstdev(intervals)
    return (f'average rate: {1.0 / mean:.3f}\n\tmin: {min(intervals):.3f}s max: {max(intervals):.3f}s '
            f'std dev: {std_dev:.5f}s window: {len(arrivals_ns)}')


def cmd_topic_hz(args):
    from rclpy.qos import qos_profile_sensor_data
    topic = absolute(args.topic_name)
    with CliGraph() as graph:
        message_class = _message_class_or_report(graph, topic, args)
        if message_class is None:
            return 1
        arrivals, counts = [], {'received': 0, 'reported': 0}

        def on_message(_):
            arrivals.append(time.monotonic_ns())
            counts['received'] += 1

        # Raw bytes: measuring the rate needs no deserialisation.
        graph.node.create_subscription(message_class, topic, on_message, qos_profile_sensor_data, raw=True)

        def report():
            del arrivals[:-args.window]
            if counts['received'] == counts['reported']:
                if arrivals:
                    print('no new messages', flush=True)
                return
            counts['reported'] = counts['received']
            line = hz_line(arrivals)
            if line:
                print(line, flush=True)

        graph.node.create_timer(1.0, report)
        try:
            while True:
                graph.executor.spin_once(timeout_sec=0.1)
        except KeyboardInterrupt:
            pass
    return 0


# -------------------------------------------------------------------- bag
def cmd_bag_info(args):
    try:
        with BagReader(args.bag_path, allow_truncated=True) as reader:
            summary = reader.summary()
    except BagError as error:
        print(f'error: {error}', file=sys.stderr)
        return 1
    if summary.truncated:
        print(f'warning: {summary.files[0]} is truncated (not finalised): counted up to its last '
              'complete chunk', file=sys.stderr)
    sys.stdout.write(format_info(summary))
    return 0


# -------------------------------------------------------------------- parser
def make_parser():
    parser = argparse.ArgumentParser(prog='ros2', description='ros2 for the wheel install of this project')
    verbs = parser.add_subparsers(dest='command', required=True,
                                  metavar='{run,topic,bag,node,param,service,action,interface}')

    run = verbs.add_parser('run', help='run an executable of a package')
    run.add_argument('--prefix', help='prefix command, e.g. "gdb -ex run --args"')
    run.add_argument('package')
    run.add_argument('executable')
    run.add_argument('argv', nargs=argparse.REMAINDER, help='arguments of the executable')
    run.set_defaults(handler=cmd_run)

    topic = verbs.add_parser('topic', help='topics of the graph').add_subparsers(
        dest='verb', metavar='{list,echo,hz,info,pub}', required=True)
    listing = topic.add_parser('list', help='list the topics')
    listing.add_argument('-t', '--show-types', action='store_true')
    listing.add_argument('-c', '--count-topics', action='store_true')
    listing.add_argument('--include-hidden-topics', action='store_true')
    listing.add_argument('--spin-time', type=float, default=ros2cli_verbs.DEFAULT_SPIN_TIME,
                         help='seconds to listen for discovery (there is no daemon; default 3)')
    listing.set_defaults(handler=cmd_topic_list)

    echo = topic.add_parser('echo', help='print the messages of a topic')
    echo.add_argument('topic_name')
    echo.add_argument('message_type', nargs='?', help='pkg/msg/Type (default: from the graph)')
    echo.add_argument('--once', action='store_true', help='print one message and exit')
    echo.add_argument('--field', help='print only this field, e.g. header.stamp')
    echo.add_argument('--qos-reliability', choices=['reliable', 'best_effort', 'system_default'])
    echo.add_argument('--qos-durability', choices=['volatile', 'transient_local', 'system_default'])
    echo.add_argument('--qos-depth', type=int, default=5)
    echo.add_argument('-l', '--truncate-length', type=int, default=message_yaml.DEFAULT_TRUNCATE_LENGTH)
    echo.add_argument('-f', '--full-length', action='store_true', help='never truncate')
    echo.add_argument('--no-arr', action='store_true', help='print arrays as their type and length')
    echo.add_argument('--no-str', action='store_true', help='print strings as their length')
    echo.add_argument('--flow-style', action='store_true')
    echo.add_argument('--spin-time', type=float, default=5.0, help='seconds to wait for the topic')
    echo.add_argument('--timeout', type=float, help='give up (exit 1) after this many seconds without a message')
    echo.set_defaults(handler=cmd_topic_echo)

    hz = topic.add_parser('hz', help='print the rate of a topic')
    hz.add_argument('topic_name')
    hz.add_argument('message_type', nargs='?')
    hz.add_argument('-w', '--window', type=int, default=10000, help='messages in the window')
    hz.add_argument('--spin-time', type=float, default=5.0, help='seconds to wait for the topic')
    hz.set_defaults(handler=cmd_topic_hz)

    bag = verbs.add_parser('bag', help='record, play and inspect MCAP bags').add_subparsers(
        dest='verb', metavar='{record,play,info}', required=True)
    record = bag.add_parser('record', help='record topics to a bag')
    recorder.add_arguments(record, project_options=False)
    record.set_defaults(handler=recorder.run)
    play = bag.add_parser('play', help='play a bag back')
    player.add_arguments(play, project_options=False)
    play.set_defaults(handler=player.run)
    info = bag.add_parser('info', help='summary of a bag')
    info.add_argument('bag_path')
    info.set_defaults(handler=cmd_bag_info)
    ros2cli_verbs.add_parsers(verbs, topic)
    return parser


def main(argv=None):
    args = make_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ros2cli_verbs.CommandError as error:
        # ros2cli's form: the command's error text on stderr, exit code 1.
        print(error, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0


if __name__ == '__main__':
    sys.exit(main())
