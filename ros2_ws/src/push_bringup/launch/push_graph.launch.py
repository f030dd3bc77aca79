"""Launch the pushing graph on a full ROS 2 install: ros2 launch push_bringup push_graph.launch.py

The nodes and their parameters come from push_bringup.graph, which the wheel install's
launcher (python -m push_bringup.launcher) reads too.
"""
from launch import LaunchDescription
from launch_ros.actions import Node

from push_bringup.graph import graph_nodes
from push_bringup.launcher import node_name_remap


def generate_launch_description():
    # The node is named by a remap scoped to it, not `name=` (which renames every node
    # of the process: see push_bringup.launcher.node_name_remap).
    return LaunchDescription([
        Node(package=spec.package, executable=spec.executable, ros_arguments=['-r', node_name_remap(spec)],
             parameters=[spec.parameters], output='screen', emulate_tty=True)
        for spec in graph_nodes()
    ])
