"""The annotated image of the live view: the mask tinted, contour, VCOM, PCOM, the chosen
push and the CAP candidates drawn where the camera model puts them; and from messages,
an rgb8 image with the camera image's header."""
import numpy as np
from geometry_msgs.msg import Point, Point32, PointStamped
from sensor_msgs.msg import Image
from visualization_msgs.msg import Marker, MarkerArray

from push_bringup.annotated_image import CANDIDATE, MASK_TINT, PCOM, PUSH, VCOM, ImageAnnotator, annotate
from push_msgs.msg import ObjectObservation
from push_perception.camera import overhead_camera

SIZE = 120
CAMERA = overhead_camera(SIZE)          # 0.6 m across: 5 mm per pixel at the table top


def pixel(xy, plane_z=0.02):
    return tuple(int(v) for v in np.round(CAMERA.table_to_pixel(np.array([xy]), plane_z))[0])


def colour_at(image, xy):
    u, v = pixel(xy)
    return tuple(int(c) for c in image[v, u])


def test_each_annotation_lands_where_the_camera_sees_its_point():
    blank = np.zeros((SIZE, SIZE, 3), np.uint8)
    mask = np.zeros((SIZE, SIZE), bool)
    mask[10:20, 10:20] = True
    out = annotate(blank, CAMERA, 0.02, mask=mask, vcom=(0.05, 0.05), pcom=(-0.1, 0.08),
                   push=((-0.2, -0.2), (-0.1, -0.2)), candidates=[(0.1, -0.2, 0.2, -0.2)])
    assert colour_at(out, (0.05, 0.05)) == VCOM and colour_at(out, (-0.1, 0.08)) == PCOM
    assert colour_at(out, (-0.15, -0.2)) == PUSH
    assert colour_at(out, (0.15, -0.2)) == CANDIDATE
    assert tuple(out[15, 15]) == tuple(int(0.5 * c) for c in MASK_TINT) and tuple(out[30, 30]) == (0, 0, 0)
    assert not blank.any(), 'the input image is left as it was'


def test_from_messages_an_rgb8_image_with_the_camera_images_header():
    annotator = ImageAnnotator()
    image = Image(height=SIZE, width=SIZE, encoding='rgb8', step=SIZE * 3, data=bytes(SIZE * SIZE * 3))
    image.header.frame_id, image.header.stamp.sec = 'overhead_camera_optical', 42
    assert annotator.annotated(image) is None, 'no camera model yet'
    annotator.on_camera(CAMERA)
    observation = ObjectObservation(status=ObjectObservation.STATUS_OK)
    observation.vcom.x, observation.vcom.y, observation.vcom.z = 0.05, 0.05, 0.02
    observation.contour.points = [Point32(x=x, y=y) for x, y in ((0.0, 0.0), (0.1, 0.0), (0.1, 0.1))]
    annotator.on_observation(observation)
    pcom = PointStamped()
    pcom.point.x, pcom.point.y = -0.1, 0.08
    annotator.on_pcom(pcom)
    chosen = Marker(ns='chosen_push', points=[Point(x=-0.2, y=-0.2), Point(x=-0.1, y=-0.2)])
    annotator.on_markers(MarkerArray(markers=[chosen, Marker(ns='candidates')]))
    out = annotator.annotated(image)
    assert (out.header.frame_id, out.header.stamp.sec) == ('overhead_camera_optical', 42)
    assert (out.width, out.height, out.encoding, out.step) == (SIZE, SIZE, 'rgb8', SIZE * 3)
    rgb = np.frombuffer(bytes(out.data), np.uint8).reshape(SIZE, SIZE, 3)
    assert colour_at(rgb, (0.05, 0.05)) == VCOM and colour_at(rgb, (-0.1, 0.08)) == PCOM
    assert colour_at(rgb, (-0.15, -0.2)) == PUSH
