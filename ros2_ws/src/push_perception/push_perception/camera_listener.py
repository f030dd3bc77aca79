"""The camera model of a running graph: CameraInfo + /camera/pose -> CameraModel (rclpy).

The wheel install has no tf2, so the camera's pose in `table` comes on /camera/pose
(transient local) next to /camera/camera_info. Perception, PPE and planner all need the
model; this is the one subscriber pair that builds it.
"""
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo

from push_common.qos import LATCHED
from push_perception.messages import camera_from_messages



class CameraListener:
    """Calls `on_camera(CameraModel)` whenever camera info or pose arrives changed.

    The sim re-sends both with every reset and with its stream (a late joiner may otherwise
    wait seconds for the latched copy); an unchanged repeat is ignored, so the nodes do
    not rebuild their planners and perceivers on each one.
    """

    def __init__(self, node, on_camera, callback_group=None):
        self.node = node
        self.on_camera = on_camera
        self.info = self.pose = None
        node.create_subscription(CameraInfo, '/camera/camera_info', self._on_info, LATCHED,
                                 callback_group=callback_group)
        node.create_subscription(PoseStamped, '/camera/pose', self._on_pose, LATCHED,
                                 callback_group=callback_group)

    def _on_info(self, msg):
        if msg != self.info:
            self.info = msg
            self._rebuild()

    def _on_pose(self, msg):
        if msg != self.pose:
            self.pose = msg
            self._rebuild()

    def _rebuild(self):
        if self.info is None or self.pose is None:
            return
        try:
            camera = camera_from_messages(self.info, self.pose)
        except ValueError as error:
            self.node.get_logger().error(f'unusable camera info: {error}')
            return
        self.on_camera(camera)
