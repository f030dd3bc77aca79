"""Helpers for tests that talk to real node processes over DDS."""
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from graph_probe import Endpoints, wait_for_endpoints  # noqa: F401 (the tests import both from here)
from push_bringup.executables import find_executable
from push_bringup.launcher import STACK_DUMP_WAIT

REPO = Path(__file__).resolve().parents[2]


class NodeProcess:
    """A node started as its own process, the way `ros2 run` starts it."""

    def __init__(self, package, executable, params=None, args=(), log_dir=None, preexec_fn=None):
        command = [str(find_executable(package, executable)), *args]
        if params:
            command += ['--ros-args'] + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')]
        self.name = f'{package}/{executable}'
        log_dir = Path(log_dir or os.environ.get('PUSH_TEST_LOG_DIR', '/tmp'))
        log_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = log_dir / f'{package}_{executable}_{os.getpid()}_{time.monotonic_ns()}.log'
        self._log = open(self.log_path, 'w+')
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT, env=os.environ.copy(),
                                        preexec_fn=preexec_fn)

    def log(self):
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def wait_until_up(self, timeout=60.0, endpoints=None):
        """Wait until the graph shows this node with the endpoints it creates last in its
        constructor (`endpoints`, by default UP_WHEN's for this executable): a discovery
        event, not its log line. Fails with the log if the process exits first or the
        endpoints never appear."""
        up = endpoints or UP_WHEN[self.name]
        if not wait_for_endpoints(up, timeout, alive=lambda: self.process.poll() is None):
            state = 'exited' if self.process.poll() is not None else f'not up in {timeout} s'
            log = self.log()
            self.close()   # a node that never came up must not stay in the tests' domain
            raise AssertionError(f'{self.name} {state} (the graph shows no {up}); log:\n{log}')

    def interrupt(self, timeout=10.0):
        """Send SIGINT (Ctrl-C) and return the exit code; a process still running after
        `timeout` is killed, and the return value says so (never 0), so that a caller's
        `assert node.interrupt() == 0, node.log()` fails with the log and leaves no process."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            # Every node and helper prints its threads' stacks on SIGUSR1
            # (push_common.node_main): the log then says where it hung.
            self.process.send_signal(signal.SIGUSR1)
            try:
                self.process.wait(STACK_DUMP_WAIT)
            except subprocess.TimeoutExpired:
                pass
            return f'still running {timeout} s after SIGINT (killed; its stacks are in the log)'
        finally:
            self.close()

    def close(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._log.close()


# What says each node executable is up: every node creates these at the end of its
# constructor, so once they are discovered the node has finished starting.
UP_WHEN = {
    'push_sim/sim': Endpoints('sim', publishers=['/push/executed', '/push/episode'], services=['/sim/reset'],
                              action_servers=['/execute_push']),
    'push_perception/perception': Endpoints(
        'perception', publishers=['/perception/object_mask', '/perception/observation', '/perception/contact'],
        subscriptions=['/push/episode', '/camera/image_raw', '/push/executed']),
    'push_planner/ppe': Endpoints(
        'ppe', publishers=['/pcom'],
        subscriptions=['/push/episode', '/perception/object_mask', '/perception/contact', '/push/executed']),
    # The planner's action comes only with the camera model (tests/ros/test_planner_readiness.py):
    # who needs it waits for the action server as well.
    'push_planner/planner': Endpoints('planner', publishers=['/planner/markers'],
                                      subscriptions=['/camera/camera_info', '/camera/pose']),
}


def over_udp(nodes, names):
    """The graph's NodeSpecs `nodes`, those named in `names` reading and writing over UDP
    on loopback only, no shared memory (push_common.dds_profile.recorder_profile_variables).

    A test that SIGKILLs a node gives it this. Twice in the full suite a node did not
    finish its own DDS teardown after the test module had SIGKILLed a sim and a planner
    (the sim in destroy_participant at 8c68e97, the PPE in destroy_node at 1d6c674, both
    in test_graph_faults); the likely cause (inferred, not shown) is a shared-memory port
    of a killed participant: its lock lives in shared memory, and a peer that writes to a
    port whose reader died holding it waits forever (docs/graph_performance.md)."""
    import dataclasses
    from push_common.dds_profile import recorder_profile_variables
    udp = recorder_profile_variables(os.environ)     # (tests/conftest.py sets LOCALHOST)
    assert udp, 'the graph profile does not apply here (RMW or profile variables set): nothing to change'
    unknown = set(names) - {spec.name for spec in nodes}
    assert not unknown, f'no such nodes: {sorted(unknown)}'
    return [dataclasses.replace(spec, env={**spec.env, **udp}) if spec.name in names else spec for spec in nodes]


def shared_memory_segments(pid):
    """{path: bytes} of the Fast DDS shared-memory data segments process `pid` maps: its
    own, and those of writers it reads from (not the ports, `fastrtps_port*`)."""
    segments = {}
    with open(f'/proc/{pid}/maps') as maps:
        for line in maps:
            fields = line.split()
            if len(fields) >= 6 and re.fullmatch(r'/dev/shm/fastrtps_[0-9a-f]{16}', fields[5]):
                low, high = (int(address, 16) for address in fields[0].split('-'))
                segments[fields[5]] = segments.get(fields[5], 0) + high - low
    return segments


def python_process(script, *args, log_dir=None):
    """Run a helper script of the tests with this interpreter as its own process."""
    proc = NodeProcess.__new__(NodeProcess)
    proc.name = Path(script).name
    log_dir = Path(log_dir or '/tmp')
    proc.log_path = log_dir / f'{proc.name}_{os.getpid()}_{time.monotonic_ns()}.log'
    proc._log = open(proc.log_path, 'w+')
    proc.process = subprocess.Popen([sys.executable, str(script), *args], stdout=proc._log,
                                    stderr=subprocess.STDOUT, env=os.environ.copy())
    return proc


def subscribed(node, topics, node_name):
    """A predicate: does the graph `node` sees show node `node_name` subscribed to every
    topic? (A graph event: the subscriber's endpoints were discovered.)"""
    def check():
        return all(any(info.node_name == node_name for info in node.get_subscriptions_info_by_topic(topic))
                   for topic in topics)
    return check


def flushed_by_topic(path, message_types):
    """{topic: messages readable so far} in the MCAP file a recorder is writing (an event
    to wait on: the recorder flushes every --flush-period), for each topic of
    `message_types` ({topic: message class, or None for raw records}), read in one pass;
    every list empty before the file or its header exists."""
    from rclpy.serialization import deserialize_message
    from push_bringup.bag_reader import BagError, BagReader
    by_topic = {topic: [] for topic in message_types}
    try:
        with BagReader(path) as reader:
            for channel, record in reader.messages(topics=list(message_types)):
                by_topic[channel.topic].append(record)
    except (OSError, BagError):     # not created yet, or its header not flushed yet
        return {topic: [] for topic in message_types}
    return {topic: [deserialize_message(r.data, message_types[topic]) for r in records]
            if message_types[topic] else records for topic, records in by_topic.items()}


def flushed(path, topic, message_type=None):
    """The messages on `topic` readable so far in a recorder's file (see `flushed_by_topic`)."""
    return flushed_by_topic(path, {topic: message_type})[topic]


def flushed_messages(path, topic):
    """How many messages on `topic` the recorder's file holds so far (see `flushed`)."""
    return len(flushed(path, topic))


def wait_for_file(process, path, describe):
    """Wait until `path` exists (a started process says it is ready by creating it),
    failing with describe() if the process exits first."""
    while not path.exists():
        assert process.poll() is None, describe()
        try:
            process.wait(0.05)      # it exits, or 50 ms pass, until the file is there
        except subprocess.TimeoutExpired:
            pass


def spin_until(node, predicate, timeout=10.0):
    """Spin `node` until predicate() is true; return whether it became true."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            executor.spin_once(timeout_sec=0.05)
        return predicate()
    finally:
        executor.remove_node(node)


def spin_in_background(executor):
    """Spin `executor` on a daemon thread until its context is shut down (the caller's
    rclpy.try_shutdown ends it); return the thread, to join."""
    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            pass

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    return spinner
