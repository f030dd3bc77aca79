"""The rclpy side of the wheel install's `ros2` command: one hidden node per command.

ros2cli asks its daemon, which has been watching the graph all along; without a daemon
a fresh process must discover the graph first. `CliGraph.discover` spins until what the
command asks about is there (a node, a topic, an action) and then until what the command
will print of it has not changed for SETTLE_TIME (its endpoints are announced right after
it, but on a loaded machine not at once); without a target it spins the `--spin-time`
the user gave.
"""
import os
import time

# How long to keep listening once the target of a command has been seen.
SETTLE_TIME = 1.0


class CliGraph:
    """An rclpy context, a hidden node and an executor for one command."""

    def __init__(self, node_name=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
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

    def discover(self, spin_time, present=None, snapshot=None):
        """Spin spin_time seconds; with `present`, until it is true, then until `snapshot()`
        (default: the graph's names and types) stays the same for SETTLE_TIME, at most
        spin_time more. Return whether `present` held (True without one)."""
        if present is None:
            self.spin_for(spin_time)
            return True
        if not self.spin_for(spin_time, present):
            return False
        snapshot = snapshot or self._graph_snapshot
        deadline = time.monotonic() + spin_time
        last = snapshot()
        while time.monotonic() < deadline:
            self.spin_for(SETTLE_TIME)
            current = snapshot()
            if current == last:
                break
            last = current
        return True

    def _graph_snapshot(self):
        """Every node and its endpoints, as far as discovered."""
        node = self.node
        snapshot = []
        for name, namespace in sorted(node.get_node_names_and_namespaces()):
            try:
                snapshot.append((name, namespace, node.get_publisher_names_and_types_by_node(name, namespace),
                                 node.get_subscriber_names_and_types_by_node(name, namespace),
                                 node.get_service_names_and_types_by_node(name, namespace),
                                 node.get_client_names_and_types_by_node(name, namespace)))
            except RuntimeError:    # NodeNameNonExistentError: it left between the two calls
                snapshot.append((name, namespace))
        return snapshot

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
        self.executor.shutdown()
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
