"""The Fast DDS profile the graph's processes run with on one machine.

`with_graph_profile(env)` points FASTRTPS_DEFAULT_PROFILES_FILE at push_bringup's
config/fastdds_localhost.xml (why: that file's comment) when the processes keep to this
machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), run on Fast DDS (RMW_IMPLEMENTATION
unset or rmw_fastrtps_cpp), and no profile file is chosen already: a user's own file
always wins, and a graph spread over machines keeps Fast DDS's builtin transports.
"""
from pathlib import Path

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile_path() -> Path:
    """The installed config/fastdds_localhost.xml of push_bringup."""
    from push_bringup.executables import package_prefix
    return package_prefix('push_bringup') / 'share' / 'push_bringup' / 'config' / 'fastdds_localhost.xml'


def with_graph_profile(env: dict) -> dict:
    """`env` (a copy) with the graph's Fast DDS profile, where it applies (see above)."""
    env = dict(env)
    applies = (env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST'
               and env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') in ('', 'rmw_fastrtps_cpp')
               and not any(env.get(name) for name in PROFILE_VARIABLES))
    if applies:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile_path())
    return env
