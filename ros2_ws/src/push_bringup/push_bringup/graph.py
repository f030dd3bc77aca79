"""The node graph of the pushing system: which nodes, with which parameters.

One definition read by both ways of bringing the graph up: the launch file
(launch/push_graph.launch.py, full ROS 2 installs) and `push_bringup.launcher` (the wheel
install, which has no `launch`). Keep them in step by changing only this. The
parameters come from one parameter file, config/graph.yaml (or a user's, `config=`),
then from the caller's overrides.
"""
from dataclasses import dataclass, field
from pathlib import Path

from push_common.dataclass_parameters import load_parameter_file

NODE_NAMES = ('sim', 'perception', 'ppe', 'planner')


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    parameters: dict = field(default_factory=dict)
    #: variables added to this node's process environment (launch_ros Node's additional_env)
    env: dict = field(default_factory=dict)


def default_config_path() -> Path:
    """The installed config/graph.yaml of push_bringup."""
    from push_bringup.executables import package_prefix
    return package_prefix('push_bringup') / 'share' / 'push_bringup' / 'config' / 'graph.yaml'


def load_graph_config(path=None) -> dict:
    """{node name: {parameter: value}} from a ROS 2 parameter file of the graph
    (default: the shipped config/graph.yaml); ValueError naming what is wrong."""
    return load_parameter_file(path or default_config_path(), NODE_NAMES)


def graph_configuration(nodes) -> dict:
    """What a result file records of the graph it ran on: each node's parameters as
    started, and the planner's, the world's and perception's full configurations they
    make (push_learning.run_configuration, the same record as the in-process runs')."""
    from push_learning.run_configuration import RunConfiguration
    parameters = {spec.name: dict(spec.parameters) for spec in nodes}
    return {'parameters': parameters, **RunConfiguration.from_parameters(parameters).record()}


def graph_nodes(sim_parameters=None, planner_parameters=None, ppe_parameters=None, perception_parameters=None,
                config=None):
    """The four nodes of the graph, with the parameters of the configuration file
    `config` (default: the shipped one); each *_parameters argument adds or overrides."""
    from_file = load_graph_config(config)
    overrides = dict(sim=sim_parameters, perception=perception_parameters, ppe=ppe_parameters,
                     planner=planner_parameters)

    def parameters(name):
        return {**from_file.get(name, {}), **(overrides[name] or {})}
    return [
        NodeSpec('push_sim', 'sim', 'sim', parameters('sim')),
        NodeSpec('push_perception', 'perception', 'perception', parameters('perception')),
        NodeSpec('push_planner', 'ppe', 'ppe', parameters('ppe')),
        NodeSpec('push_planner', 'planner', 'planner', parameters('planner')),
    ]
