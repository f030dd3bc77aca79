"""The Fast DDS profile the graph's processes run with on one machine.

`graph_profile_variables(env)` points FASTRTPS_DEFAULT_PROFILES_FILE at push_bringup's
config/fastdds_localhost.xml (why: that file's comment) when the processes keep to this
machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), run on Fast DDS (RMW_IMPLEMENTATION
unset or rmw_fastrtps_cpp), and no profile file is chosen already: a user's own file
always wins, and a graph spread over machines keeps Fast DDS's builtin transports.
"""
from pathlib import Path

PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile_path() -> Path:
    """The installed config/fastdds_localhost.xml of push_bringup (beside graph.yaml)."""
    from push_bringup.graph import default_config_path
    return default_config_path().with_name('fastdds_localhost.xml')


def graph_profile_variables(env) -> dict:
    """The variables to add to `env` for the graph's Fast DDS profile: none where it does
    not apply (see above). The launcher and the launch file both take them from here."""
    applies = (env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST'
               and env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') in ('', 'rmw_fastrtps_cpp')
               and not any(env.get(name) for name in PROFILE_VARIABLES))
    return {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile_path())} if applies else {}


def with_graph_profile(env) -> dict:
    """A copy of `env` with the graph's Fast DDS profile, where it applies."""
    return {**env, **graph_profile_variables(env)}
