"""Every bad input to the perception node gives a clear status, never a VCOM, and the
node stays up. The test plays the camera itself."""
import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from push_msgs.msg import ObjectObservation
from ros_helpers import NodeProcess, spin_until

SIZE = 120
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def camera_messages():
    info = CameraInfo(width=SIZE, height=SIZE)
    focal = SIZE * 10.0 / 0.6
    info.k = [focal, 0.0, SIZE / 2, 0.0, focal, SIZE / 2, 0.0, 0.0, 1.0]
    pose = PoseStamped()
    pose.header.frame_id = 'table'
    pose.pose.position.z = 10.0
    pose.pose.orientation.x, pose.pose.orientation.w = 1.0, 0.0
    return info, pose


def picture(*boxes, size=SIZE):
    """Grey table with orange boxes (row0, row1, col0, col1)."""
    image = np.full((size, size, 3), 204, dtype=np.uint8)
    for r0, r1, c0, c1 in boxes:
        image[r0:r1, c0:c1] = (255, 115, 0)
    return image


def image_message(array, encoding='rgb8', stamp_ns=1):
    msg = Image(encoding=encoding)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    if array is not None:
        msg.height, msg.width = array.shape[:2]
        msg.step = array.strides[0]
        msg.data = array.tobytes()
    return msg


@pytest.fixture(scope='module')
def perception(tmp_path_factory):
    node = NodeProcess('push_perception', 'perception', log_dir=tmp_path_factory.mktemp('perception_bad'))
    node.wait_until_up()
    context = rclpy.Context()
    rclpy.init(context=context)
    client = rclpy.create_node('fake_camera', context=context)
    observations = []
    client.create_subscription(ObjectObservation, '/perception/observation', observations.append, 10)
    image_pub = client.create_publisher(Image, '/camera/image_raw',
                                        QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE))
    info_pub = client.create_publisher(CameraInfo, '/camera/camera_info', LATCHED)
    pose_pub = client.create_publisher(PoseStamped, '/camera/pose', LATCHED)
    assert spin_until(client, lambda: image_pub.get_subscription_count() > 0, 20), node.log()
    stamps = iter(range(1, 10_000))

    def send(array, encoding='rgb8'):
        msg = image_message(array, encoding, stamp_ns=next(stamps) * 1000)
        image_pub.publish(msg)
        assert spin_until(client, lambda: observations and observations[-1].header.stamp == msg.header.stamp, 10), node.log()
        return observations[-1]

    def give_camera():
        info, pose = camera_messages()
        info_pub.publish(info)
        pose_pub.publish(pose)

    yield send, give_camera, node
    client.destroy_node()
    rclpy.shutdown(context=context)
    assert node.interrupt() == 0, node.log()


def expect(observation, status, node):
    assert observation.status == status, (observation.status, observation.message)
    assert observation.message
    assert (observation.vcom.x, observation.vcom.y, observation.area) == (0.0, 0.0, 0.0)
    assert node.process.poll() is None


def test_bad_inputs_get_a_status_and_no_vcom(perception):
    send, give_camera, node = perception
    # Before any camera info the pixels cannot be mapped to the table.
    expect(send(picture((50, 70, 50, 70))), ObjectObservation.STATUS_NO_CAMERA_INFO, node)
    give_camera()
    good = None
    for _ in range(50):   # the latched camera info arrives shortly
        good = send(picture((50, 70, 40, 75)))
        if good.status != ObjectObservation.STATUS_NO_CAMERA_INFO:
            break
    assert good.status == ObjectObservation.STATUS_OK, good.message
    assert good.area > 0
    expect(send(picture((50, 70, 50, 70)).astype(np.uint16), encoding='mono16'),
           ObjectObservation.STATUS_BAD_IMAGE, node)
    expect(send(None), ObjectObservation.STATUS_BAD_IMAGE, node)                      # empty
    expect(send(picture((10, 20, 10, 20), size=SIZE // 2)), ObjectObservation.STATUS_BAD_IMAGE, node)  # size
    expect(send(picture()), ObjectObservation.STATUS_NO_OBJECT, node)
    expect(send(picture((10, 30, 10, 30), (70, 90, 70, 90))), ObjectObservation.STATUS_MULTIPLE_OBJECTS, node)
    expect(send(picture((0, 20, 40, 60))), ObjectObservation.STATUS_TOUCHES_BORDER, node)
    # Still serving good images afterwards.
    assert send(picture((50, 70, 40, 75))).status == ObjectObservation.STATUS_OK
    assert 'TOUCHES_BORDER' in node.log() and 'MULTIPLE_OBJECTS' in node.log()
