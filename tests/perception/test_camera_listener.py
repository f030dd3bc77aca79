"""CameraListener: one camera model per change of camera info or pose, not per message.

The sim re-sends both with every reset and stream tick, so that a late joiner that
missed the latched copy gets them at once; each node's listener must not rebuild its
planner or perceiver (and perception must not drop its track) on an unchanged repeat.
"""
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo

from push_perception.camera_listener import CameraListener


class RecordingNode:
    """Just enough of rclpy.Node for the listener: its subscriptions, by topic."""

    def __init__(self):
        self.callbacks = {}

    def create_subscription(self, msg_type, topic, callback, qos, callback_group=None):
        self.callbacks[topic] = callback


def camera_info(focal=200.0):
    info = CameraInfo(width=184, height=184, distortion_model='plumb_bob')
    info.k = [focal, 0.0, 92.0, 0.0, focal, 92.0, 0.0, 0.0, 1.0]
    return info


def camera_pose(height=0.8):
    pose = PoseStamped()
    pose.header.frame_id = 'table'
    pose.pose.position.z = height
    pose.pose.orientation.x, pose.pose.orientation.w = 1.0, 0.0   # looking straight down
    return pose


def test_an_unchanged_repeat_builds_no_second_model_and_a_change_builds_one():
    node, models = RecordingNode(), []
    CameraListener(node, models.append)
    on_info, on_pose = node.callbacks['/camera/camera_info'], node.callbacks['/camera/pose']
    on_info(camera_info())
    assert models == []                       # no pose yet: no model
    on_pose(camera_pose())
    assert len(models) == 1
    for _ in range(3):                        # what every reset and stream tick sends
        on_info(camera_info())
        on_pose(camera_pose())
    assert len(models) == 1
    on_info(camera_info(focal=210.0))         # a recalibrated camera
    assert len(models) == 2 and models[-1].K[0, 0] == 210.0
    on_pose(camera_pose(height=0.9))          # a moved one
    assert len(models) == 3
