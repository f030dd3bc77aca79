"""What the tests wait on before they talk to a node: its endpoints in the ROS graph, as a
probe participant of its own discovers them.

The probe runs as a process of its own (`wait_for_endpoints` starts it, this file's
`main`): the test process never tears the probe's DDS participant down itself. In the
second of two full-suite runs at 26471b5 the test process hung for 17 minutes inside
`probe.destroy_node()`, Fast DDS spinning in `DomainParticipant::set_listener` with the
GIL held (the teardown race of eProsima/Fast-DDS issue 6513), where no pytest timeout can
act. A probe process stuck the same way is killed after PROBE_TEARDOWN_WAIT; its answer
came before its teardown and stands.

Each call has a fresh probe: a participant that lived through earlier tests would still
show the endpoints of a node killed there until their lease expired, and a restarted node
would look up before it is.
"""
import json
import os
import select
import signal
import subprocess
import sys
import time

# Seconds a probe has to tear its participant down once it has answered (tens of
# milliseconds when nothing goes wrong).
PROBE_TEARDOWN_WAIT = 10.0
# Seconds a probe may take to start (the interpreter and rclpy) on top of the wait asked for.
PROBE_START_ALLOWANCE = 30.0
SEEN, NOT_SEEN = 'seen', 'not seen'


class Endpoints:
    """A node's name and some of its endpoints, as the graph shows them once discovered."""

    KINDS = ('publishers', 'subscriptions', 'services', 'action_servers')

    def __init__(self, node, publishers=(), subscriptions=(), services=(), action_servers=()):
        self.node, self.publishers, self.subscriptions = node, set(publishers), set(subscriptions)
        self.services, self.action_servers = set(services), set(action_servers)

    def to_json(self):
        return json.dumps({'node': self.node, **{kind: sorted(getattr(self, kind)) for kind in self.KINDS}})

    @classmethod
    def from_json(cls, text):
        return cls(**json.loads(text))

    def seen_by(self, probe):
        from rclpy.action import get_action_server_names_and_types_by_node
        namespace = '/'
        if (self.node, namespace) not in probe.get_node_names_and_namespaces():
            return False
        try:
            shown = (
                (self.publishers, probe.get_publisher_names_and_types_by_node(self.node, namespace)),
                (self.subscriptions, probe.get_subscriber_names_and_types_by_node(self.node, namespace)),
                (self.services, probe.get_service_names_and_types_by_node(self.node, namespace)),
                (self.action_servers, get_action_server_names_and_types_by_node(probe, self.node, namespace)))
        except Exception:   # the node left the graph between the two queries
            return False
        return all(wanted <= {name for name, _ in names} for wanted, names in shown)

    def __str__(self):
        parts = [f'{kind.replace("_", " ")} {sorted(getattr(self, kind))}' for kind in self.KINDS
                 if getattr(self, kind)]
        return f'/{self.node} with ' + ', '.join(parts)


def probe_command(endpoints, timeout):
    """The command line of a probe process (this file run by this interpreter)."""
    return [sys.executable, __file__, endpoints.to_json(), str(timeout)]


def wait_for_endpoints(endpoints, timeout, alive=lambda: True):
    """Watch the graph from a probe process until `endpoints` appear (True), the timeout
    passes or alive() turns false (False)."""
    probe = subprocess.Popen(probe_command(endpoints, timeout), stdout=subprocess.PIPE, text=True,
                             env=os.environ.copy())
    answer = None
    try:
        deadline = time.monotonic() + timeout + PROBE_START_ALLOWANCE
        while answer is None and alive() and time.monotonic() < deadline:
            readable, _, _ = select.select([probe.stdout], [], [], 0.05)
            if readable:
                answer = probe.stdout.readline().strip()   # '' if it exited without answering
        return answer == SEEN and alive()
    finally:
        if answer is None and probe.poll() is None:
            probe.send_signal(signal.SIGTERM)    # asks it to stop watching and tear down
        try:
            probe.wait(PROBE_TEARDOWN_WAIT)
        except subprocess.TimeoutExpired:
            probe.kill()
            probe.wait()
        probe.stdout.close()


def main(argv):
    """The probe process: print SEEN once the endpoints (JSON, argv[1]) are in the graph,
    or NOT_SEEN after argv[2] seconds or on SIGTERM, then tear down."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    endpoints, timeout = Endpoints.from_json(argv[1]), float(argv[2])
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = rclpy.create_node(f'graph_probe_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    try:
        deadline = time.monotonic() + timeout
        seen = endpoints.seen_by(probe)
        while not seen and not stop and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)    # looks again every 50 ms
            seen = endpoints.seen_by(probe)
        print(SEEN if seen else NOT_SEEN, flush=True)
    finally:
        executor.remove_node(probe)
        probe.destroy_node()
        rclpy.shutdown(context=context)


if __name__ == '__main__':
    main(sys.argv)
