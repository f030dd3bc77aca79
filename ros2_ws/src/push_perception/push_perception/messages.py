"""Conversions between ROS messages and this library's types (duck-typed: no rclpy here).

The nodes of perception, PPE and planner all read camera models and masks from the
same messages; doing it in one place keeps them bit-identical to the in-process path.
"""
from __future__ import annotations

import numpy as np

from .camera import CameraModel
from .features import compute_features
from .observation import Observation
from .segmentation import ObservationStatus


def stamp_key(stamp):
    """(sec, nanosec) of a builtin_interfaces/Time: a dict key that matches messages of one image."""
    return stamp.sec, stamp.nanosec


def camera_from_messages(camera_info, camera_pose) -> CameraModel:
    """CameraModel from sensor_msgs/CameraInfo and the optical frame's PoseStamped in `table`."""
    p, q = camera_pose.pose.position, camera_pose.pose.orientation
    return CameraModel.from_camera_info(camera_info.k, camera_info.width, camera_info.height,
                                        (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def mask_from_image(image) -> np.ndarray:
    """(H, W) bool mask of a mono8 sensor_msgs/Image (non-zero = object)."""
    if image.encoding != 'mono8':
        raise ValueError(f"mask image: encoding '{image.encoding}', expected mono8")
    if image.step < image.width or len(image.data) < image.step * image.height or image.width * image.height == 0:
        raise ValueError(f'mask image: {len(image.data)} bytes (step {image.step}) for '
                         f'{image.width}x{image.height} mono8')
    rows = np.frombuffer(bytes(image.data), dtype=np.uint8)[:image.step * image.height].reshape(image.height, image.step)
    return rows[:, :image.width] > 0


def mask_to_image_fields(mask):
    """(height, width, encoding, step, data) of a mono8 image of a bool mask."""
    height, width = mask.shape
    return height, width, 'mono8', width, (np.asarray(mask, dtype=np.uint8) * 255).tobytes()


def observation_from_message(msg, camera: CameraModel, plane_z: float) -> Observation:
    """A library Observation from push_msgs/ObjectObservation.

    Features are recomputed from the mask with the same function perception used, so
    they are bit-identical to perception's (the message's contour is float32).
    """
    if msg.status != ObservationStatus.OK:
        return Observation(ObservationStatus(msg.status), msg.message)
    mask = mask_from_image(msg.mask)
    return Observation(ObservationStatus.OK, '', mask, compute_features(mask, camera, plane_z),
                       (msg.vcom.x, msg.vcom.y, msg.yaw))
