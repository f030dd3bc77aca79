"""The Fast DDS profile every node of the graph runs with on one machine.

`graph_profile_variables(env)` points FASTRTPS_DEFAULT_PROFILES_FILE at push_common's
config/fastdds_localhost.xml (why: that file's comment) when the process keeps to this
machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), runs on Fast DDS (RMW_IMPLEMENTATION
unset or rmw_fastrtps_cpp), and no profile file is chosen already: a user's own file
always wins, and a graph spread over machines keeps Fast DDS's builtin transports.

Each node applies it to itself before rclpy.init (push_common.node_main.run_node), so
it holds however the node is started: the launcher, `ros2 launch`, `ros2 run`, a test.
What it protects is the writer's segment, so the processes that only read (a recorder,
`ros2 topic echo`) do not need it.
"""
import os
from pathlib import Path

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile_path() -> Path:
    """The installed config/fastdds_localhost.xml of push_common."""
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('push_common')) / 'config' / 'fastdds_localhost.xml'


def graph_profile_variables(env) -> dict:
    """The variables to add to `env` for the graph's Fast DDS profile: none where it does
    not apply (see above)."""
    applies = (env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST'
               and env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') in ('', 'rmw_fastrtps_cpp')
               and not any(env.get(name) for name in PROFILE_VARIABLES))
    return {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())} if applies else {}


def apply_graph_profile() -> dict:
    """Set the graph's profile in this process's environment where it applies, before
    its first DDS participant (Fast DDS reads the file when it makes that one); returns
    what it set."""
    variables = graph_profile_variables(os.environ)
    os.environ.update(variables)
    return variables
