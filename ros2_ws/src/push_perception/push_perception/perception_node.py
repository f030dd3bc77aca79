"""Perception node: object observations and contact features from camera images.

Subscribes
  /camera/image_raw     sensor_msgs/Image (rgb8, bgr8, rgba8 or bgra8)
  /camera/camera_info   sensor_msgs/CameraInfo (transient local)
  /camera/pose          geometry_msgs/PoseStamped, optical frame in `table` (transient local)
  /push/episode          push_msgs/Episode: a new id restarts the tracker
  /push/executed        push_msgs/ExecutedPush
Publishes
  /perception/object_mask  push_msgs/ObjectMask: a good image's mask and VCOM, at once,
                           before the tracker runs (the PPE steps on it meanwhile)
  /perception/observation  push_msgs/ObjectObservation, stamp copied from the image
  /perception/contact      push_msgs/ContactFeatures of each executed push against the
                           contour seen before it (stamp of that image)
Serves
  /perception/calibrate_outline  push_msgs/CalibrateOutline: how far the segmentation of
                           the latest image cuts into (or spills past) a known object's
                           outline at a known pose, and the segmentation.outline_offset_px
                           that undoes it, set at once if asked (the only parameter that
                           may change while the node runs; `ros2 param set` works too)

Only images, camera info and the camera pose are used: exactly what a real camera
would give. Bad input never stops the node: it is reported in the observation's status
and logged.
"""
from collections import OrderedDict

import numpy as np
from geometry_msgs.msg import Point, Point32
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from push_common.qos import EVENTS, LATCHED, STATE, STREAM
from push_common.dataclass_parameters import config_with_parameters, declare_config
from push_common.node_main import run_node
from push_msgs.msg import ContactFeatures, Episode, ExecutedPush, ObjectMask, ObjectObservation
from push_msgs.srv import CalibrateOutline
from push_perception.camera import DEFAULT_PLANE_Z
from push_perception.camera_listener import CameraListener
from push_perception.messages import mask_to_image_fields, stamp_key
from push_perception.contacts import PUSHER_RADIUS, contact_features
from push_perception.observation import Perceiver
from push_perception.outline_calibration import calibrate_outline_offset, outline_at_pose
from push_perception.segmentation import ObservationStatus, SegmentationParams
from push_perception.tracking import MAX_STEP_ROTATION

TABLE_FRAME = 'table'
#: The one parameter that may change while the node runs (calibrate_outline sets it).
OUTLINE_OFFSET = 'segmentation.outline_offset_px'


def point(xy):
    return Point(x=float(xy[0]), y=float(xy[1]))

CHANNELS = {'rgb8': 3, 'bgr8': 3, 'rgba8': 4, 'bgra8': 4}



def image_array(msg):
    """(H, W, C) uint8 view of an Image, or (None, reason) if it cannot be one."""
    channels = CHANNELS.get(msg.encoding)
    if channels is None:
        return None, f"encoding '{msg.encoding}' is not supported (use one of {sorted(CHANNELS)})"
    if msg.width == 0 or msg.height == 0:
        return None, f'empty image ({msg.width}x{msg.height})'
    if msg.step < msg.width * channels or len(msg.data) < msg.step * msg.height:
        return None, (f'image data of {len(msg.data)} bytes (step {msg.step}) is too short for '
                      f'{msg.width}x{msg.height} {msg.encoding}')
    rows = np.frombuffer(bytes(msg.data), dtype=np.uint8)[:msg.step * msg.height].reshape(msg.height, msg.step)
    return rows[:, :msg.width * channels].reshape(msg.height, msg.width, channels), ''


class PerceptionNode(Node):

    def __init__(self):
        super().__init__('perception')
        self.declare_parameter('plane_height', DEFAULT_PLANE_Z, ParameterDescriptor(
            description='[m] height above the table of the object top face the mask is projected to'))
        self.declare_parameter('max_step_rotation_deg', float(np.rad2deg(MAX_STEP_ROTATION)), ParameterDescriptor(
            description='[deg] largest rotation between two images the tracker resolves'))
        self.declare_parameter('pusher_radius', PUSHER_RADIUS, ParameterDescriptor(
            description='[m] radius of the pusher disc for contact features'))
        self.declare_parameter('history', 50, ParameterDescriptor(
            description='number of recent observations kept to match executed pushes'))
        self.plane_z = float(self.get_parameter('plane_height').value)
        self.pusher_radius = float(self.get_parameter('pusher_radius').value)
        # The segmentation thresholds, as parameters segmentation.<field>: read-only but
        # for the outline offset, which a calibration measures on the running camera.
        self.segmentation = declare_config(self, SegmentationParams, 'segmentation',
                                           writable=(OUTLINE_OFFSET.split('.', 1)[1],))
        self.add_on_set_parameters_callback(self.check_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)
        self.perceiver = None
        self.episode = 0
        self.episode_start = (0, 0)      # stamp of the episode's first image (its reset stamp)
        self.recent = OrderedDict()      # image stamp -> (ObjectObservation msg, contour)
        self.last_image = None
        self.last_image_unseen = False   # last_image came before the camera model

        # Transient local: a node that starts (or restarts) mid-episode gets the latest
        # observations instead of waiting for the next push.
        self.observation_pub = self.create_publisher(ObjectObservation, '/perception/observation', STATE)
        self.object_mask_pub = self.create_publisher(ObjectMask, '/perception/object_mask', STATE)
        self.contact_pub = self.create_publisher(ContactFeatures, '/perception/contact', EVENTS)
        # Created before the image subscription: when both are ready at once the
        # executor serves them in creation order, so a reset is seen before its image.
        self.create_subscription(Episode, '/push/episode', self.on_episode, LATCHED)
        self.camera_listener = CameraListener(self, self.on_camera)
        # An executed push before its image, for the same reason: its contact features
        # (against the contour before it, which is in) then go out at once, and the PPE
        # has them when the image's mask comes; the sim publishes the push first.
        self.create_subscription(ExecutedPush, '/push/executed', self.on_executed_push, EVENTS)
        self.create_subscription(Image, '/camera/image_raw', self.on_image, STREAM)
        self.create_service(CalibrateOutline, '/perception/calibrate_outline', self.on_calibrate_outline)
        self.get_logger().info('perception node up')

    # ---------------------------------------------------------- parameters
    def check_parameters(self, parameters):
        try:
            config_with_parameters(self.segmentation, parameters, 'segmentation')
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def on_parameters_set(self, parameters):
        segmentation = config_with_parameters(self.segmentation, parameters, 'segmentation')
        if segmentation != self.segmentation:
            self.segmentation = segmentation
            if self.perceiver is not None:
                self.perceiver.segmentation = segmentation
            self.get_logger().info(f'{OUTLINE_OFFSET} is now {segmentation.outline_offset_px} px '
                                   '(from the next image on)')

    # --------------------------------------------------------- calibration
    def on_calibrate_outline(self, request, response):
        """The outline offset measured on the latest image (see CalibrateOutline.srv)."""
        if self.perceiver is None or self.last_image is None:
            response.message = ('no camera info and camera pose received yet' if self.perceiver is None
                                else 'no camera image received yet')
            return response
        image, problem = image_array(self.last_image)
        try:
            if image is None:
                raise ValueError(problem)
            self.perceiver.camera.check_image_shape('image', image)
            outline = outline_at_pose([(p.x, p.y) for p in request.outline.points],
                                      (request.x, request.y, request.yaw))
            if not (np.isfinite(request.plane_height) and request.plane_height >= 0.0):
                raise ValueError('plane_height must be finite and >= 0')
            calibration = calibrate_outline_offset(image, self.perceiver.camera, outline,
                                                   request.plane_height or self.plane_z, self.segmentation,
                                                   self.last_image.encoding)
        except ValueError as error:
            response.message = str(error)
            return response
        response.success, response.image_stamp = True, self.last_image.header.stamp
        response.offset_px = calibration.offset_px
        response.offsets, response.overlap = list(calibration.overlap), list(calibration.overlap.values())
        response.message = (f'offset {calibration.offset_px:+d} px: overlap {calibration.overlap[calibration.offset_px]:.3f}'
                            f' (as found {calibration.overlap[0]:.3f})')
        if request.apply:
            result = self.set_parameters([Parameter(OUTLINE_OFFSET, value=calibration.offset_px)])[0]
            response.applied = result.successful
            response.message += f'; {OUTLINE_OFFSET} set' if result.successful else f'; not set: {result.reason}'
        self.get_logger().info(f'outline calibration on image {stamp_key(response.image_stamp)}: {response.message}')
        return response

    # ------------------------------------------------------------ camera
    def on_camera(self, camera):
        self.perceiver = Perceiver(camera, self.plane_z,
                                   np.deg2rad(self.get_parameter('max_step_rotation_deg').value),
                                   segmentation=self.segmentation)
        self.recent.clear()
        # An image that overtook the latched camera info was refused; observe it now, or
        # the episode's first frame is lost (the sim sends no other until the next push).
        if self.last_image is not None and self.last_image_unseen:
            self.on_image(self.last_image)

    # ----------------------------------------------------------- episodes
    def on_episode(self, msg):
        if msg.id == self.episode:
            return
        self.episode, self.episode_start = msg.id, stamp_key(msg.header.stamp)
        self.recent.clear()
        if self.perceiver is not None:
            self.perceiver.new_episode()
        self.get_logger().info(f'episode {msg.id} ({msg.shape}): tracker reset')
        # The episode's first image carries the reset stamp; if it overtook this
        # message, observe it again as the start of the new track.
        if self.last_image is not None and stamp_key(self.last_image.header.stamp) >= stamp_key(msg.header.stamp):
            self.on_image(self.last_image)

    # ------------------------------------------------------------- images
    def on_image(self, msg):
        key = stamp_key(msg.header.stamp)
        self.last_image = msg           # (on_episode looks at it: a frame that beat its episode)
        if key < self.episode_start:
            # A frame of the previous episode (re-sent, and overtaken by the small
            # /push/episode message): observing it now would label the old scene with the
            # new episode id.
            return
        self.last_image_unseen = self.perceiver is None
        if key in self.recent:           # the sim re-sends the last frame: same scene
            self.observation_pub.publish(self.recent[key][0])
            return
        observation = ObjectObservation()
        observation.header.stamp, observation.header.frame_id = msg.header.stamp, TABLE_FRAME
        observation.episode = self.episode
        contour = None
        if self.perceiver is None:
            observation.status = ObservationStatus.NO_CAMERA_INFO
            observation.message = 'no camera info and camera pose received yet'
        else:
            image, problem = image_array(msg)
            if image is None:
                observation.status, observation.message = ObservationStatus.BAD_IMAGE, problem
            else:
                mask_images = []     # the mask as an Image, made once for both messages

                def on_measured(mask, features):
                    mask_images.append(self.publish_object_mask(observation.header, mask, features))
                seen = self.perceiver.observe(image, msg.encoding, on_measured)
                observation.status, observation.message = int(seen.status), seen.message
                if seen.ok:
                    contour = seen.features.contour
                    self.fill_observation(observation, seen, mask_images[0])
        if observation.status != ObservationStatus.OK:
            self.get_logger().warning(
                f'image {key[0]}.{key[1]:09d}: {ObservationStatus(observation.status).name}: {observation.message}')
        self.recent[key] = (observation, contour)
        while len(self.recent) > self.get_parameter('history').value:
            self.recent.popitem(last=False)
        self.observation_pub.publish(observation)

    def publish_object_mask(self, header, mask, features):
        """Send a good image's mask and VCOM before the tracker runs (the PPE's input);
        returns the mask as an Image."""
        image = Image(header=header)
        image.height, image.width, image.encoding, image.step, image.data = mask_to_image_fields(mask)
        self.object_mask_pub.publish(ObjectMask(header=header, episode=self.episode, mask=image,
                                                vcom=point(features.vcom)))
        return image

    def fill_observation(self, observation, seen, mask_image):
        observation.mask = mask_image      # the one of the object mask message
        observation.vcom = point(seen.features.vcom)
        observation.contour.points = [Point32(x=float(x), y=float(y)) for x, y in seen.features.contour]
        observation.area = float(seen.features.area)
        x, y, yaw = seen.pose
        observation.pose.position.x, observation.pose.position.y = x, y
        observation.pose.orientation.z, observation.pose.orientation.w = np.sin(yaw / 2), np.cos(yaw / 2)
        observation.yaw = float(yaw)

    # -------------------------------------------------------------- pushes
    def on_executed_push(self, msg):
        before = self.recent.get(stamp_key(msg.before_stamp))
        if before is None or before[1] is None:
            self.get_logger().warning(
                f'executed push after image {msg.before_stamp.sec}.{msg.before_stamp.nanosec:09d}: '
                'no good observation of that image, no contact features')
            return
        start = np.array([[msg.push.start.x, msg.push.start.y]])
        end = np.array([[msg.push.end.x, msg.push.end.y]])
        features = contact_features(before[1], start, end, self.pusher_radius)
        contact = ContactFeatures()
        contact.header.stamp, contact.header.frame_id = msg.before_stamp, TABLE_FRAME
        contact.push = msg.push
        contact.in_contact = bool(features.in_contact[0])
        if contact.in_contact:
            contact.contact_point.x, contact.contact_point.y = (float(v) for v in features.point[0])
            contact.normal.x, contact.normal.y = (float(v) for v in features.normal[0])
        contact.travel_before_contact = float(features.travel_before_contact[0])
        self.contact_pub.publish(contact)


def main(args=None):
    run_node(PerceptionNode, args)


if __name__ == '__main__':
    main()
