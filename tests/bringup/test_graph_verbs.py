"""The wheel install's `ros2` verbs against the launched graph (the four nodes, separate
processes over DDS): node, param, service, action, topic info/pub, in ros2cli jazzy's
output forms; and a whole episode driven from the shell alone."""
import dataclasses
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import PointStamped

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'graph'))
from graph_client import GraphClient  # noqa: E402

from push_bringup.executables import find_executable  # noqa: E402
from push_bringup.graph import graph_nodes  # noqa: E402
from push_bringup.launcher import Launcher  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
# The graph, and this test's own client node.
NODES = ['/graph_test_client', '/perception', '/planner', '/planner_push_client', '/ppe', '/sim']


# Seconds a `param get/set/describe/dump` waits for its node (ros2cli's --timeout, default 5 s).
# The graph is up before any test runs, but a fresh CLI process on a loaded 2-core
# machine was once seen to take longer than 5 s to discover /planner ("Node not found").
PARAM_NODE_WAIT = 30


def ros2(*args, timeout=120, stdin=None):
    args = list(args)
    if args[:1] == ['param'] and args[1:2] != ['list'] and '--timeout' not in args:
        args += ['--timeout', PARAM_NODE_WAIT]
    command = [str(find_executable('push_bringup', 'ros2')), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout, input=stdin)


def until(attempt, done, timeout=90):
    """Call attempt() until done(its result), at most `timeout` s; return the last result."""
    deadline = time.monotonic() + timeout
    while True:
        result = attempt()
        if done(result) or time.monotonic() > deadline:
            return result


def ros2_until(done, *args, timeout=90):
    """Run the command until done(stdout), at most `timeout` s; return the last result.

    Each run is a fresh process that discovers the graph anew (there is no daemon) in
    one DDS announcement period; on a loaded machine a participant can answer later, so
    where a test needs every node seen it waits for the command to report them."""
    return until(lambda: ros2(*args), lambda result: done(result.stdout), timeout)


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    folder = tmp_path_factory.mktemp('verbs')
    log = open(folder / 'graph.log', 'w')
    # A user's configuration file: the planner's tuned constants are parameters too.
    config = folder / 'graph.yaml'
    config.write_text('planner:\n  ros__parameters:\n    planner.sample_rounds: 4\n    planner.candidate_gap: -1.0\n')
    nodes = graph_nodes(sim_parameters={'publish_rate': 1.0}, planner_parameters={'push_timeout': 25.0}, config=config)
    launcher = Launcher(nodes, output=log).start()
    client = GraphClient()
    assert client.wait_graph(120), open(log.name).read()
    yield client
    client.close()
    codes = launcher.stop()
    log.close()
    # The log's tail holds the stacks of a node that did not stop (Launcher.stop).
    assert all(code == 0 for code in codes.values()), (codes, open(log.name).read()[-20000:])


def test_node_list_names_each_node_once(graph):
    expected = ''.join(f'{name}\n' for name in NODES)
    result = ros2_until(lambda out: out == expected, 'node', 'list')
    assert result.returncode == 0, result.stderr
    assert result.stdout == expected
    assert 'share an exact name' not in result.stderr
    count = ros2_until(lambda out: out == f'{len(NODES)}\n', 'node', 'list', '-c')
    assert count.stdout == f'{len(NODES)}\n'


def test_node_info_lists_the_endpoints_by_section(graph):
    # A fresh `ros2` lists a node once its name is discovered plus one announcement period.
    # A participant's readers and writers are announced in separate discovery messages:
    # once (loop run 1 at c29e958) the planner's subscriptions had not come by then, once
    # (a fresh clone at ae550b9) its publishers. Ask again until one of each kind is there.
    one_of_each = ('    /pcom: geometry_msgs/msg/PointStamped\n',
                   '    /planner/markers: visualization_msgs/msg/MarkerArray\n',
                   '    /planner/set_parameters: rcl_interfaces/srv/SetParameters\n',
                   '    /push_to_pose: push_msgs/action/PushToPose\n')
    result = ros2_until(lambda out: all(line in out for line in one_of_each), 'node', 'info', '/planner')
    assert result.returncode == 0, result.stderr
    text = result.stdout
    sections = re.findall(r'^  (\w[\w ]*):$', text, re.MULTILINE)
    assert text.startswith('/planner\n  Subscribers:\n')
    assert sections == ['Subscribers', 'Publishers', 'Service Servers', 'Service Clients', 'Action Servers',
                        'Action Clients']
    assert '    /pcom: geometry_msgs/msg/PointStamped\n' in text
    assert '  Publishers:\n' in text and '    /planner/markers: visualization_msgs/msg/MarkerArray\n' in text
    assert '    /planner/set_parameters: rcl_interfaces/srv/SetParameters\n' in text
    # An empty section prints an empty line, as ros2cli's print(*[], sep='\n').
    assert '  Service Clients:\n\n  Action Servers:\n' in text
    assert text.endswith('  Action Servers:\n    /push_to_pose: push_msgs/action/PushToPose\n'
                         '  Action Clients:\n\n')
    # The planner drives the sim through a helper node of its own. A fresh `ros2` lists a
    # node once its name is discovered plus one announcement period; the helper's action
    # client can come later on a loaded machine, so ask again until it is there.
    expected = '  Action Servers:\n\n  Action Clients:\n    /execute_push: push_msgs/action/ExecutePush\n'
    helper = ros2_until(lambda out: out.endswith(expected), 'node', 'info', '/planner_push_client').stdout
    assert helper.endswith(expected), helper
    missing = ros2('node', 'info', '/nobody', '--spin-time', '1')
    assert (missing.returncode, missing.stderr) == (1, "Unable to find node '/nobody'\n")


def test_param_list_get_set_dump(graph):
    listed = ros2('param', 'list', '/planner')
    assert listed.returncode == 0, listed.stderr
    names = [line[2:] for line in listed.stdout.splitlines()]
    assert all(line.startswith('  ') for line in listed.stdout.splitlines())
    assert {'push_timeout', 'seed', 'weights_dir', 'use_sim_time'} <= set(names) and names == sorted(names)
    typed = ros2('param', 'list', '/planner', '--param-type')
    assert '  push_timeout (type: double)\n' in typed.stdout and '  seed (type: integer)\n' in typed.stdout
    assert ros2('param', 'get', '/planner', 'push_timeout').stdout == 'Double value is: 25.0\n'
    assert ros2('param', 'get', '/planner', 'weights_dir').stdout == 'String value is: \n'
    assert ros2('param', 'get', '/planner', 'push_timeout', '--hide-type').stdout == '25.0\n'

    assert ros2('param', 'set', '/planner', 'seed', '7').stdout == 'Set parameter successful\n'
    assert ros2('param', 'get', '/planner', 'seed').stdout == 'Integer value is: 7\n'
    refused = ros2('param', 'set', '/planner', 'seed', 'seven')
    assert refused.returncode == 0 and refused.stdout == ''      # as ros2cli: the failure on stderr, exit 0
    assert refused.stderr.startswith('Setting parameter failed: ') and 'type' in refused.stderr

    dump = ros2('param', 'dump', '/planner')
    assert dump.returncode == 0, dump.stderr
    assert dump.stdout.startswith('/planner:\n  ros__parameters:\n') and dump.stdout.endswith('\n\n')
    parameters = yaml.safe_load(dump.stdout)['/planner']['ros__parameters']
    assert parameters['seed'] == 7 and parameters['push_timeout'] == 25.0 and parameters['weights_dir'] == ''
    assert list(parameters) == sorted(parameters)
    assert ros2('param', 'set', '/planner', 'seed', '0').stdout == 'Set parameter successful\n'
    missing = ros2('param', 'get', '/nobody', 'seed', '--timeout', '1')
    assert (missing.returncode, missing.stderr) == (1, 'Node not found\n')


def test_the_planners_tuned_constants_are_described_read_only_parameters_set_from_the_file(graph):
    from rclpy.parameter_client import AsyncParameterClient
    from push_common.dataclass_parameters import field_comments
    from push_planner.planner import PlannerConfig
    names = [line[2:] for line in ros2('param', 'list', '/planner').stdout.splitlines()]
    assert {f'planner.{field.name}' for field in dataclasses.fields(PlannerConfig)} <= set(names)
    assert ros2('param', 'get', '/planner', 'planner.sample_rounds').stdout == 'Integer value is: 4\n'
    assert ros2('param', 'get', '/planner', 'planner.candidate_gap').stdout == 'Double value is: -1.0\n'
    assert ros2('param', 'get', '/planner', 'planner.push_length').stdout == 'Double value is: 0.025\n'
    refused = ros2('param', 'set', '/planner', 'planner.push_length', '0.03')
    assert refused.stderr.startswith('Setting parameter failed: ') and 'read-only' in refused.stderr, refused
    client = AsyncParameterClient(graph.node, '/planner')
    assert graph.spin_until(lambda: client.services_are_ready(), 30)
    future = client.describe_parameters(['planner.push_length', 'planner.candidate_gap'])
    assert graph.spin_until(future.done, 30)
    push_length, gap = future.result().descriptors
    assert push_length.read_only and push_length.description.startswith('m (paper: 2.5 cm)')
    assert (push_length.floating_point_range[0].from_value, push_length.floating_point_range[0].to_value) == (0.005, 0.1)
    assert 'a negative value: none' in gap.description
    # ros2cli's describe form, from the node's own descriptors.
    described = ros2('param', 'describe', '/planner', 'planner.push_length', 'planner.sample_rounds', 'seed')
    assert described.stdout == (
        f'Parameter name: planner.push_length\n  Type: double\n  Description: {push_length.description}\n'
        '  Constraints:\n    Read only: true\n    Min value: 0.005\n    Max value: 0.1\n'
        'Parameter name: planner.sample_rounds\n  Type: integer\n'
        f'  Description: {field_comments(PlannerConfig)["sample_rounds"]}\n'
        '  Constraints:\n    Read only: true\n    Min value: 1\n    Max value: 100\n    Step: 1\n'
        'Parameter name: seed\n  Type: integer\n'
        '  Description: seed of CAP sampling; goal k of this node uses seed + k\n  Constraints:\n'), described


def test_service_and_action_lists_and_info(graph):
    # The planner's helper node has no parameters, and so no parameter services.
    every_node = [f'{node}/get_parameters [rcl_interfaces/srv/GetParameters]\n' for node in NODES
                  if node != '/planner_push_client']
    # A node's services are announced one by one: a listing that names every node's
    # get_parameters can still lack another of its services, which a later `-c` counts
    # (seen under load: 36 listed, 37 counted). So the listing and the count are taken
    # again until they agree.
    def listing_and_count():
        return (ros2_until(lambda out: all(line in out for line in every_node), 'service', 'list', '-t'),
                ros2('service', 'list', '-c'))

    services, count = until(listing_and_count,
                            lambda taken: taken[1].stdout == f'{len(taken[0].stdout.splitlines())}\n')
    total = len(services.stdout.splitlines())
    assert all(line in services.stdout for line in every_node), services.stdout
    assert '/planner_push_client/get_parameters' not in services.stdout, services.stdout
    assert '/sim/reset [push_msgs/srv/ResetScene]\n' in services.stdout
    assert all(re.fullmatch(r'/\S+ \[\w+/srv/\w+\]', line) for line in services.stdout.splitlines())
    assert count.stdout == f'{total}\n', (services.stdout, count.stdout)
    listed = '/execute_push [push_msgs/action/ExecutePush]\n/push_to_pose [push_msgs/action/PushToPose]\n'
    assert ros2_until(lambda out: out == listed, 'action', 'list', '-t').stdout == listed
    # The test's own GraphClient is a client of /push_to_pose too.
    expected = 'Action: /push_to_pose\nAction clients: 1\n    /graph_test_client\nAction servers: 1\n    /planner\n'
    assert ros2_until(lambda out: out == expected, 'action', 'info', '/push_to_pose').stdout == expected
    typed = ('Action: /execute_push\nAction clients: 1\n    /planner_push_client [push_msgs/action/ExecutePush]\n'
             'Action servers: 1\n    /sim [push_msgs/action/ExecutePush]\n')
    assert ros2_until(lambda out: out == typed, 'action', 'info', '/execute_push', '-t').stdout == typed
    counted = 'Action: /execute_push\nAction clients: 1\nAction servers: 1\n'
    assert ros2_until(lambda out: out == counted, 'action', 'info', '/execute_push', '-c').stdout == counted


def test_topic_info(graph):
    expected = 'Type: push_msgs/msg/Episode\nPublisher count: 1\nSubscription count: 3\n'
    info = ros2_until(lambda out: out == expected, 'topic', 'info', '/push/episode')
    assert info.stdout == expected, info.stderr
    # Discovery names an endpoint's node only once its participant's announcement is in
    # (until then '_NODE_NAME_UNKNOWN_', as ros2cli shows too): wait for the full answer.
    verbose = ros2_until(lambda out: 'Subscription count: 3' in out and '_NODE_NAME_UNKNOWN_' not in out,
                         'topic', 'info', '/push/episode', '-v')
    blocks = verbose.stdout.split('\n\n')
    assert blocks[:2] == ['Type: push_msgs/msg/Episode', 'Publisher count: 1']
    assert blocks[2].startswith('Node name: sim\nNode namespace: /\nTopic type: push_msgs/msg/Episode\n'
                                'Topic type hash: RIHS01_')
    assert '\nEndpoint type: PUBLISHER\nGID: ' in blocks[2]
    assert '\nQoS profile:\n  Reliability: RELIABLE\n' in blocks[2] and '  Durability: TRANSIENT_LOCAL\n' in blocks[2]
    assert blocks[3] == 'Subscription count: 3'
    assert sorted(block.split('\n')[0] for block in blocks[4:7]) == [
        'Node name: perception', 'Node name: planner', 'Node name: ppe']
    assert blocks[7:] == ['']
    unknown = ros2('topic', 'info', '/no/such/topic', '--spin-time', '1')
    assert (unknown.returncode, unknown.stderr) == (1, "Unknown topic '/no/such/topic'\n")


def test_topic_pub_once_waits_for_a_subscriber_and_publishes_the_values(graph):
    received = []
    graph.node.create_subscription(PointStamped, '/verbs_test/point', received.append, 10)
    process = subprocess.Popen([str(find_executable('push_bringup', 'ros2')), 'topic', 'pub', '/verbs_test/point',
                                'geometry_msgs/msg/PointStamped', '{header: {frame_id: table}, point: {x: 0.5, y: -1}}',
                                '--once'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert graph.spin_until(lambda: received, 60)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 0, err
    assert 'acknowledged' not in err        # ours did, before --ack-timeout
    (message,) = received
    assert (message.header.frame_id, message.point.x, message.point.y) == ('table', 0.5, -1.0)
    # The wait is announced while no subscription has matched yet (once a second, as
    # ros2cli does); a publisher that discovers ours at once has nothing to announce.
    waiting = 'Waiting for at least 1 matching subscription(s)...\n'
    rest = out
    while rest.startswith(waiting):
        rest = rest[len(waiting):]
    assert rest.startswith('publisher: beginning loop\n') and waiting not in rest
    assert out.endswith("publisher: beginning loop\npublishing #1: geometry_msgs.msg.PointStamped(header=std_msgs.msg."
                        "Header(stamp=builtin_interfaces.msg.Time(sec=0, nanosec=0), frame_id='table'), "
                        "point=geometry_msgs.msg.Point(x=0.5, y=-1.0, z=0.0))\n\n")


# A subscriber process that says when each message arrives.
ANNOUNCING_SUBSCRIBER = """
import rclpy
from geometry_msgs.msg import PointStamped
rclpy.init()
node = rclpy.create_node('ack_test_subscriber')
node.create_subscription(PointStamped, '/verbs_test/acked', lambda message: print('received', flush=True), 10)
rclpy.spin(node)
"""


def test_topic_pub_waits_for_acknowledgements_and_warns_when_one_never_comes():
    """`--times` with reliable QoS waits until every matched subscription acknowledged
    the messages: a subscriber stopped (SIGSTOP) after the first of two cannot, so the
    publisher says so after --ack-timeout (8 s: a live one answers the writer's next
    heartbeat, within Fast DDS's 3 s period) and still exits 0."""
    import select
    import signal
    from push_common.dds_profile import recorder_profile_variables
    # The stopped subscriber reads over UDP only, as the recorder does. A SIGSTOPped
    # shared-memory reader stalls the writers of the graph that this module's later
    # tests use (docs/results/experiments/fewer_wakes.md, the recorder's stops), and the
    # shared-memory port a SIGKILLed participant leaves behind is taken over by the next
    # participant given its id, here the next `ros2` command, which writers that still
    # push to the old port may never reach (Fast DDS 2.14: eProsima/Fast-DDS#5469, #4728).
    # Twice the two tests after this one then got no reply from the planner.
    subscriber = subprocess.Popen([sys.executable, '-c', ANNOUNCING_SUBSCRIBER], stdout=subprocess.PIPE, text=True,
                                  env={**os.environ, **recorder_profile_variables(os.environ)})
    publisher = None
    try:
        publisher = subprocess.Popen([str(find_executable('push_bringup', 'ros2')), 'topic', 'pub', '/verbs_test/acked',
                                      'geometry_msgs/msg/PointStamped', '{}', '--times', '2', '--rate', '0.5',
                                      '--ack-timeout', '8'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert select.select([subscriber.stdout], [], [], 90)[0], 'the first message never arrived'
        assert subscriber.stdout.readline() == 'received\n'
        subscriber.send_signal(signal.SIGSTOP)     # 2 s before the second message
        out, err = publisher.communicate(timeout=60)
        assert publisher.returncode == 0, err
        assert out.count('publishing #') == 2
        assert err == ('[WARN] not every matched subscription acknowledged the message within 8 s (--ack-timeout)\n')
    finally:
        subscriber.send_signal(signal.SIGCONT)
        subscriber.kill()
        subscriber.wait(10)
        if publisher is not None and publisher.poll() is None:
            publisher.kill()
            publisher.wait(10)


@pytest.mark.parametrize('verb, args, message', [
    ('service', ['call', '/sim/reset', 'push_msgs/srv/ResetScene', '{shap: object3}'],
     "Failed to populate field: shap: push_msgs/srv/ResetScene_Request has no field 'shap' (fields: shape, "),
    ('service', ['call', '/sim/reset', 'push_msgs/srv/ResetScene', '{x: fast}'],
     "Failed to populate field: x: expected a number (double), got 'fast'"),
    ('service', ['call', '/sim/reset', 'push_msgs/srv/Reset'], 'The passed service type is invalid'),
    ('action', ['send_goal', '/push_to_pose', 'push_msgs/action/PushToPose', '{num_samples: -3}'],
     'Failed to populate message fields: num_samples: -3 is out of range for uint32 [0, 4294967295]'),
    ('action', ['send_goal', '/push_to_pose', 'push_msgs/action/PushToPose', '{target_position: [1, 2]}'],
     'Failed to populate message fields: target_position: expected a mapping of the fields of geometry_msgs/msg/Point'),
    ('action', ['send_goal', '/push_to_pose', 'push_msgs/msg/Push', '{}'], 'The passed action type is invalid'),
    ('topic', ['pub', '/x', 'geometry_msgs/msg/PointStamped', '[1, 2]', '--once'],
     'Failed to populate field: values: expected a YAML mapping of field names to values'),
])
def test_bad_values_are_refused_naming_the_field(verb, args, message):
    result = ros2(verb, *args)
    assert result.returncode == 1 and result.stderr.startswith(message), result.stderr
    assert 'Sending goal' not in result.stdout and 'making request' not in result.stdout


def readme_command(prefix):
    """The README's command line that starts with `prefix` (its trailing comment cut)."""
    readme = (REPO / 'README.md').read_text()
    (line,) = [line for line in readme.splitlines() if line.startswith(prefix)]
    return line.split('  #')[0].strip()


def test_the_readme_sets_a_planner_parameter_that_the_planner_takes(graph):
    command = readme_command('ros2 param set /planner ')
    assert command == 'ros2 param set /planner seed 7'
    assert ros2(*command.split()[1:]).stdout == 'Set parameter successful\n'
    assert ros2('param', 'get', '/planner', 'seed').stdout == 'Integer value is: 7\n'
    assert ros2('param', 'set', '/planner', 'seed', '0').stdout == 'Set parameter successful\n'


def test_an_episode_driven_from_the_shell_alone(graph):
    """The README's reset and goal commands, as a user types them, then /pcom."""
    def shell(command):
        result = subprocess.run(['bash', '-c', f'source "{REPO}/env.bash" && {command}'], cwd=REPO,
                                capture_output=True, text=True, timeout=300, env=dict(os.environ))
        assert result.returncode == 0, result.stdout + result.stderr
        return result.stdout

    reset = shell(readme_command('ros2 service call /sim/reset '))
    assert re.search(r"^requester: making request: push_msgs\.srv\.ResetScene_Request\(shape='object3', .*\)\n\n"
                     r"response:\npush_msgs\.srv\.ResetScene_Response\(success=True, message='episode \d+: object3",
                     reset, re.MULTILINE), reset
    command = readme_command('ros2 action send_goal /push_to_pose ')
    assert command.endswith(' --feedback')
    goal = shell(command)
    assert goal.startswith('Waiting for an action server to become available...\nSending goal:\n     goal_type: 0\n'
                           'target_position:\n  x: 0.06\n  y: 0.0\n  z: 0.0\ntarget_rotation: 0.5\n')
    assert re.search(r'^Goal accepted with ID: [0-9a-f]{32}\n\n', goal, re.MULTILINE), goal
    feedback = re.findall(r'^Feedback:\n    stage: (\d)\nstep: (\d+)\n', goal, re.MULTILINE)
    result = re.search(r'^Result:\n    success: true\nstage1_steps: (\d+)\nstage2_steps: (\d+)\n', goal, re.MULTILINE)
    assert result and feedback, goal
    # Feedback and result travel on different DDS entities: the last feedback may come
    # after the result (the CLI then has exited), never more than one per push, in order.
    steps = [(int(stage), int(step)) for stage, step in feedback]
    assert len(steps) <= int(result.group(1)) + int(result.group(2)), goal
    assert steps == sorted(steps) and len(set(steps)) == len(steps), goal
    assert goal.endswith('\nGoal finished with status: SUCCEEDED\n')
    pcom = shell('ros2 topic echo /pcom --once')
    assert re.fullmatch(r'header:\n  stamp:\n    sec: \d+\n    nanosec: \d+\n  frame_id: table\n'
                        r'point:\n  x: -?[\d.e-]+\n  y: -?[\d.e-]+\n  z: 0\.0\n---\n', pcom), pcom
