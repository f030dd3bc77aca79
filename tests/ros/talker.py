"""A separate process that publishes a String every 50 ms on /dds_locality.

It runs as the nodes do (push_common.node_main.run_node, see relay_types.py), so it
takes the graph's Fast DDS profile unless a profile file is set: the test sets one for
Fast DDS's builtin transports."""
from rclpy.node import Node
from std_msgs.msg import String

from push_common.node_main import run_node


class Talker(Node):
    def __init__(self):
        super().__init__('dds_locality_talker')
        publisher = self.create_publisher(String, '/dds_locality', 10)
        self.create_timer(0.05, lambda: publisher.publish(String(data='hello')))


if __name__ == '__main__':
    run_node(Talker)
