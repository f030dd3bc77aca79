"""A small rclpy client of the sim node for tests: reset, push, latest image and pose."""
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from push_msgs.action import ExecutePush
from push_msgs.msg import ExecutedPush, Push
from push_msgs.srv import ResetScene
from push_bringup.commander import REPLY_LOST_AFTER
from ros_helpers import spin_until

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class SimClient:

    def __init__(self, name='sim_test_client'):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.images, self.poses, self.executed, self.infos = [], [], [], []
        self.node.create_subscription(Image, '/camera/image_raw', self.images.append, 10)
        self.node.create_subscription(PoseStamped, '/sim/object_pose', self.poses.append, 10)
        self.node.create_subscription(ExecutedPush, '/push/executed', self.executed.append, 10)
        self.node.create_subscription(CameraInfo, '/camera/camera_info', self.infos.append, LATCHED)
        self.reset_client = self.node.create_client(ResetScene, '/sim/reset')
        self.push_client = ActionClient(self.node, ExecutePush, '/execute_push')

    def wait_ready(self, timeout=30):
        return spin_until(self.node, lambda: self.reset_client.service_is_ready()
                          and self.push_client.server_is_ready(), timeout)

    def call(self, future, timeout=20):
        assert spin_until(self.node, future.done, timeout), 'no answer in time'
        return future.result()

    def reset(self, **fields):
        """/sim/reset; a reply lost at start-up (see push_bringup.commander) is asked for
        again by a second reset, as PushCommander does."""
        for _ in range(10):
            future = self.reset_client.call_async(ResetScene.Request(**fields))
            if spin_until(self.node, future.done, REPLY_LOST_AFTER):
                return future.result()
            self.reset_client.remove_pending_request(future)
        raise AssertionError(f'/sim/reset: no reply to 10 requests of {REPLY_LOST_AFTER} s each')

    def push(self, start, end, speed=0.0):
        goal = ExecutePush.Goal(push=Push())
        goal.push.start.x, goal.push.start.y = start
        goal.push.end.x, goal.push.end.y = end
        goal.push.speed = speed
        handle = self.call(self.push_client.send_goal_async(goal))
        assert handle.accepted
        return self.call(handle.get_result_async()).result

    def close(self):
        self.push_client.destroy()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
