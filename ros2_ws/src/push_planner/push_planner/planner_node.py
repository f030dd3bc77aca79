"""Planner node: serves the push_to_pose action with the 2-stage planner."""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rcl_interfaces.msg import ParameterDescriptor


class PlannerNode(Node):

    def __init__(self):
        super().__init__('planner')
        self.declare_parameter(
            'num_samples', 50,
            ParameterDescriptor(description='default number of CAP action samples per stage-2 step'))
        self.get_logger().info('planner node up')


def main(args=None):
    rclpy.init(args=args)
    node = PlannerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
