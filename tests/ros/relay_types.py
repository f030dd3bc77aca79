"""A separate process that echoes every push_msgs type: /roundtrip/in/X -> /roundtrip/out/X.

It runs as the nodes do (push_common.node_main.run_node): rclpy's own SIGINT handling
can leave a process started with SIGINT ignored (a background job's, as in a CI runner
or a script's loop) in rcl_wait after SIGINT; that ended a full-suite run here once."""
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

from interface_types import push_msgs_types, type_name
from push_common.node_main import run_node


def topic_suffix(msg_type):
    return type_name(msg_type).replace('/', '_')


class TypeRelay(Node):
    def __init__(self):
        super().__init__('type_relay')
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for msg_type in push_msgs_types():
            suffix = topic_suffix(msg_type)
            publisher = self.create_publisher(msg_type, f'/roundtrip/out/{suffix}', qos)
            self.create_subscription(msg_type, f'/roundtrip/in/{suffix}', publisher.publish, qos)


if __name__ == '__main__':
    run_node(TypeRelay)
