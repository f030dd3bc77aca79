"""Launch the pushing graph on a full ROS 2 install:

    ros2 launch push_bringup push_graph.launch.py [config:=FILE]

The nodes come from push_bringup.graph, their parameters from a ROS 2 parameter file
(default: push_bringup's config/graph.yaml); the wheel install's launcher
(python -m push_bringup.launcher [--config FILE]) reads the same. Each node takes the
graph's Fast DDS profile itself where it applies (push_common.dds_profile).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from push_bringup.graph import graph_nodes
from push_bringup.launcher import node_name_remap


def nodes(context):
    # The node is named by a remap scoped to it, not `name=` (which renames every node
    # of the process: see push_bringup.launcher.node_name_remap).
    config = LaunchConfiguration('config').perform(context) or None
    return [Node(package=spec.package, executable=spec.executable, ros_arguments=['-r', node_name_remap(spec)],
                 parameters=[spec.parameters], additional_env=spec.env, output='screen', emulate_tty=True)
            for spec in graph_nodes(config=config)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('config', default_value='',
                              description="ROS 2 parameter file of the graph (empty: push_bringup's config/graph.yaml)"),
        OpaqueFunction(function=nodes),
    ])
