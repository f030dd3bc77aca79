"""push_graph.launch.py on a full ROS 2 install: it starts the four nodes, each takes the
graph's Fast DDS profile (push_common.dds_profile: its 16 MiB shared-memory segment),
and they exit cleanly on shutdown.

The wheel install has no `launch`, so this module is skipped there (CI); it runs where
ros2/launch and launch_ros are importable (the Docker image, any full install).
"""
import os
import threading

import pytest

launch = pytest.importorskip('launch')
launch_ros = pytest.importorskip('launch_ros')

from launch.actions import EmitEvent, IncludeLaunchDescription, RegisterEventHandler  # noqa: E402
from launch.event_handlers import OnProcessExit, OnProcessStart  # noqa: E402
from launch.events import Shutdown  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402

from push_common.dds_profile import PROFILE_VARIABLES  # noqa: E402
from push_bringup.graph import default_config_path, graph_nodes  # noqa: E402
from ros_helpers import UP_WHEN, shared_memory_segments, wait_for_endpoints  # noqa: E402

LAUNCH_FILE = default_config_path().parent.parent / 'launch' / 'push_graph.launch.py'
PROFILE_SEGMENT = 16 * 1024 * 1024


def test_the_launch_file_starts_every_node_with_the_graph_profile(monkeypatch):
    for name in (*PROFILE_VARIABLES, 'RMW_IMPLEMENTATION'):
        monkeypatch.delenv(name, raising=False)
    specs = graph_nodes()
    expected = {spec.executable for spec in specs}
    started, segments, exits = {}, {}, {}

    def on_start(event, context):
        started[os.path.basename(event.action.process_details['cmd'][0])] = event.pid

    def on_exit(event, context):
        exits[os.path.basename(event.action.process_details['cmd'][0])] = event.returncode

    service = launch.LaunchService()
    service.include_launch_description(launch.LaunchDescription([
        RegisterEventHandler(OnProcessStart(on_start=on_start)),
        RegisterEventHandler(OnProcessExit(on_exit=on_exit)),
        IncludeLaunchDescription(PythonLaunchDescriptionSource(str(LAUNCH_FILE))),
    ]))
    # Shut down once the graph shows every node up (a SIGINT while Python still imports
    # ends a node with a KeyboardInterrupt traceback, not its clean Ctrl-C exit).
    up = {}

    def shut_down_once_up():
        up['all'] = all(wait_for_endpoints(UP_WHEN[f'{spec.package}/{spec.executable}'], 60) for spec in specs)
        # Each node has made its participant by then: the segments it maps.
        segments.update({executable: shared_memory_segments(pid) for executable, pid in started.items()})
        service.shutdown()

    watcher = threading.Thread(target=shut_down_once_up)
    watcher.start()
    code = service.run()
    watcher.join()
    assert up['all'], 'not every node came up within 60 s'
    assert code == 0
    assert set(started) == expected
    # Each node maps its own segment and those of the writers it reads: one large segment
    # per node between them (Fast DDS's default is 512 KiB, this test process's own).
    large = {path for mapped in segments.values() for path, size in mapped.items() if size >= PROFILE_SEGMENT}
    assert len(large) == len(expected), f'segments mapped by each node: {segments}'
    # Shutdown sends SIGINT; each node's main() exits cleanly on it.
    assert exits == {executable: 0 for executable in expected}
