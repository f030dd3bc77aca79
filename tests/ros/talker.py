"""A separate process that publishes a String every 50 ms on /dds_locality."""
import rclpy
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import String


def main():
    rclpy.init()
    node = rclpy.create_node('dds_locality_talker')
    publisher = node.create_publisher(String, '/dds_locality', 10)
    node.create_timer(0.05, lambda: publisher.publish(String(data='hello')))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
