"""Sim node: the PyBullet pushing world behind ROS 2 topics, an action and a service."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rcl_interfaces.msg import ParameterDescriptor


class SimNode(Node):

    def __init__(self):
        super().__init__('sim')
        self.declare_parameter(
            'image_size', 128,
            ParameterDescriptor(description='[px] width and height of the overhead camera image'))
        self.get_logger().info('sim node up')


def main(args=None):
    rclpy.init(args=args)
    node = SimNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
