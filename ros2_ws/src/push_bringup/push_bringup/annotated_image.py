"""The camera image with what the graph knows drawn into it, for viewers that show only
images: the perceived mask (tinted) and contour, VCOM (yellow), the PPE's PCOM
(magenta), the chosen push (a green arrow) and the CAP candidates (thin blue lines).

`annotate` is the drawing (numpy + OpenCV, no rclpy); `ImageAnnotator` keeps the camera
model (from push_perception's CameraListener), the latest observation, /pcom and planner
markers, and turns each camera image into an annotated sensor_msgs/Image with the
camera image's header. Table-frame points are projected through the camera model onto
the object's top face (the plane of the observation's VCOM), where perception measured
them.
"""
import cv2
import numpy as np
from sensor_msgs.msg import Image

from push_perception.camera import DEFAULT_PLANE_Z
from push_perception.messages import mask_from_image

# BGR-free: the image is RGB, so are these.
MASK_TINT, CONTOUR, VCOM, PCOM = (0, 160, 255), (255, 255, 255), (255, 255, 0), (255, 0, 255)
PUSH, CANDIDATE = (0, 200, 0), (80, 130, 255)


def annotate(rgb, camera, plane_z=DEFAULT_PLANE_Z, mask=None, contour=None, vcom=None, pcom=None, push=None,
             candidates=None):
    """A copy of the (H, W, 3) uint8 RGB image with the given annotations drawn.

    mask: (H, W) bool; contour: (N, 2) table xy; vcom, pcom: table xy; push: (start xy,
    end xy); candidates: (M, 4) table [xs, ys, xe, ye]."""
    out = np.array(rgb, dtype=np.uint8, copy=True)
    if mask is not None and mask.shape == out.shape[:2]:
        out[mask] = (0.5 * out[mask] + 0.5 * np.array(MASK_TINT)).astype(np.uint8)

    def pixels(xy):
        return np.round(camera.table_to_pixel(np.asarray(xy, dtype=float).reshape(-1, 2), plane_z)).astype(np.int32)

    if candidates is not None and len(candidates):
        ends = pixels(np.asarray(candidates, dtype=float).reshape(-1, 2)).reshape(-1, 2, 2)
        for start, end in ends:
            cv2.line(out, tuple(int(v) for v in start), tuple(int(v) for v in end), CANDIDATE, 1, cv2.LINE_8)     # 1 px: crisp, not blended
    if contour is not None and len(contour) >= 3:
        cv2.polylines(out, [pixels(contour)], True, CONTOUR, 1, cv2.LINE_AA)
    if push is not None:
        start, end = pixels(push)
        cv2.arrowedLine(out, tuple(int(v) for v in start), tuple(int(v) for v in end), PUSH, 2, cv2.LINE_AA,
                        tipLength=0.3)
    for xy, colour in ((vcom, VCOM), (pcom, PCOM)):
        if xy is not None:
            (point,) = pixels(xy)
            cv2.circle(out, tuple(int(v) for v in point), 3, colour, -1, cv2.LINE_AA)
    return out


class ImageAnnotator:
    """The annotated image of each camera image, from the latest messages of the graph."""

    def __init__(self):
        self.camera = None          # push_perception CameraModel (see push_perception.camera_listener)
        self.observation = self.pcom = None
        self.markers = {}           # namespace -> visualization_msgs/Marker

    def on_camera(self, camera):
        self.camera = camera

    def on_observation(self, observation):
        self.observation = observation

    def on_pcom(self, pcom):
        self.pcom = pcom

    def on_markers(self, markers):
        self.markers.update({marker.ns: marker for marker in markers.markers})

    def annotated(self, image):
        """An rgb8 sensor_msgs/Image of `image` (rgb8) annotated, or None without a camera model."""
        if self.camera is None or image.encoding != 'rgb8':
            return None
        rgb = np.frombuffer(bytes(image.data), dtype=np.uint8).reshape(image.height, image.width, 3)
        observation, drawn = self.observation, {}
        plane_z = DEFAULT_PLANE_Z
        if observation is not None and observation.status == observation.STATUS_OK:
            plane_z = observation.vcom.z or DEFAULT_PLANE_Z
            drawn['contour'] = [(p.x, p.y) for p in observation.contour.points]
            drawn['vcom'] = (observation.vcom.x, observation.vcom.y)
            try:
                drawn['mask'] = mask_from_image(observation.mask)
            except ValueError:
                pass
        if self.pcom is not None:
            drawn['pcom'] = (self.pcom.point.x, self.pcom.point.y)
        chosen, candidates = self.markers.get('chosen_push'), self.markers.get('candidates')
        if chosen is not None and len(chosen.points) == 2:
            drawn['push'] = [(p.x, p.y) for p in chosen.points]
        if candidates is not None and len(candidates.points) >= 2:
            drawn['candidates'] = [(a.x, a.y, b.x, b.y) for a, b in zip(candidates.points[::2], candidates.points[1::2])]
        out = annotate(rgb, self.camera, plane_z, **drawn)
        return Image(header=image.header, height=image.height, width=image.width, encoding='rgb8',
                     is_bigendian=0, step=image.width * 3, data=out.tobytes())
