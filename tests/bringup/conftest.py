"""Fixtures for the recording, replay and ros2-command tests.

One sim node (`push_sim sim`, 10 Hz images) serves the session; three recorders run
beside each other while a reset and a push happen: one stopped with SIGTERM (a
finalised bag), one recording in its own process (`--no-supervisor`) killed with
SIGKILL (a file without summary), and one whose supervisor is killed with SIGKILL (its
recording process finalises the bag and leaves).
"""
import os
import signal
import sys
import time
from pathlib import Path

import pytest

# The helpers of the ROS tests (NodeProcess, spin_until, SimClient) serve these tests too.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))

from ros_helpers import NodeProcess, flushed_messages, python_process, spin_until, subscribed  # noqa: E402
from push_bringup import recorder as recorder_module  # noqa: E402
from push_bringup.recorder_supervisor import child_pids  # noqa: E402

SIM_PARAMS = {'world.image_size': 64, 'publish_rate': 10.0}
# What the sim publishes (the recordings' tests read each back).
SIM_TOPICS = ['/camera/image_raw', '/camera/camera_info', '/camera/pose', '/sim/object_pose', '/sim/pcom',
              '/push/episode', '/push/executed']


def ros2(*args, log_dir):
    """The project's `ros2` command (the installed console script) as a process."""
    return NodeProcess('push_bringup', 'ros2', args=[str(a) for a in args], log_dir=log_dir)


@pytest.fixture(scope='session')
def bringup_logs(tmp_path_factory):
    return tmp_path_factory.mktemp('bringup_logs')


@pytest.fixture(scope='session')
def sim(bringup_logs):
    node = NodeProcess('push_sim', 'sim', params=SIM_PARAMS, log_dir=bringup_logs)
    node.wait_until_up()
    yield node
    assert node.interrupt() == 0, node.log()


class Recordings:
    """The two recordings of the session and what happened while they ran."""

    def __init__(self, finalised, killed, killed_log, supervised, supervised_log, supervised_child):
        self.finalised = finalised          # bag directory, stopped with SIGTERM
        self.killed = killed                # .mcap file, recorder killed with SIGKILL
        self.killed_log = killed_log
        self.supervised = supervised        # .mcap file, its supervisor killed with SIGKILL
        self.supervised_log = supervised_log
        self.supervised_child = supervised_child    # pid of its recording process



@pytest.fixture(scope='session')
def recordings(sim, tmp_path_factory, bringup_logs):
    from sim_client import SimClient
    out = tmp_path_factory.mktemp('bags')
    finalised = ros2('bag', 'record', '-a', '-o', out / 'run', '--node-name', 'finalised_recorder',
                     log_dir=bringup_logs)
    # --flush-period is the project recorder's (rosbag2 has no such flag).
    killed = python_process(recorder_module.__file__, '/camera/image_raw', '/camera/camera_info',
                            '--flush-period', '0.3', '-o', str(out / 'killed.mcap'),
                            '--node-name', 'killed_recorder', '--no-supervisor', log_dir=bringup_logs)
    supervised = python_process(recorder_module.__file__, '/camera/image_raw', '/camera/camera_info',
                                '-o', str(out / 'supervised.mcap'), '--node-name', 'supervised_recorder',
                                log_dir=bringup_logs)
    client = SimClient('bringup_test_client')
    try:
        # Volatile topics published before a recorder subscribed would be lost: start once
        # the graph shows the recorders subscribed to what the tests read back.
        for name, topics in (('finalised_recorder', SIM_TOPICS), ('killed_recorder', SIM_TOPICS[:2]),
                             ('supervised_recorder', SIM_TOPICS[:2])):
            assert spin_until(client.node, subscribed(client.node, topics, name), 30), finalised.log() + killed.log()
        assert client.wait_ready(), sim.log()
        assert client.reset(shape='object3', x=0.0, y=0.0, yaw=0.0).success
        assert client.push((-0.08, 0.0), (-0.005, 0.0)).success
        # Twenty more frames of the 10 Hz stream, and the killed recorder's flushes hold
        # at least ten images, before the recorders stop.
        seen = len(client.images)
        assert spin_until(client.node, lambda: len(client.images) >= seen + 20, 30), sim.log()
        assert spin_until(client.node, lambda: flushed_messages(out / 'killed.mcap', '/camera/image_raw') >= 10, 30), killed.log()
    finally:
        client.close()
    killed.process.send_signal(signal.SIGKILL)
    killed.process.wait(10)
    [supervised_child] = child_pids(supervised.process.pid)
    supervised.process.send_signal(signal.SIGKILL)
    supervised.process.wait(10)
    finalised.process.send_signal(signal.SIGTERM)
    assert finalised.process.wait(20) == 0, finalised.log()
    log, supervised_log = killed.log(), supervised.log()
    finalised.close()
    killed.close()
    supervised.close()
    return Recordings(out / 'run', out / 'killed.mcap', log, out / 'supervised.mcap', supervised_log,
                      supervised_child)


@pytest.fixture
def ros_node():
    """An rclpy node of the test process in a context of its own."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'bringup_test_{os.getpid()}_{time.monotonic_ns()}', context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)
