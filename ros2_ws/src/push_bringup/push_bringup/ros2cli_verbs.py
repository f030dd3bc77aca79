"""The graph verbs of the wheel install's `ros2`: node, param, service, action, interface,
`topic info` and `topic pub`, with ros2cli jazzy's arguments and output forms.

Output as ros2cli prints it (read from its documentation and sources):

    ros2 node list [-a] [-c]                 sorted full names
    ros2 node info NODE                      NODE, then '  Subscribers:', '  Publishers:',
                                             '  Service Servers:', '  Service Clients:',
                                             '  Action Servers:', '  Action Clients:', each
                                             entry '    name: type' (an empty section: an empty line)
    ros2 param list [NODE] [--param-type]    '  name' ('/node:' above each node without NODE)
    ros2 param get NODE NAME [--hide-type]   'Integer value is: 5', 'Double value is: 30.0', ...
    ros2 param set NODE NAME VALUE           'Set parameter successful' (failure on stderr)
    ros2 param dump NODE                     {NODE: {ros__parameters: {...}}} as YAML
    ros2 service list [-t] [-c]              'name [type]'
    ros2 service call NAME TYPE [VALUES]     'requester: making request: <repr>', 'response:', <repr>
    ros2 action list [-t] [-c]
    ros2 action info NAME [-t] [-c]          'Action: NAME', 'Action clients: N', 'Action servers: M'
                                             (each node serving it listed, so two nodes with
                                             one name count twice)
    ros2 action send_goal NAME TYPE GOAL [--feedback]
                                             'Sending goal:', 'Goal accepted with ID: ...',
                                             'Feedback:' (each), 'Result:', 'Goal finished with
                                             status: SUCCEEDED|ABORTED|CANCELED'
    ros2 interface list [-m] [-s] [-a]       'Messages:', '    pkg/msg/Name', 'Services:', 'Actions:'
    ros2 interface show TYPE                 the definition, nested types indented by tabs
    ros2 topic info TOPIC [-v]               'Type: T', 'Publisher count: N', 'Subscription count: M'
                                             (-v: each endpoint's node, GID and QoS)
    ros2 topic pub TOPIC TYPE [VALUES] [-1 | -t N] [-r HZ] [-w N]
                                             'publisher: beginning loop', 'publishing #1: <repr>'

Errors ros2cli reports by returning a text (an unknown node, topic or type, a value
that does not fit a field) go to stderr with exit code 1; bad arguments print the usage
and exit 2. Without a daemon, each command first discovers the graph (`--spin-time`).
"""
import copy
import re
import sys
import time

from push_bringup import message_yaml
from push_bringup.cli_graph import ANNOUNCEMENT_PERIOD, CliGraph, absolute, is_hidden, print_names_and_types, split_node_name
from push_bringup.cli_types import non_negative_float, non_negative_int, positive_float
from push_bringup.interfaces import UnknownInterface, import_interface, installed_interfaces, show_lines
from push_bringup.message_definitions import UnknownMessageType, import_message_type
from push_bringup.message_fill import MessageFieldError, fill_message, parse_values
from push_common.qos import REPLY_LOST_AFTER

# Without a daemon a fresh process discovers the graph first (see cli_graph): list verbs
# listen for `--spin-time` (one announcement period); verbs about one node, topic or
# action wait up to `--spin-time` (5 s) for it to appear, and so do the param verbs
# (`--timeout`: 5 s here where ros2cli's 1 s counts on its daemon knowing the node).
DEFAULT_SPIN_TIME = ANNOUNCEMENT_PERIOD
TARGET_SPIN_TIME = 5.0


class CommandError(Exception):
    """What ros2cli would return as the command's error text (stderr, exit code 1)."""


def _print_lines(lines):
    # As print(*lines, sep='\n'): an empty list still prints an empty line.
    print(*lines, sep='\n')


# -------------------------------------------------------------------- node
def cmd_node_list(args):
    with CliGraph() as graph:
        graph.discover(args.spin_time)
        names = graph.node_names(include_hidden=args.all)
    if args.count_nodes:
        print(len(names))
    elif names:
        if len(set(names)) < len(names):
            print('WARNING: Be aware that there are nodes in the graph that share an exact name, which can have '
                  'unintended side effects.', file=sys.stderr)
        _print_lines(sorted(names))
    return 0


def _endpoint_lines(names_and_types, include_hidden):
    return [f'    {name}: {", ".join(types)}' for name, types in names_and_types
            if include_hidden or not is_hidden(name)]


def cmd_node_info(args):
    from rclpy.action import graph as action_graph
    full_name = absolute(args.node_name)
    with CliGraph() as graph:
        graph.discover(args.spin_time, lambda: graph.has_node(full_name, args.include_hidden))
        count = graph.node_names(args.include_hidden).count(full_name)
        if not count:
            raise CommandError(f"Unable to find node '{args.node_name}'")
        if count > 1:
            print(f'There are {count} nodes in the graph with the exact name "{args.node_name}". '
                  'You are seeing information about only one of them.', file=sys.stderr)
        name, namespace = split_node_name(full_name)
        node = graph.node
        sections = [
            ('Subscribers', node.get_subscriber_names_and_types_by_node(name, namespace)),
            ('Publishers', node.get_publisher_names_and_types_by_node(name, namespace)),
            ('Service Servers', node.get_service_names_and_types_by_node(name, namespace)),
            ('Service Clients', node.get_client_names_and_types_by_node(name, namespace)),
            ('Action Servers', action_graph.get_action_server_names_and_types_by_node(node, name, namespace)),
            ('Action Clients', action_graph.get_action_client_names_and_types_by_node(node, name, namespace)),
        ]
    print(args.node_name)
    for title, entries in sections:
        print(f'  {title}:')
        _print_lines(_endpoint_lines(entries, args.include_hidden))
    return 0


# -------------------------------------------------------------------- param
_PARAMETER_LABELS = {
    # ParameterType value: (label of `param get`, type name of `param list --param-type`)
    1: ('Boolean value is:', 'boolean'), 2: ('Integer value is:', 'integer'),
    3: ('Double value is:', 'double'), 4: ('String value is:', 'string'),
    5: ('Byte values are:', 'byte array'), 6: ('Boolean values are:', 'boolean array'),
    7: ('Integer values are:', 'integer array'), 8: ('Double values are:', 'double array'),
    9: ('String values are:', 'string array'), 0: ('Parameter not set.', 'not set'),
}


def _parameter_client(graph, node_name, include_hidden, timeout):
    """An AsyncParameterClient of the node, once its parameter services are up."""
    from rclpy.parameter_client import AsyncParameterClient
    full_name = absolute(node_name)
    if not graph.spin_for(timeout, lambda: graph.has_node(full_name, include_hidden)):
        raise CommandError('Node not found')
    client = AsyncParameterClient(graph.node, full_name)
    if not client.wait_for_services(timeout_sec=5.0):
        raise CommandError(f'Wait for service timed out waiting for parameter services for node {full_name}')
    return client


def _call(graph, make_future, what, node_name):
    """The response of a parameter service call (`make_future()` sends it; sent again if
    its reply is lost: CliGraph.call_until_answered)."""
    future = graph.call_until_answered(make_future)
    if future.result() is None:
        raise CommandError(f'Exception while calling {what} service of node {node_name}: {future.exception()}')
    return future.result()


def _python_value(parameter_value):
    from rclpy.parameter import parameter_value_to_python
    value = parameter_value_to_python(parameter_value)
    return value.tolist() if hasattr(value, 'tolist') else (list(value) if isinstance(value, tuple) else value)


def cmd_param_list(args):
    from rclpy.parameter_client import AsyncParameterClient
    regex = re.compile(args.filter) if args.filter else None
    with CliGraph() as graph:
        if args.node_name:
            nodes = [absolute(args.node_name)]
            graph.discover(max(args.spin_time, TARGET_SPIN_TIME), lambda: graph.has_node(nodes[0], args.include_hidden_nodes))
            if not graph.has_node(nodes[0], args.include_hidden_nodes):
                raise CommandError('Node not found')
        else:
            graph.discover(args.spin_time)
            nodes = sorted(set(graph.node_names(args.include_hidden_nodes)))
        for node_name in nodes:
            client = AsyncParameterClient(graph.node, node_name)
            if not client.wait_for_services(timeout_sec=5.0):
                print(f'Wait for service timed out waiting for parameter services for node {node_name}')
                continue
            names = sorted(_call(graph, lambda: client.list_parameters(prefixes=args.param_prefixes or None),
                                 'list_parameters', node_name).result.names)
            if regex is not None:
                names = [name for name in names if regex.match(name)]
            if not args.node_name and names:
                print(f'{node_name}:')
            types = {}
            if args.param_type and names:
                described = _call(graph, lambda: client.describe_parameters(names), 'describe_parameters', node_name)
                types = {d.name: _PARAMETER_LABELS.get(d.type, ('', 'unknown'))[1] for d in described.descriptors}
            for name in names:
                print(f'  {name} (type: {types[name]})' if args.param_type else f'  {name}')
    return 0


def cmd_param_get(args):
    with CliGraph() as graph:
        client = _parameter_client(graph, args.node_name, args.include_hidden_nodes, args.timeout)
        response = _call(graph, lambda: client.get_parameters([args.parameter_name]), 'get_parameters', args.node_name)
    if not response.values:
        raise CommandError('Parameter not set')
    value = response.values[0]
    if value.type not in _PARAMETER_LABELS:
        raise CommandError(f"Unknown parameter type '{value.type}'")
    label = _PARAMETER_LABELS[value.type][0]
    python = None if value.type == 0 else _python_value(value)
    if args.hide_type:
        print(python)
    elif python is None:
        print(label)
    else:
        print(label, python)
    return 0


def cmd_param_set(args):
    from rcl_interfaces.msg import Parameter
    from rclpy.parameter import get_parameter_value
    with CliGraph() as graph:
        client = _parameter_client(graph, args.node_name, args.include_hidden_nodes, args.timeout)
        parameter = Parameter(name=args.parameter_name, value=get_parameter_value(string_value=args.value))
        response = _call(graph, lambda: client.set_parameters([parameter]), 'set_parameters', args.node_name)
    (result,) = response.results
    reason = f': {result.reason}' if result.reason else ''
    if result.successful:
        print('Set parameter successful' + reason)
    else:
        # ros2cli prints the failure on stderr and still exits 0.
        print('Setting parameter failed' + reason, file=sys.stderr)
    return 0


def cmd_param_describe(args):
    """ros2cli's form: name, type, description and constraints of each declared parameter
    (an undeclared name: nothing, as rclpy's describe service answers it)."""
    with CliGraph() as graph:
        client = _parameter_client(graph, args.node_name, args.include_hidden_nodes, args.timeout)
        response = _call(graph, lambda: client.describe_parameters(args.parameter_names), 'describe_parameters',
                         args.node_name)
    for descriptor in response.descriptors:
        print('Parameter name:', descriptor.name)
        print('  Type:', _PARAMETER_LABELS.get(descriptor.type, ('', 'unknown'))[1])
        if descriptor.description:
            print('  Description:', descriptor.description)
        print('  Constraints:')
        if descriptor.read_only:
            print('    Read only: true')
        ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
        if ranges:
            print('    Min value:', ranges[0].from_value)
            print('    Max value:', ranges[0].to_value)
            if ranges[0].step:
                print('    Step:', ranges[0].step)
        if descriptor.additional_constraints:
            print('    Additional constraints:', descriptor.additional_constraints)
    return 0


def _nest(tree, dotted_name, value):
    head, dot, rest = dotted_name.partition('.')
    if dot:
        _nest(tree.setdefault(head, {}), rest, value)
    else:
        tree[dotted_name] = value


def cmd_param_dump(args):
    import yaml
    full_name = absolute(args.node_name)
    with CliGraph() as graph:
        client = _parameter_client(graph, args.node_name, args.include_hidden_nodes, args.timeout)
        names = sorted(_call(graph, lambda: client.list_parameters(), 'list_parameters', full_name).result.names)
        values = _call(graph, lambda: client.get_parameters(names), 'get_parameters', full_name).values
    parameters = {}
    for name, value in zip(names, values):
        _nest(parameters, name, _python_value(value))
    print(yaml.dump({full_name: {'ros__parameters': parameters}}, default_flow_style=False))
    return 0


# -------------------------------------------------------------------- service
def list_names(args, lookup, include_hidden=True, count=False):
    """A `list` verb: discover for --spin-time, then print `lookup(node)`'s names and types."""
    with CliGraph() as graph:
        graph.discover(args.spin_time)
        entries = sorted(lookup(graph.node))
    if not include_hidden:
        entries = [(name, types) for name, types in entries if not is_hidden(name)]
    print_names_and_types(entries, count, args.show_types)
    return 0


def cmd_service_list(args):
    return list_names(args, lambda node: node.get_service_names_and_types(), args.include_hidden_services,
                      args.count_services)


def _filled(message, text, what, failure='Failed to populate field', **expand):
    """The message filled from the YAML text, and its stamp setters; CommandError naming the field."""
    try:
        setters = fill_message(message, parse_values(text, what), **expand)
    except MessageFieldError as error:
        raise CommandError(f'{failure}: {error}') from None
    return message, setters


def _values_text(args, name):
    return sys.stdin.read() if args.stdin else getattr(args, name)


def cmd_service_call(args):
    if args.rate is not None and args.rate <= 0:
        raise CommandError('rate must be greater than zero')
    try:
        service = import_interface(args.service_type, 'srv')
    except UnknownInterface as error:
        raise CommandError(f'The passed service type is invalid: {error}') from None
    request, _ = _filled(service.Request(), _values_text(args, 'values'), 'values')
    package, _, name = args.service_type.split('/')
    with CliGraph(f'_ros2cli_requester_{package}_{name}') as graph:
        client = graph.node.create_client(service, args.service_name)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
            while not client.wait_for_service(timeout_sec=1.0):
                pass
        while True:
            print(f'requester: making request: {request!r}\n', flush=True)
            started = time.monotonic()
            future = client.call_async(request)
            response = graph.spin_until_done(future)
            if response is None:
                raise CommandError(f'Exception while calling service: {future.exception()!r}')
            print(f'response:\n{response!r}\n', flush=True)
            if args.rate is None:
                return 0
            time.sleep(max(0.0, started + 1.0 / args.rate - time.monotonic()))


# -------------------------------------------------------------------- action
def cmd_action_list(args):
    from rclpy.action import graph as action_graph
    return list_names(args, action_graph.get_action_names_and_types, count=args.count_actions)


def _action_endpoints(graph, action_name):
    """([(node, types)] of the action's clients, [(node, types)] of its servers)."""
    from rclpy.action import graph as action_graph
    clients, servers = [], []
    for name, namespace in graph.node.get_node_names_and_namespaces():
        full = namespace + ('' if namespace.endswith('/') else '/') + name
        for found, lookup in ((clients, action_graph.get_action_client_names_and_types_by_node),
                              (servers, action_graph.get_action_server_names_and_types_by_node)):
            found.extend((full, types) for action, types in lookup(graph.node, name, namespace) if action == action_name)
    return clients, servers


def cmd_action_info(args):
    action_name = absolute(args.action_name)
    with CliGraph() as graph:
        # An action is there for a user once it has a server (clients alone wait spin_time).
        graph.discover(args.spin_time, lambda: _action_endpoints(graph, action_name)[1])
        clients, servers = _action_endpoints(graph, action_name)
    print(f'Action: {args.action_name}')
    for title, endpoints in (('Action clients', clients), ('Action servers', servers)):
        print(f'{title}: {len(endpoints)}')
        if not args.count:
            for node_name, types in endpoints:
                print(f"    {node_name} [{', '.join(types)}]" if args.show_types else f'    {node_name}')
    return 0


_GOAL_STATUS = {1: 'ACCEPTED', 2: 'EXECUTING', 3: 'CANCELING', 4: 'SUCCEEDED', 5: 'CANCELED', 6: 'ABORTED'}
_ENDED = ('SUCCEEDED', 'CANCELED', 'ABORTED')
#: [s] How long send_goal waits for the server to accept (or reject, or list) a goal.
GOAL_ANSWER_TIMEOUT = 30.0


def _goal_result(graph, client, handle):
    """The goal's result (GetResult response). A result request is sent again once the
    server has listed the goal as ended for REPLY_LOST_AFTER s without an answer: a
    fresh participant's reply can be dropped (CliGraph.call_until_answered)."""
    future, ended_since = handle.get_result_async(), None
    while not future.done():
        graph.executor.spin_once(timeout_sec=0.1)
        if _GOAL_STATUS.get(client.status_of(handle.goal_id.uuid)) in _ENDED:
            ended_since = ended_since or time.monotonic()
            if time.monotonic() - ended_since >= REPLY_LOST_AFTER and not future.done():
                future, ended_since = handle.get_result_async(), time.monotonic()
    return future


def cmd_action_send_goal(args):
    from push_planner.listing_action_client import ListingActionClient, NoAcceptReply
    try:
        action = import_interface(args.action_type, 'action')
    except UnknownInterface as error:
        raise CommandError(f'The passed action type is invalid: {error}') from None
    goal, _ = _filled(action.Goal(), _values_text(args, 'goal'), 'goal', failure='Failed to populate message fields')

    def on_feedback(message):
        print(f'Feedback:\n    {message_yaml.to_yaml(message.feedback, truncate_length=None)}', flush=True)

    with CliGraph(f"_ros2cli_send_goal_{args.action_type.replace('/', '_')}") as graph:
        # Listing: a goal the server lists was accepted even if its accept reply was lost
        # (push_planner.listing_action_client).
        client = ListingActionClient(graph.node, action, args.action_name)
        handle = None
        try:
            print('Waiting for an action server to become available...', flush=True)
            while not client.wait_for_server(timeout_sec=1.0):
                pass
            print(f'Sending goal:\n     {message_yaml.to_yaml(goal, truncate_length=None)}', flush=True)
            try:
                handle, _ = client.send_goal_until_accepted(graph.executor, goal, GOAL_ANSWER_TIMEOUT,
                                                            feedback_callback=on_feedback if args.feedback else None)
            except NoAcceptReply as error:
                raise CommandError(f'Exception while sending goal: {error}') from None
            if not handle.accepted:
                print('Goal was rejected.')
                handle = None
                return 0
            print(f'Goal accepted with ID: {bytes(handle.goal_id.uuid).hex()}\n', flush=True)
            future = _goal_result(graph, client, handle)
            result = future.result()
            if result is None:
                raise CommandError(f'Exception while getting result: {future.exception()!r}')
            handle = None
            print(f'Result:\n    {message_yaml.to_yaml(result.result, truncate_length=None)}')
            print(f'Goal finished with status: {_GOAL_STATUS.get(result.status, "UNKNOWN")}')
            return 0
        finally:
            # Ctrl-C while it ran: cancel it
            if handle is not None and client.status_of(handle.goal_id.uuid) in (1, 2):
                print('Canceling goal...')
                graph.spin_until_done(handle.cancel_goal_async())
                print('Goal canceled.')
            client.destroy()


# -------------------------------------------------------------------- interface
def cmd_interface_list(args):
    interfaces = installed_interfaces()
    chosen = [kind for kind, flag in (('msg', args.only_msgs), ('srv', args.only_srvs), ('action', args.only_actions))
              if flag] or ['msg', 'srv', 'action']
    for kind in chosen:
        print({'msg': 'Messages:', 'srv': 'Services:', 'action': 'Actions:'}[kind])
        for name in interfaces[kind]:
            print(f'    {name}')
    return 0


def cmd_interface_show(args):
    type_name = sys.stdin.readline().strip() if args.type == '-' else args.type
    try:
        lines = show_lines(type_name, all_comments=args.all_comments, no_comments=args.no_comments)
    except (UnknownInterface, OSError) as error:
        raise CommandError(str(error)) from None
    for line in lines:
        print(line)
    return 0


# -------------------------------------------------------------------- topic info / pub
def cmd_topic_info(args):
    topic = absolute(args.topic_name)
    with CliGraph() as graph:
        # A topic is there once it has a publisher (one with subscribers only waits spin_time).
        graph.discover(args.spin_time, lambda: graph.node.count_publishers(topic))
        types = graph.topic_types(topic)
        if not types:
            raise CommandError(f"Unknown topic '{args.topic_name}'")
        end = '\n\n' if args.verbose else '\n'
        print(f'Type: {types[0] if len(types) == 1 else types}', end=end)
        print(f'Publisher count: {graph.node.count_publishers(topic)}', end=end)
        if args.verbose:
            for info in graph.node.get_publishers_info_by_topic(topic):
                print(info, end=end)
        print(f'Subscription count: {graph.node.count_subscribers(topic)}', end=end)
        if args.verbose:
            for info in graph.node.get_subscriptions_info_by_topic(topic):
                print(info, end=end)
    return 0


def _qos_from_args(args):
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, ReliabilityPolicy)
    profile = copy.copy(QoSPresetProfiles.get_from_short_key(args.qos_profile))
    if args.qos_history:
        profile.history = HistoryPolicy[args.qos_history.upper()]
    if args.qos_depth is not None:
        profile.depth = args.qos_depth
    if args.qos_reliability:
        profile.reliability = ReliabilityPolicy[args.qos_reliability.upper()]
    if args.qos_durability:
        profile.durability = DurabilityPolicy[args.qos_durability.upper()]
    return profile


def cmd_topic_pub(args):
    from rclpy.duration import Duration
    try:
        message_class = import_message_type(args.message_type)
    except UnknownMessageType as error:
        raise CommandError(f'The passed message type is invalid: {error}') from None
    times = 1 if args.once else args.times
    wait_for = args.wait_matching_subscriptions if args.wait_matching_subscriptions is not None else int(times != 0)
    if wait_for == 0 and args.max_wait_time_secs is not None:
        raise CommandError('--max-wait-time-secs option is only effective with --wait-matching-subscriptions, '
                           '--once or --times')
    message, stamp_setters = _filled(message_class(), _values_text(args, 'values'), 'values',
                                     expand_header_auto=True, expand_time_now=True)
    with CliGraph(args.node_name) as graph:
        publisher = graph.node.create_publisher(message_class, args.topic_name, _qos_from_args(args))
        started = time.monotonic()
        announced = 0.0
        while publisher.get_subscription_count() < wait_for:
            if time.monotonic() >= announced:
                print(f'Waiting for at least {wait_for} matching subscription(s)...', flush=True)
                announced = time.monotonic() + 1.0
            if args.max_wait_time_secs is not None and time.monotonic() - started >= args.max_wait_time_secs:
                raise CommandError(f'Timed out waiting for subscribers: Expected {wait_for} subcribers but only '
                                   f'got {publisher.get_subscription_count()} subscribers')
            graph.spin_for(0.1)
        print('publisher: beginning loop', flush=True)
        count = 0
        while True:
            now = graph.node.get_clock().now().to_msg()
            for setter in stamp_setters:
                setter(now)
            count += 1
            if args.print and count % args.print == 0:
                print(f'publishing #{count}: {message!r}\n', flush=True)
            publisher.publish(message)
            if times and count >= times:
                break
            graph.spin_for(1.0 / args.rate)
        if times and args.ack_timeout > 0:
            # Matching is seen from each side on its own: our publisher may count a
            # subscription whose reader has not yet matched us and so drops the sample;
            # it takes the writer's resend, so a reliable publisher waits for every
            # matched reader's acknowledgement (ros2cli only keeps alive, and lost the
            # message under load). Acknowledgements answer the writer's periodic heartbeat,
            # so this adds up to Fast DDS's 3 s period. A best-effort one returns at once.
            if not publisher.wait_for_all_acked(Duration(seconds=args.ack_timeout)):
                print(f'[WARN] not every matched subscription acknowledged the message within '
                      f'{args.ack_timeout:g} s (--ack-timeout)', file=sys.stderr, flush=True)
        # Some time for the last message to reach the wire (ros2cli's --keep-alive).
        graph.spin_for(args.keep_alive)
    return 0


# -------------------------------------------------------------------- parsers
def _spin_time(parser, target=False):
    if target:
        parser.add_argument('--spin-time', type=float, default=TARGET_SPIN_TIME,
                            help=f'seconds to wait for it to appear (there is no daemon; default {TARGET_SPIN_TIME:g})')
    else:
        parser.add_argument('--spin-time', type=float, default=DEFAULT_SPIN_TIME,
                            help=f'seconds to listen for discovery (there is no daemon; default {DEFAULT_SPIN_TIME:g})')


def _values_argument(parser, name, example):
    """The message values: a YAML positional, or --stdin."""
    values = parser.add_mutually_exclusive_group()
    values.add_argument(name, nargs='?', default='{}', help=f"values in YAML, e.g. '{example}' (default: {{}})")
    values.add_argument('--stdin', action='store_true', help='read the values from standard input')


def _list_parser(verbs, help_text, count_flag, handler, show_types=True):
    """A `list` verb: -t/--show-types, -c/--<count_flag>, --spin-time."""
    listing = verbs.add_parser('list', help=help_text)
    if show_types:
        listing.add_argument('-t', '--show-types', action='store_true', help='also show the types')
    listing.add_argument('-c', f'--{count_flag}', action='store_true', help='only display the number of them')
    _spin_time(listing)
    listing.set_defaults(handler=handler)
    return listing


def add_node_parsers(verbs):
    node = verbs.add_parser('node', help='nodes of the graph').add_subparsers(
        dest='verb', metavar='{list,info}', required=True)
    listing = _list_parser(node, 'output a list of available nodes', 'count-nodes', cmd_node_list, show_types=False)
    listing.add_argument('-a', '--all', action='store_true', help='display all nodes even hidden ones')
    info = node.add_parser('info', help='output information about a node')
    info.add_argument('node_name')
    info.add_argument('--include-hidden', action='store_true', help='display hidden topics, services and actions')
    _spin_time(info, target=True)
    info.set_defaults(handler=cmd_node_info)


def add_param_parsers(verbs):
    param = verbs.add_parser('param', help='parameters of nodes').add_subparsers(
        dest='verb', metavar='{list,get,set,describe,dump}', required=True)
    listing = param.add_parser('list', help='output a list of available parameters')
    listing.add_argument('node_name', nargs='?')
    listing.add_argument('--filter', help='only parameters matching this regular expression')
    listing.add_argument('--include-hidden-nodes', action='store_true')
    listing.add_argument('--param-prefixes', nargs='+', default=[], help='only parameters with these prefixes')
    listing.add_argument('--param-type', action='store_true', help='print the type of each parameter')
    _spin_time(listing)
    listing.set_defaults(handler=cmd_param_list)
    for verb, handler, help_text in (('get', cmd_param_get, 'get a parameter'), ('set', cmd_param_set, 'set a parameter'),
                                     ('describe', cmd_param_describe, 'show descriptive information about declared '
                                      'parameters'),
                                     ('dump', cmd_param_dump, 'the parameters of a node as YAML')):
        parser = param.add_parser(verb, help=help_text)
        parser.add_argument('node_name')
        parser.add_argument('--include-hidden-nodes', action='store_true')
        if verb == 'describe':
            parser.add_argument('parameter_names', nargs='+', help='names of the parameters')
        elif verb != 'dump':
            parser.add_argument('parameter_name')
        if verb == 'set':
            parser.add_argument('value', help='the value, as YAML (its type is guessed from it)')
        if verb == 'get':
            parser.add_argument('--hide-type', action='store_true', help='hide the type information')
        parser.add_argument('--timeout', metavar='N', type=int, default=int(TARGET_SPIN_TIME),
                            help=f'wait N seconds for the node to appear (default {TARGET_SPIN_TIME:g}: no daemon)')
        parser.set_defaults(handler=handler)


def add_service_parsers(verbs):
    service = verbs.add_parser('service', help='services of the graph').add_subparsers(
        dest='verb', metavar='{list,call}', required=True)
    listing = _list_parser(service, 'output a list of available services', 'count-services', cmd_service_list)
    listing.add_argument('--include-hidden-services', action='store_true')
    call = service.add_parser('call', help='call a service')
    call.add_argument('service_name')
    call.add_argument('service_type', help='e.g. push_msgs/srv/ResetScene')
    _values_argument(call, 'values', '{shape: object3}')
    call.add_argument('-r', '--rate', metavar='N', type=float, help='repeat the call at this rate in Hz')
    call.set_defaults(handler=cmd_service_call)


def add_action_parsers(verbs):
    action = verbs.add_parser('action', help='actions of the graph').add_subparsers(
        dest='verb', metavar='{list,info,send_goal}', required=True)
    _list_parser(action, 'output a list of action names', 'count-actions', cmd_action_list)
    info = action.add_parser('info', help='print information about an action')
    info.add_argument('action_name')
    info.add_argument('-t', '--show-types', action='store_true')
    info.add_argument('-c', '--count', action='store_true')
    _spin_time(info, target=True)
    info.set_defaults(handler=cmd_action_info)
    send = action.add_parser('send_goal', help='send an action goal')
    send.add_argument('action_name')
    send.add_argument('action_type', help='e.g. push_msgs/action/PushToPose')
    _values_argument(send, 'goal', '{target_rotation: 3.14}')
    send.add_argument('-f', '--feedback', action='store_true', help='echo the feedback messages of the goal')
    send.set_defaults(handler=cmd_action_send_goal)


def add_interface_parsers(verbs):
    interface = verbs.add_parser('interface', help='interface types').add_subparsers(
        dest='verb', metavar='{list,show}', required=True)
    listing = interface.add_parser('list', help='list all interface types available')
    listing.add_argument('-m', '--only-msgs', action='store_true')
    listing.add_argument('-s', '--only-srvs', action='store_true')
    listing.add_argument('-a', '--only-actions', action='store_true')
    listing.set_defaults(handler=cmd_interface_list)
    show = interface.add_parser('show', help='output the interface definition')
    comments = show.add_mutually_exclusive_group()
    comments.add_argument('--all-comments', action='store_true', help='also the comments of nested definitions')
    comments.add_argument('--no-comments', action='store_true', help='no comments or blank lines')
    show.add_argument('type', help="e.g. push_msgs/action/PushToPose ('-' reads it from stdin)")
    show.set_defaults(handler=cmd_interface_show)


def add_topic_parsers(topic):
    info = topic.add_parser('info', help='print information about a topic')
    info.add_argument('topic_name')
    info.add_argument('-v', '--verbose', action='store_true',
                      help='also the node, type hash, GID and QoS of each publisher and subscription')
    _spin_time(info, target=True)
    info.set_defaults(handler=cmd_topic_info)
    pub = topic.add_parser('pub', help='publish a message to a topic')
    pub.add_argument('topic_name')
    pub.add_argument('message_type', help='e.g. geometry_msgs/msg/PointStamped')
    _values_argument(pub, 'values', '{header: auto, point: {x: 1}}')
    pub.add_argument('-r', '--rate', metavar='N', type=positive_float, default=1.0, help='publishing rate in Hz (default 1)')
    pub.add_argument('-p', '--print', metavar='N', type=int, default=1, help='only print every N-th message (default 1)')
    times = pub.add_mutually_exclusive_group()
    times.add_argument('-1', '--once', action='store_true', help='publish one message and exit')
    times.add_argument('-t', '--times', type=non_negative_int, default=0, help='publish this many times and exit')
    pub.add_argument('-w', '--wait-matching-subscriptions', type=non_negative_int, default=None,
                     help='wait for this many matching subscriptions (default 1 with --once/--times, else 0)')
    pub.add_argument('--max-wait-time-secs', type=positive_float, default=None)
    pub.add_argument('--keep-alive', metavar='N', type=positive_float, default=0.1,
                     help='keep the node alive N seconds after the last message (default 0.1)')
    pub.add_argument('--ack-timeout', metavar='N', type=non_negative_float, default=5.0,
                     help='with --once/--times and reliable QoS, wait at most N seconds for every matched '
                          'subscription to acknowledge the messages before exiting (default 5, 0: do not wait; '
                          'not in ros2cli)')
    pub.add_argument('-n', '--node-name', help='name of the publishing node')
    pub.add_argument('--qos-profile', default='default',
                     choices=['default', 'system_default', 'sensor_data', 'services_default', 'parameters',
                              'parameter_events', 'action_status_default', 'best_available'])
    pub.add_argument('--qos-depth', type=non_negative_int)
    pub.add_argument('--qos-history', choices=['system_default', 'keep_last', 'keep_all'])
    pub.add_argument('--qos-reliability', choices=['system_default', 'reliable', 'best_effort', 'best_available'])
    pub.add_argument('--qos-durability', choices=['system_default', 'transient_local', 'volatile', 'best_available'])
    pub.set_defaults(handler=cmd_topic_pub)


def add_parsers(verbs, topic):
    """Add the verbs above to the `ros2` parser (`topic`: the subparsers of `ros2 topic`)."""
    add_node_parsers(verbs)
    add_param_parsers(verbs)
    add_service_parsers(verbs)
    add_action_parsers(verbs)
    add_interface_parsers(verbs)
    add_topic_parsers(topic)
