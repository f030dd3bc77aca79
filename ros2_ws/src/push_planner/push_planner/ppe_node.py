"""PPE node: estimates the object's physical centre of mass (PCOM) from the pushes so far.

It keeps the LSTM state of the current episode, steps it once per executed push and
publishes /pcom. (The estimator itself arrives with the learning pipeline; this node
declares its interface.)
"""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rcl_interfaces.msg import ParameterDescriptor


class PpeNode(Node):

    def __init__(self):
        super().__init__('ppe')
        self.declare_parameter(
            'checkpoint', '',
            ParameterDescriptor(description='PPE checkpoint file; empty = the shipped weights'))
        self.get_logger().info('PPE node up')


def main(args=None):
    rclpy.init(args=args)
    node = PpeNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
