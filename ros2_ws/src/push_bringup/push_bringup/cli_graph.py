"""The rclpy side of the wheel install's `ros2` command: one hidden node per command.

ros2cli asks its daemon, which has been watching the graph all along; without a daemon
a fresh process must discover the graph first. Fast DDS participants answer a newcomer's
first announcements at once, but on this localhost-only set-up not every participant is
reached by them (and a loaded machine answers late): the ones missed announce themselves
within their announcement period, 3 s. So a command that prints a picture of the graph
listens for one ANNOUNCEMENT_PERIOD (lists: `--spin-time`, default 3 s); one about a
named node, topic or action waits up to `--spin-time` for it and listens one period in
all (`CliGraph.discover`).
"""
import contextlib
import os
import signal
import threading
import time

from push_common.qos import REPLY_LOST_AFTER
from push_common.signal_stop import stop_on_signals

# Fast DDS's participant announcement period: after it every participant on the
# machine has announced itself to a newcomer at least once.
ANNOUNCEMENT_PERIOD = 3.0


class CliGraph:
    """An rclpy context, a hidden node and an executor for one command."""

    def __init__(self, node_name=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        from rclpy.signals import SignalHandlerOptions
        if threading.current_thread() is threading.main_thread():
            # A command started in the background inherits SIGINT ignored: Ctrl-C (or a
            # supervisor's SIGINT) must still stop it.
            signal.signal(signal.SIGINT, signal.default_int_handler)
        self.context = rclpy.Context()
        # Ctrl-C as a plain KeyboardInterrupt, with the context still valid: rclpy's own
        # handler shuts the context down from the signal, which raced with the command's
        # loop and its clean-up (a `topic hz` that never exited).
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(node_name or f'_ros2cli_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds, until=lambda: False):
        """Spin until `until()` is true or `seconds` passed; return until()."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not until():
            self.executor.spin_once(timeout_sec=min(0.05, max(deadline - time.monotonic(), 0)))
        return until()

    def spin_until_done(self, future):
        """Spin until the future is done (Ctrl-C interrupts); return its result."""
        while not future.done():
            self.executor.spin_once(timeout_sec=0.1)
        return future.result()

    def call_until_answered(self, make_future, resend_after=REPLY_LOST_AFTER):
        """The done future of `make_future()` (which sends a request), sending it again
        each time `resend_after` s pass without an answer: rmw_fastrtps drops a reply to
        a client that the server has not matched yet (push_common.qos.REPLY_LOST_AFTER),
        and each command is a fresh participant. Only for requests that may be served
        twice (reading or setting parameters)."""
        while True:
            future = make_future()
            if self.spin_for(resend_after, future.done):
                return future

    def discover(self, spin_time, present=None):
        """Listen spin_time seconds; with `present`, until it is true and one announcement
        period has passed (at most spin_time). Return whether `present` held (True without)."""
        if present is None:
            self.spin_for(spin_time)
            return True
        started = time.monotonic()
        if not self.spin_for(spin_time, present):
            return False
        self.spin_for(min(ANNOUNCEMENT_PERIOD, spin_time) - (time.monotonic() - started))
        return True

    def node_names(self, include_hidden=False):
        """Full names ('/ns/name') of the nodes in the graph, unsorted, duplicates kept."""
        names = []
        for name, namespace in self.node.get_node_names_and_namespaces():
            if not include_hidden and (not name or name.startswith('_')):
                continue
            names.append(namespace + ('' if namespace.endswith('/') else '/') + name)
        return names

    def has_node(self, full_name, include_hidden=False):
        return full_name in self.node_names(include_hidden)

    def topic_types(self, topic):
        return dict(self.node.get_topic_names_and_types()).get(topic)

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.close()


def split_node_name(full_name):
    """(name, namespace) of '/ns/name' (a name without '/' is in the root namespace)."""
    full_name = full_name if full_name.startswith('/') else '/' + full_name
    namespace, name = full_name.rsplit('/', 1)
    return name, namespace or '/'


def is_hidden(name):
    """A name with a token starting with '_' (e.g. /x/_action/status) is hidden."""
    return any(token.startswith('_') for token in name.split('/'))


def print_names_and_types(names_and_types, count=False, show_types=False):
    """What `topic list`, `service list` and `action list` print: the number of entries, or
    each name (with its types in brackets)."""
    if count:
        print(len(names_and_types))
        return
    for name, types in names_and_types:
        print(f"{name} [{', '.join(types)}]" if show_types else name)


def absolute(name):
    """'/name' of 'name' (node, topic, service and action names on the command line)."""
    return name if name.startswith('/') else '/' + name


@contextlib.contextmanager
def signal_stopped_node(name, ros_arguments=None):
    """(node, stop) for a long-running command (record, play, the Foxglove bridge): rclpy
    without its own signal handlers, which would shut the context down under the
    command's feet, and an Event that SIGINT and SIGTERM set (push_common.signal_stop), so
    that the command ends its work cleanly (a bag finalised) on Ctrl-C and `kill` alike."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=ros_arguments, signal_handler_options=SignalHandlerOptions.NO)
    with stop_on_signals() as stop:
        node = rclpy.create_node(name)
        try:
            yield node, stop
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


def spin_until_set(node, stop):
    """Spin `node` until `stop` is set."""
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.1)
