"""A robot driver that is not PyBullet: the driver contract (docs/contracts.md) served by
a polygon that moves kinematically, drawn by an ideal overhead camera.

A push translates the object along the push by the pusher's travel after first contact
and turns it by that travel times the contact's lever arm about the centroid (a crude
quasi-static rule: enough for the planner, perception and the PPE to close the loop on
a world they were not trained in). It serves /execute_push, publishes the camera model,
/camera/image_raw after each scene change (and its last frame again to each new
subscriber), /push/episode (one episode, started at
start-up: a driver without a reset service starts episodes its own way) and
/push/executed. Run as a process: python kinematic_driver.py
"""
import math

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from push_common.node_main import run_node
from push_common.workspace import MAX_PUSH_LENGTH, OBJECT_THICKNESS, PUSHER_RADIUS
from push_msgs.action import ExecutePush
from push_msgs.msg import Episode, ExecutedPush
from push_perception.camera import overhead_camera
from push_perception.contacts import contact_features
from push_perception.crops import polygon_mask

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
STREAM = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
EVENTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
TABLE_RGB, OBJECT_RGB = (200, 200, 200), (235, 110, 25)
# An L-shaped object (m, about its centroid) at a start pose on the table.
SHAPE = np.array([[-0.04, -0.03], [0.04, -0.03], [0.04, -0.005], [-0.015, -0.005], [-0.015, 0.03], [-0.04, 0.03]])
START = np.array([-0.05, 0.02])
TURN_PER_METRE = 25.0        # rad of turn per metre of travel per metre of lever arm (crude)


def centroid(polygon):
    x, y = polygon[:, 0], polygon[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2.0
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)


class KinematicDriver(Node):

    def __init__(self):
        super().__init__('kinematic_driver')
        self.camera = overhead_camera(184, view_width_m=0.7, camera_z=10.0)
        shape = SHAPE - centroid(SHAPE)
        self.polygon = shape + START
        self.stamp_ns = 1_000_000_000     # the driver's clock: 1 s, then 0.5 s per push
        self.episode = 1
        # The last frame goes again to each new subscriber (a volatile topic: a node that
        # starts after it was sent would otherwise wait for the next push).
        self.last_image = None
        self.image_pub = self.create_publisher(Image, '/camera/image_raw', STREAM, event_callbacks=PublisherEventCallbacks(
            matched=lambda status: status.current_count_change > 0 and self.resend_image()))
        self.info_pub = self.create_publisher(CameraInfo, '/camera/camera_info', LATCHED)
        self.pose_pub = self.create_publisher(PoseStamped, '/camera/pose', LATCHED)
        self.episode_pub = self.create_publisher(Episode, '/push/episode', LATCHED)
        self.executed_pub = self.create_publisher(ExecutedPush, '/push/executed', EVENTS)
        self.server = ActionServer(self, ExecutePush, '/execute_push', execute_callback=self.on_push,
                                   result_timeout=10)
        self.publish_camera_model()
        episode = Episode(id=self.episode, shape='kinematic L', active=True)
        episode.header.stamp, episode.header.frame_id = self.stamp(), 'table'
        self.episode_pub.publish(episode)
        self.last_image_stamp = self.publish_image()
        self.get_logger().info('kinematic driver up')

    def stamp(self):
        from builtin_interfaces.msg import Time
        return Time(sec=self.stamp_ns // 1_000_000_000, nanosec=self.stamp_ns % 1_000_000_000)

    def publish_camera_model(self):
        info = CameraInfo(width=self.camera.width, height=self.camera.height, distortion_model='plumb_bob')
        info.header.frame_id = 'camera'
        info.k = self.camera.K.reshape(-1).tolist()
        info.p = np.hstack([self.camera.K, np.zeros((3, 1))]).reshape(-1).tolist()
        info.d = [0.0] * 5
        self.info_pub.publish(info)
        pose = PoseStamped()
        pose.header.frame_id = 'table'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in self.camera.position)
        q = self.camera.quaternion_xyzw
        pose.pose.orientation.x, pose.pose.orientation.y, pose.pose.orientation.z, pose.pose.orientation.w = (
            float(v) for v in q)
        self.pose_pub.publish(pose)

    def publish_image(self):
        rgb = np.empty((self.camera.height, self.camera.width, 3), np.uint8)
        rgb[:] = TABLE_RGB
        rgb[polygon_mask(self.polygon, self.camera, OBJECT_THICKNESS)] = OBJECT_RGB
        msg = Image(height=rgb.shape[0], width=rgb.shape[1], encoding='rgb8', step=rgb.shape[1] * 3,
                    data=rgb.tobytes())
        msg.header.stamp, msg.header.frame_id = self.stamp(), 'camera'
        self.last_image = msg
        self.image_pub.publish(msg)
        return msg.header.stamp

    def resend_image(self):
        if self.last_image is not None:
            self.image_pub.publish(self.last_image)

    def move(self, start, end, contact):
        """Apply a push (and its contact_features) to the polygon; returns whether the
        pusher touched it."""
        if not contact.in_contact[0]:
            return False
        length = float(np.linalg.norm(end - start))
        travel = max(length - float(contact.travel_before_contact[0]), 0.0)
        direction = (end - start) / length
        centre = centroid(self.polygon)
        lever = contact.point[0] - centre
        turn = TURN_PER_METRE * travel * float(lever[0] * direction[1] - lever[1] * direction[0])
        c, s = math.cos(turn), math.sin(turn)
        self.polygon = (self.polygon - centre) @ np.array([[c, -s], [s, c]]).T + centre + direction * travel
        return True

    def on_push(self, goal_handle):
        push = goal_handle.request.push
        start, end = np.array([push.start.x, push.start.y]), np.array([push.end.x, push.end.y])
        result = ExecutePush.Result()
        length = float(np.linalg.norm(end - start))
        problem = None
        if not np.all(np.isfinite([*start, *end])) or length <= 1e-4:
            problem = 'start, end: a push needs two distinct finite points'
        elif length > MAX_PUSH_LENGTH:
            problem = f'length {length:.3f} m exceeds the allowed range (at most {MAX_PUSH_LENGTH} m)'
        else:
            contact = contact_features(self.polygon, start[None], end[None], PUSHER_RADIUS)
            if contact.overlapping_start[0]:
                problem = 'start: the pusher overlaps the object'
        if problem:
            goal_handle.abort()
            result.message = problem
            return result
        before = self.last_image_stamp
        touched = self.move(start, end, contact)
        self.stamp_ns += 500_000_000
        self.last_image_stamp = self.publish_image()
        executed = ExecutedPush(before_stamp=before, episode=self.episode, touched=touched, fell_off=False)
        executed.header.stamp, executed.header.frame_id = self.last_image_stamp, 'table'
        executed.push = push
        self.executed_pub.publish(executed)
        goal_handle.succeed()
        result.success, result.executed, result.touched = True, push, touched
        result.settled_stamp = self.last_image_stamp
        return result

    def destroy_node(self):
        self.server.destroy()
        super().destroy_node()


def main():
    run_node(KinematicDriver)


if __name__ == '__main__':
    main()
