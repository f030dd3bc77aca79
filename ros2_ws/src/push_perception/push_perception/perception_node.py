"""Perception node: object observations and contact features from camera images."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rcl_interfaces.msg import ParameterDescriptor


class PerceptionNode(Node):

    def __init__(self):
        super().__init__('perception')
        self.declare_parameter(
            'plane_height', 0.02,
            ParameterDescriptor(description='[m] height of the object top face the mask is projected to'))
        self.get_logger().info('perception node up')


def main(args=None):
    rclpy.init(args=args)
    node = PerceptionNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
