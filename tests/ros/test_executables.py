"""Every node executable is found by the rules of `ros2 run`, starts, and stops on Ctrl-C."""
import os
import re
from pathlib import Path

import pytest

from push_bringup.executables import ExecutableNotFound, find_executable, package_prefix
from ros_helpers import NodeProcess

NODES = [('push_sim', 'sim'), ('push_perception', 'perception'), ('push_planner', 'planner'),
         ('push_planner', 'ppe')]


@pytest.mark.parametrize('package,executable', NODES)
def test_found_as_ros2_run_finds_it(package, executable):
    prefix = package_prefix(package)
    assert (prefix / 'share/ament_index/resource_index/packages' / package).is_file()
    assert (prefix / 'share' / package / 'package.xml').is_file()
    path = find_executable(package, executable)
    assert path.parent == prefix / 'lib' / package
    assert os.access(path, os.X_OK)


def test_unknown_package_and_executable_are_named_in_the_error():
    with pytest.raises(ExecutableNotFound, match="Package 'no_such_pkg' not found"):
        find_executable('no_such_pkg', 'x')
    with pytest.raises(ExecutableNotFound, match="No executable 'nope' in package 'push_sim'"):
        find_executable('push_sim', 'nope')


@pytest.mark.parametrize('package,executable', NODES)
def test_starts_and_exits_0_on_sigint(tmp_path, package, executable):
    node = NodeProcess(package, executable, log_dir=tmp_path)
    node.wait_until_up()
    assert node.interrupt() == 0, node.log()


def test_a_node_that_never_comes_up_is_stopped_by_the_failed_wait(tmp_path):
    from ros_helpers import Endpoints
    node = NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=tmp_path)
    with pytest.raises(AssertionError, match='not up in 3'):
        node.wait_until_up(timeout=3, endpoints=Endpoints('sim', publishers=['/no_such_topic']))
    assert node.process.poll() is not None, 'the node was left running in the tests\' domain'


def test_sigusr1_prints_every_threads_stack_and_the_node_runs_on(tmp_path):
    """What the launcher sends a node that has not stopped in time, before it escalates."""
    import signal
    node = NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=tmp_path)
    node.wait_until_up()
    node.process.send_signal(signal.SIGUSR1)
    assert node.interrupt() == 0, node.log()     # it ran on, and stops as usual
    log = node.log()
    # faulthandler heads the thread that took the signal 'Current thread 0x...', or each
    # thread 'Thread 0x...' when a DDS thread took it.
    assert re.search(r'(Current thread|Thread) 0x[0-9a-f]+ \(most recent call first\):', log), log
    assert ', line ' in log and ' in run_node' in log, log


def ignoring_sigint():
    """What `nohup cmd &` or a script's background job hands a child: SIGINT ignored."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize('stop_signal', ['SIGINT', 'SIGTERM'])
def test_a_node_started_with_sigint_ignored_still_stops_on_sigint_and_sigterm(tmp_path, stop_signal):
    """The stop signals reach push_common.node_main's handlers whatever the node inherited.
    (The hang this guards against was a race, about one graph in four with every node
    busy; a single idle node like this one stopped then too: this test checks the
    behaviour, the stress run in the commit message measured the race.)"""
    import signal
    import subprocess
    node = NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=tmp_path, preexec_fn=ignoring_sigint)
    node.wait_until_up()
    with open(f'/proc/{node.process.pid}/status') as status:
        ignored = int(next(line for line in status if line.startswith('SigIgn:')).split()[1], 16)
    assert not ignored & (1 << (signal.SIGINT - 1)), 'the node must handle SIGINT itself'
    node.process.send_signal(getattr(signal, stop_signal))
    try:
        assert node.process.wait(10) == 0, node.log()
    except subprocess.TimeoutExpired:
        pytest.fail(f'still running 10 s after {stop_signal}:\n{node.log()}')
    finally:
        node.close()


def test_a_bare_node_remap_renames_only_the_planner_node(tmp_path):
    """`ros2 run push_planner planner --ros-args -r __node:=planner` (a bare remap renames
    every node of a process): one /planner, and its push client keeps its own name."""
    import rclpy
    from ros_helpers import spin_until
    node = NodeProcess('push_planner', 'planner', args=['--ros-args', '-r', '__node:=planner'], log_dir=tmp_path)
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = rclpy.create_node('remap_probe', context=context)
    try:
        def names():
            return [name for name, _ in probe.get_node_names_and_namespaces()]
        assert spin_until(probe, lambda: 'planner_push_client' in names() and 'planner' in names(), 60), \
            (names(), node.log())
        assert names().count('planner') == 1, names()
        assert 'Publisher already registered' not in node.log(), node.log()
    finally:
        probe.destroy_node()
        rclpy.shutdown(context=context)
        assert node.interrupt() == 0, node.log()


@pytest.mark.parametrize('executable,argument,message', [
    (('push_planner', 'planner'), 'planner.push_length:=0.5', 'planner.push_length'),
    (('push_planner', 'planner'), 'planner.proposal:=random', "planner.proposal: 'random', expected one of ['cap', 'uniform']"),
    (('push_planner', 'planner'), 'planner.sample_rounds:=1.5', 'planner.sample_rounds'),
    (('push_perception', 'perception'), 'segmentation.min_saturation:=300', 'min_saturation must be in [0, 255]'),
    (('push_sim', 'sim'), 'world.table_friction:=5.0', 'world.table_friction out of range Min: 0.01, Max: 2.0'),
    (('push_sim', 'sim'), 'world.image_size:=10', 'world.image_size'),
    (('push_planner', 'ppe'), 'torch_threads:=0', 'torch_threads: '),
])
def test_a_node_refuses_a_bad_tuned_constant_at_start_naming_it(tmp_path, executable, argument, message):
    node = NodeProcess(*executable, args=['--ros-args', '-p', argument], log_dir=tmp_path)
    try:
        assert node.process.wait(60) == 2, node.log()
    finally:
        node.close()
    assert '[ERROR] bad parameter: ' in node.log() and message in node.log(), node.log()
    assert 'Traceback' not in node.log(), node.log()
