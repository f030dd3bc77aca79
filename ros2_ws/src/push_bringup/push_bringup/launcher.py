"""Bring the node graph up on the wheel install (which has no `launch`).

Starts each node of push_bringup.graph as its own process, found by the rules of
`ros2 run`, with the same parameters as the launch file; prefixes every output line
with the node's name; on Ctrl-C (or SIGTERM) stops them all with SIGINT, then SIGTERM,
then SIGKILL, waiting a bounded time at each step. A program that runs a Launcher (the
main job, the soak) stops its nodes on SIGTERM too: see `Launcher.start`.

    python -m push_bringup.launcher [--config FILE] [--param node.name:=value ...]
"""
import argparse
import os
import signal
import subprocess
import sys
import threading
import time

from push_bringup.executables import find_executable
from push_bringup.graph import graph_nodes
from push_bringup.native_stacks import native_stacks
from push_common.signal_stop import stop_on_signals


#: [s] how long a node that did not stop is given to print its stacks before the next signal
STACK_DUMP_WAIT = 0.5
#: [s] at most this long for a stopped node's last output lines to be relayed
RELAY_DRAIN_TIMEOUT = 5.0


def parameter_arguments(parameters):
    return [a for name, value in parameters.items() for a in ('-p', f'{name}:={value}')]


def node_name_remap(spec):
    """The remap that names the node of `spec`, scoped to that node.

    A bare `__node:=NAME` renames every node of the process: the planner's helper node
    (`planner_push_client`) would become a second /planner, serving /planner's parameter
    services too, so `ros2 param set /planner ...` could reach either. Scoped to the
    node's own name (each executable's node is named as the executable), it renames only
    the node it is meant for."""
    return f'{spec.executable}:__node:={spec.name}'


def _exit_on_first_sigterm(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    raise SystemExit(128 + signum)


class Launcher:
    """The graph's processes; a context manager that always stops them."""

    def __init__(self, nodes, output=sys.stdout, env=None):
        self.nodes = nodes
        self.output = output
        self.env = dict(env or os.environ)
        # (Each node then takes the graph's Fast DDS profile itself: push_common.dds_profile.)
        self.env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        self.env['PYTHONUNBUFFERED'] = '1'
        self.processes = []
        self._sigterm_before = None
        self._relays = []
        self._lock = threading.Lock()

    def start(self):
        """Start the nodes. From here to `stop`, a SIGTERM to this process raises
        SystemExit in its main thread (where it has no handler of its own yet), so the
        caller's `finally` or `with` stops the nodes: Python's default SIGTERM ends the
        process at once, and its nodes would run on without a parent (found with the
        soak, `pkill -f push_bringup.soak`). A second SIGTERM before `stop` ends it at once;
        one during `stop` is ignored, as `stop` is already doing what it asks."""
        self._sigterm_before = None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL):
            self._sigterm_before = signal.signal(signal.SIGTERM, _exit_on_first_sigterm)
        self.processes = [(spec, self._spawn(spec)) for spec in self.nodes]
        return self

    def _spawn(self, spec):
        width = max(len(n.name) for n in self.nodes)
        command = [str(find_executable(spec.package, spec.executable)), '--ros-args',
                   '-r', node_name_remap(spec), *parameter_arguments(spec.parameters)]
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   env={**self.env, **spec.env},
                                   text=True, bufsize=1)
        relay = threading.Thread(target=self._relay, args=(f'[{spec.name:<{width}}] ', process), daemon=True)
        relay.start()
        self._relays.append(relay)
        return process

    def process(self, name):
        """The running process of node `name`."""
        return next(p for spec, p in self.processes if spec.name == name)

    def restart(self, name, timeout=10.0, kill=False):
        """Stop node `name` (SIGINT, or SIGKILL if `kill`; SIGKILL after `timeout`) and
        start it again; returns the old process's exit code."""
        index = next(i for i, (spec, _) in enumerate(self.processes) if spec.name == name)
        spec, process = self.processes[index]
        process.send_signal(signal.SIGKILL if kill else signal.SIGINT)
        try:
            code = process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            code = process.wait()
        self.processes[index] = (spec, self._spawn(spec))
        return code

    def _say(self, text):
        with self._lock:
            self.output.write(f'[launcher] {text}\n')
            self.output.flush()

    def _say_native_stacks(self, name, pid):
        stacks, why_not = native_stacks(pid)
        if stacks is None:
            self._say(f'{name}: no native stacks ({why_not})')
            return
        self._say(f'{name}: native stacks (gdb):')
        with self._lock:
            self.output.write(''.join(f'[launcher] {line}\n' for line in stacks.splitlines()))
            self.output.flush()

    def _relay(self, prefix, process):
        for line in process.stdout:
            with self._lock:
                self.output.write(prefix + line)
                self.output.flush()

    def failed(self):
        """(spec, exit code) of the first node that has exited, or None."""
        for spec, process in self.processes:
            if process.poll() is not None:
                return spec, process.returncode
        return None

    def stop(self, timeout=10.0):
        """SIGINT all, then SIGTERM, then SIGKILL; returns {node name: exit code}.

        A node still running when the launcher escalates is first sent SIGUSR1, on
        which every node (push_common.node_main) prints its threads' Python stacks into
        this output: the log then shows where it hung. Before the SIGKILL its native
        stacks follow too (gdb, where installed): a hang inside the middleware shows in
        Python only as the call that entered it."""
        owns_sigterm = self._sigterm_before is not None and threading.current_thread() is threading.main_thread()
        if owns_sigterm:     # already stopping, within bounded waits: a SIGTERM now changes nothing
            signal.signal(signal.SIGTERM, lambda *_: None)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [(spec, p) for spec, p in self.processes if p.poll() is None]
            if not alive:
                break
            for spec, process in alive:
                if sig != signal.SIGINT:
                    self._say(f'{spec.name} has not stopped {timeout:g} s after the last signal: '
                              f'its stacks (SIGUSR1) follow, then {signal.Signals(sig).name}')
                    process.send_signal(signal.SIGUSR1)
                    try:    # a SIGKILL sent at once would overtake the dump
                        process.wait(STACK_DUMP_WAIT)
                    except subprocess.TimeoutExpired:
                        pass
                    if sig == signal.SIGKILL and process.poll() is None:
                        self._say_native_stacks(spec.name, process.pid)
                if process.poll() is None:
                    process.send_signal(sig)
            alive = [process for _, process in alive]
            deadline = time.monotonic() + timeout
            for process in alive:
                try:
                    process.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for relay in self._relays:     # the last lines (a stack dump) reach the output first
            relay.join(RELAY_DRAIN_TIMEOUT)
        if owns_sigterm:
            signal.signal(signal.SIGTERM, self._sigterm_before)
            self._sigterm_before = None
        return {spec.name: process.returncode for spec, process in self.processes}

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


def parse_overrides(items):
    """['sim.world.image_size:=160', ...] -> {'sim': {'world.image_size': '160'}}."""
    overrides = {}
    for item in items:
        name, sep, value = item.partition(':=')
        node, dot, parameter = name.partition('.')
        if not sep or not dot or not parameter:
            raise ValueError(f"--param {item!r}: expected NODE.PARAMETER:=VALUE, e.g. sim.world.image_size:=160")
        overrides.setdefault(node, {})[parameter] = value
    return overrides


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--config', default=None, metavar='FILE',
                        help='a ROS 2 parameter file for the graph (default: push_bringup\'s config/graph.yaml)')
    parser.add_argument('--param', action='append', default=[], metavar='NODE.NAME:=VALUE',
                        help='override a node parameter (repeatable; wins over --config)')
    args = parser.parse_args(argv)
    try:
        overrides = parse_overrides(args.param)
    except ValueError as error:
        parser.error(str(error))
    try:
        nodes = graph_nodes(overrides.get('sim'), overrides.get('planner'), overrides.get('ppe'),
                            overrides.get('perception'), config=args.config)
    except ValueError as error:
        parser.error(f'--config: {error}')
    unknown = set(overrides) - {n.name for n in nodes}
    if unknown:
        parser.error(f'--param: unknown node(s) {sorted(unknown)}; nodes are {[n.name for n in nodes]}')
    with stop_on_signals(restore=False) as stop:   # main ends with it
        launcher = Launcher(nodes).start()
        failed = None
        try:
            while not stop.is_set():
                failed = launcher.failed()
                if failed:
                    print(f'[launcher] node {failed[0].name} exited with code {failed[1]}; stopping the graph',
                          file=sys.stderr)
                    break
                stop.wait(0.2)
        finally:
            codes = launcher.stop()
    print('[launcher] stopped: ' + ', '.join(f'{name} -> {code}' for name, code in codes.items()))
    return 0 if failed is None and all(code == 0 for code in codes.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
