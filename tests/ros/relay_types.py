"""A separate process that echoes every push_msgs type: /roundtrip/in/X -> /roundtrip/out/X."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

from interface_types import push_msgs_types, type_name


def topic_suffix(msg_type):
    return type_name(msg_type).replace('/', '_')


def main():
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    rclpy.init()
    node = rclpy.create_node('type_relay')
    publishers = {}
    for msg_type in push_msgs_types():
        suffix = topic_suffix(msg_type)
        publishers[suffix] = node.create_publisher(msg_type, f'/roundtrip/out/{suffix}', qos)
        node.create_subscription(
            msg_type, f'/roundtrip/in/{suffix}',
            lambda msg, s=suffix: publishers[s].publish(msg), qos)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
