"""The Fast DDS profile every node of the graph runs with on one machine.

`graph_profile_variables(env)` points FASTRTPS_DEFAULT_PROFILES_FILE at push_common's
config/fastdds_localhost.xml (why: that file's comment) when the process keeps to this
machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), runs on Fast DDS (RMW_IMPLEMENTATION
unset or rmw_fastrtps_cpp), and no profile file is chosen already: a user's own file
always wins, and a graph spread over machines keeps Fast DDS's builtin transports.

Each node applies it to itself before rclpy.init (push_common.node_main.run_node), so
it holds however the node is started: the launcher, `ros2 launch`, `ros2 run`, a test.
What it protects is the writer's segment, so the processes that only read (a recorder,
`ros2 topic echo`) do not need it. A recording process takes `recorder_profile_variables`
instead: no shared memory at all (why: config/fastdds_localhost_udp.xml).
"""
import os
from pathlib import Path

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile_path(name: str = 'fastdds_localhost.xml') -> Path:
    """The installed config/`name` of push_common (by default the graph's profile)."""
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('push_common')) / 'config' / name


#: The profile of a process that only reads the graph: UDP on loopback, no shared memory.
READER_PROFILE = 'fastdds_localhost_udp.xml'


def graph_profile_variables(env) -> dict:
    """The variables to add to `env` for the graph's Fast DDS profile: none where it does
    not apply (see above)."""
    applies = (env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST'
               and env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') in ('', 'rmw_fastrtps_cpp')
               and not any(env.get(name) for name in PROFILE_VARIABLES))
    return {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())} if applies else {}


def recorder_profile_variables(env) -> dict:
    """The variables to add to `env` for a recording process, where the graph's profile
    would apply (see above): config/fastdds_localhost_udp.xml, and the discovery range
    SYSTEM_DEFAULT, since on LOCALHOST rmw_fastrtps adds shared memory to any profile;
    the file keeps discovery and data on 127.0.0.1."""
    if not graph_profile_variables(env):
        return {}
    return {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
            'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path(READER_PROFILE))}


def apply_recorder_profile() -> dict:
    """recorder_profile_variables in this process's environment, before its first DDS
    participant; returns what it set."""
    variables = recorder_profile_variables(os.environ)
    os.environ.update(variables)
    return variables


def apply_graph_profile() -> dict:
    """Set the graph's profile in this process's environment where it applies, before
    its first DDS participant (Fast DDS reads the file when it makes that one); returns
    what it set."""
    variables = graph_profile_variables(os.environ)
    os.environ.update(variables)
    return variables
