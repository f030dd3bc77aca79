"""Launch the pushing graph on a full ROS 2 install: ros2 launch push_bringup push_graph.launch.py

The nodes and their parameters come from push_bringup.graph, which the wheel install's
launcher (python -m push_bringup.launcher) reads too.
"""
from launch import LaunchDescription
from launch_ros.actions import Node

from push_bringup.graph import graph_nodes


def generate_launch_description():
    return LaunchDescription([
        Node(package=spec.package, executable=spec.executable, name=spec.name,
             parameters=[spec.parameters], output='screen', emulate_tty=True)
        for spec in graph_nodes()
    ])
