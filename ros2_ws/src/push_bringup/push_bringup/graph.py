"""The node graph of the pushing system: which nodes, with which parameters.

One definition read by both ways of bringing the graph up: the launch file
(launch/push_graph.launch.py, full ROS 2 installs) and `push_bringup.launcher` (the wheel
install, which has no `launch`). Keep them in step by changing only this.
"""
from dataclasses import dataclass, field


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str
    parameters: dict = field(default_factory=dict)


def graph_nodes(sim_parameters=None, planner_parameters=None, ppe_parameters=None, perception_parameters=None):
    """The four nodes of the graph; each argument adds or overrides that node's parameters."""
    return [
        NodeSpec('push_sim', 'sim', 'sim', {'publish_rate': 2.0, **(sim_parameters or {})}),
        NodeSpec('push_perception', 'perception', 'perception', dict(perception_parameters or {})),
        NodeSpec('push_planner', 'ppe', 'ppe', dict(ppe_parameters or {})),
        NodeSpec('push_planner', 'planner', 'planner', dict(planner_parameters or {})),
    ]
