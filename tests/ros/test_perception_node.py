"""The perception node on the sim's images: observations match the ground truth, and
every executed push gets its contact features."""
import math

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from push_bringup.commander import REPLY_LOST_AFTER
from push_msgs.msg import ContactFeatures, ObjectMask, ObjectObservation
from push_msgs.srv import CalibrateOutline
from ros_helpers import NodeProcess, spin_until
from sim_client import SimClient


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    logs = tmp_path_factory.mktemp('perception')
    sim = NodeProcess('push_sim', 'sim', params={'publish_rate': 0.0}, log_dir=logs)
    perception = NodeProcess('push_perception', 'perception', log_dir=logs)
    sim.wait_until_up()
    perception.wait_until_up()
    client = SimClient('perception_test_client')
    observations, contacts = [], []
    # Transient local, as perception offers it: observations published before this
    # subscription matched still arrive.
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    client.node.create_subscription(ObjectObservation, '/perception/observation', observations.append, latched)
    client.node.create_subscription(ContactFeatures, '/perception/contact', contacts.append, 10)
    # Every message with the time its writer sent it (source_timestamp, perception's
    # clock), for what perception sent before what: the order this client takes them in
    # is its executor's, not perception's.
    client.arrivals = []

    def note(kind):
        return lambda msg, info: client.arrivals.append((info['source_timestamp'], kind, msg))
    client.node.create_subscription(ObjectMask, '/perception/object_mask', note('mask'), latched)
    client.node.create_subscription(ObjectObservation, '/perception/observation', note('observation'), latched)
    client.node.create_subscription(ContactFeatures, '/perception/contact', note('contact'), 10)
    assert client.wait_ready(), sim.log()
    yield client, observations, contacts, perception
    client.close()
    assert perception.interrupt() == 0, perception.log()
    assert sim.interrupt() == 0, sim.log()


def observation_of(observations, stamp):
    for msg in reversed(observations):
        if (msg.header.stamp.sec, msg.header.stamp.nanosec) == (stamp.sec, stamp.nanosec):
            return msg
    return None


def test_observation_of_a_reset_scene_matches_ground_truth(graph):
    client, observations, _, _ = graph
    reset = client.reset(shape='object2', x=0.1, y=-0.05, yaw=0.4)
    assert reset.success, reset.message
    # The event: an observation of the reset's episode. (The client may also hold the
    # start-up frame, which the sim sends to each new image subscriber, and its observation.)
    def of_the_reset():
        return next((m for m in reversed(observations) if m.episode == reset.episode), None)
    assert spin_until(client.node, lambda: of_the_reset() is not None, 15)
    seen = of_the_reset()
    assert seen.status == ObjectObservation.STATUS_OK, seen.message
    assert observation_of(observations, seen.header.stamp) is seen
    pixel = 0.6 / seen.mask.width      # the mask has the camera image's size
    assert math.hypot(seen.vcom.x - 0.1, seen.vcom.y + 0.05) < pixel
    assert abs(seen.area - reset.area) / reset.area < 0.05
    assert seen.mask.encoding == 'mono8' and len(seen.contour.points) >= 3
    assert seen.yaw == 0.0   # the first image of an episode is the tracker's reference


def test_a_push_gives_contact_features_and_a_tracked_rotation(graph):
    client, observations, contacts, perception = graph
    assert client.reset(shape='object2', x=0.0, y=0.0, yaw=0.0).success
    assert spin_until(client.node, lambda: client.poses, 10)
    n_contacts = len(contacts)
    # Push the left edge off-centre: the object turns.
    result = client.push((-0.08, 0.015), (-0.03, 0.015))
    assert result.success and result.touched, result.message
    assert spin_until(client.node, lambda: len(contacts) > n_contacts
                      and observation_of(observations, result.settled_stamp) is not None, 15), perception.log()
    contact = contacts[-1]
    assert contact.in_contact
    assert contact.normal.x < -0.9          # the left face's outward normal points along -x
    assert 0.0 < contact.travel_before_contact < 0.05
    after = observation_of(observations, result.settled_stamp)
    assert after.status == ObjectObservation.STATUS_OK
    gt_yaw = 2 * math.atan2(client.poses[-1].pose.orientation.z, client.poses[-1].pose.orientation.w)
    assert abs(gt_yaw) > math.radians(2), 'the test push should rotate the object'
    assert abs(after.yaw - gt_yaw) < math.radians(2)


def test_a_pushs_contact_features_and_object_mask_come_before_its_observation(graph):
    """The PPE's inputs first: perception takes the push (the sim sends it before the
    image) and sends its contact features, then the image's mask and VCOM, then runs
    the tracker and sends the observation, whose mask and VCOM are the same."""
    client, observations, contacts, perception = graph
    assert client.reset(shape='object2', x=0.0, y=0.0, yaw=0.0).success
    taken = len(client.arrivals)
    result = client.push((-0.08, 0.015), (-0.03, 0.015))
    assert result.success and result.touched, result.message
    after = (result.settled_stamp.sec, result.settled_stamp.nanosec)

    def this_push():
        return sorted((sent, kind, m) for sent, kind, m in client.arrivals[taken:]
                      if (m.header.stamp.sec, m.header.stamp.nanosec) == after
                      or (kind == 'contact' and m.push == result.executed))
    assert spin_until(client.node, lambda: len(this_push()) == 3, 15), (this_push(), perception.log())
    this_push = this_push()
    assert [kind for _, kind, _ in this_push] == ['contact', 'mask', 'observation'], \
        [(sent, kind) for sent, kind, _ in this_push]
    (_, _, mask), (_, _, observation) = this_push[1:]
    assert mask.episode == observation.episode and mask.mask == observation.mask and mask.vcom == observation.vcom


def answer(client, service, request):
    """A service's reply; one lost right after discovery (see push_bringup.commander) is
    asked for again."""
    assert spin_until(client.node, service.service_is_ready, 15)
    for _ in range(10):
        future = service.call_async(request)
        if spin_until(client.node, future.done, REPLY_LOST_AFTER):
            return future.result()
        service.remove_pending_request(future)
    raise AssertionError(f'{service.srv_name}: no reply to 10 requests')


def observed_episode(client, observations, episode):
    assert spin_until(client.node, lambda: any(m.episode == episode for m in observations), 15)
    return next(m for m in reversed(observations) if m.episode == episode)


def test_the_outline_calibration_measures_the_latest_image_and_sets_the_offset(graph):
    """/perception/calibrate_outline on the sim's image of a known shape at a known pose:
    the sim's segmentation is unbiased (offset 0); a perception set to cut 2 px into
    every outline (segmentation.outline_offset_px -2) sees a smaller object until the
    calibration, applied, sets it back. Read-only and out-of-range values are refused."""
    client, observations, _, perception = graph
    calibrate = client.node.create_client(CalibrateOutline, '/perception/calibrate_outline')
    parameters = client.node.create_client(SetParameters, '/perception/set_parameters')
    current = client.node.create_client(GetParameters, '/perception/get_parameters')

    def set_parameter(name, value):
        return answer(client, parameters, SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])).results[0]

    def offset_parameter():
        reply = answer(client, current, GetParameters.Request(names=['segmentation.outline_offset_px']))
        return reply.values[0].integer_value

    pose = dict(shape='object3', x=0.05, y=0.02, yaw=0.3)
    reset = client.reset(**pose)
    assert reset.success, reset.message
    true_area = observed_episode(client, observations, reset.episode).area
    request = CalibrateOutline.Request(outline=reset.polygon, x=reset.x, y=reset.y, yaw=reset.yaw)
    measured = answer(client, calibrate, request)
    assert measured.success, measured.message
    assert measured.offset_px == 0 and list(measured.offsets) == list(range(-5, 6))
    assert measured.overlap[5] == max(measured.overlap) > 0.9 and not measured.applied
    assert abs(true_area - reset.area) / reset.area < 0.05

    assert set_parameter('segmentation.outline_offset_px', -2).successful
    assert offset_parameter() == -2
    assert not set_parameter('segmentation.outline_offset_px', 6).successful
    assert not set_parameter('segmentation.min_saturation', 10).successful     # read-only
    eroded = client.reset(**pose)
    assert observed_episode(client, observations, eroded.episode).area < 0.85 * true_area

    request.apply = True
    applied = answer(client, calibrate, request)
    assert applied.success and applied.applied and applied.offset_px == 0, applied.message
    assert offset_parameter() == 0
    restored = client.reset(**pose)
    assert observed_episode(client, observations, restored.episode).area == pytest.approx(true_area, rel=1e-9)
    # A request the node cannot measure is answered, not raised on.
    off_view = answer(client, calibrate, CalibrateOutline.Request(outline=reset.polygon, x=5.0, y=0.0))
    assert not off_view.success and 'covers no pixel' in off_view.message
    assert perception.process.poll() is None, perception.log()
