"""PPE node: estimates the object's physical centre of mass (PCOM) from the pushes so far.

Subscribes
  /perception/object_mask  push_msgs/ObjectMask: a good image's mask and VCOM (perception
                           sends it before the tracker's pose, which the PPE does not need)
  /perception/contact      push_msgs/ContactFeatures (stamp of the image before the push)
  /push/executed           push_msgs/ExecutedPush (stamps of the images before and after)
  /push/episode             push_msgs/Episode: a new id resets the LSTM
  /camera/camera_info, /camera/pose   the camera model, for the mask crops
Publishes
  /pcom                    geometry_msgs/PointStamped in `table`: the VCOM at the first
                           observation of an episode, then after each executed push the
                           PPE estimate, stamped with the post-push image's stamp.

It keeps the LSTM state of the episode and steps it once per executed push, when the
object masks before and after it and its contact features have all arrived, in whatever
order the topics brought them (`push_planner.ppe_inputs`: also how a PPE that joins an
episode late starts). ("An observation" is an object mask message: the mask and VCOM of
a good image.)
"""
import time

from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from push_common.qos import EVENTS, LATCHED, STATE
from push_common.node_main import run_node
from push_msgs.msg import ContactFeatures, Episode, ExecutedPush, ObjectMask
from push_perception.camera_listener import CameraListener
from push_perception.messages import mask_from_image, stamp_key
from push_planner.models.bundle import load_bundle
from push_planner.pcom_estimator import WARM_UP_CAMERA, PcomEstimator
from push_planner.ppe_inputs import EPISODE_START, PpeInputs, Start
from push_planner.torch_threads import declare_torch_threads


class PpeNode(Node):

    def __init__(self):
        super().__init__('ppe')
        self.declare_parameter('checkpoint', '', ParameterDescriptor(
            description='PPE checkpoint file; empty = the shipped weights'))
        self.declare_parameter('cap_checkpoint', '', ParameterDescriptor(
            description='CAP checkpoint whose crop settings the PPE encoder was trained with; empty = shipped'))
        # A push is stepped once the observations before and after it are in: those of the
        # last `history` images are kept (a goal of 20 pushes needs 21; perception keeps 50).
        self.declare_parameter('history', 50, ParameterDescriptor(
            description='number of recent observations kept to match executed pushes', read_only=True,
            integer_range=[IntegerRange(from_value=2, to_value=10000, step=1)]))
        self.history = self.get_parameter('history').value
        # Longer than a DDS repair takes (a heartbeat period, 3 s), shorter than the
        # planner waits for a /pcom (10 s).
        self.declare_parameter('give_up_after', 5.0, ParameterDescriptor(
            description='seconds an executed push waits for its masks and contact features before the PPE '
                        'gives it up and starts the estimate again at the newest observation', read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=60.0, step=0.0)]))
        declare_torch_threads(self)
        bundle = load_bundle(cap=self.get_parameter('cap_checkpoint').value or None,
                             ppe=self.get_parameter('checkpoint').value or None)
        self.ppe, self.crop_config = bundle.ppe, bundle.crop_config
        # torch's first calls before the node has any endpoint, as the planner node does
        # (planner_node: a restarted node once took 7 s for them under load).
        seconds = PcomEstimator(self.ppe, WARM_UP_CAMERA, self.crop_config).warm_up()
        self.get_logger().info(f'PPE warmed up in {seconds * 1e3:.0f} ms')
        self.estimator = None
        self.inputs = PpeInputs(self.history, self.get_parameter('give_up_after').value)

        # Transient local: a late subscriber (ros2 topic echo, a restarted planner) gets
        # the current estimate at once.
        self.pcom_pub = self.create_publisher(PointStamped, '/pcom', STATE)
        self.create_subscription(Episode, '/push/episode', self.on_episode, LATCHED)
        self.camera_listener = CameraListener(self, self.on_camera)
        # Transient local: a PPE started after a reset still gets the episode's observation.
        # The object masks, not the observations: perception sends each one before it runs
        # its tracker, so the PPE steps while the tracker works (the planner waits for both).
        self.create_subscription(ObjectMask, '/perception/object_mask', self.on_observation, STATE)
        self.create_subscription(ContactFeatures, '/perception/contact', self.on_contact, EVENTS)
        self.create_subscription(ExecutedPush, '/push/executed', self.on_executed, EVENTS)
        # A push whose inputs never all come is given up only when something else comes
        # or this timer looks.
        self.create_timer(1.0, self.run_ready)
        self.get_logger().info(f'PPE node up ({bundle.ppe.info["path"]})')

    def on_camera(self, camera):
        self.estimator = PcomEstimator(self.ppe, camera, self.crop_config)   # warmed up at start
        self.get_logger().info('camera model in')
        self.inputs.restart()
        self.run_ready()

    def on_episode(self, msg):
        if self.inputs.set_episode(msg.id, stamp_key(msg.header.stamp)):
            self.get_logger().info(f'episode {msg.id}: PPE state reset')
            self.run_ready()

    def on_observation(self, msg):
        if self.inputs.add_observation(stamp_key(msg.header.stamp), msg):
            self.run_ready()

    def on_contact(self, msg):
        self.inputs.add_contact(stamp_key(msg.header.stamp), msg)
        self.run_ready()

    def on_executed(self, msg):
        self.inputs.add_executed(stamp_key(msg.header.stamp), msg, time.monotonic())
        self.run_ready()

    def run_ready(self):
        """Start or step the estimate as far as the inputs in allow (none before the
        camera model: the mask crops need it)."""
        if self.estimator is None:
            return
        for action in self.inputs.ready(time.monotonic()):
            if isinstance(action, Start):
                start = action.observation
                self.estimator.reset((start.vcom.x, start.vcom.y))
                self.publish(start.header.stamp)
                if action.reason != EPISODE_START:
                    self.get_logger().info(f'{action.reason}: PCOM estimate starts at image '
                                           f'{action.key[0]}.{action.key[1]:09d}')
                continue
            before, after, contact, push = action.before, action.after, action.contact, action.push
            self.estimator.update(
                mask_from_image(before.mask), mask_from_image(after.mask),
                (before.vcom.x, before.vcom.y), (after.vcom.x, after.vcom.y),
                (contact.contact_point.x, contact.contact_point.y), (contact.normal.x, contact.normal.y),
                (push.push.start.x, push.push.start.y, push.push.end.x, push.push.end.y),
                in_contact=contact.in_contact)
            self.publish(after.header.stamp)

    def publish(self, stamp):
        msg = PointStamped()
        msg.header.stamp, msg.header.frame_id = stamp, 'table'
        msg.point.x, msg.point.y = (float(v) for v in self.estimator.estimate)
        self.pcom_pub.publish(msg)


def main(args=None):
    run_node(PpeNode, args)


if __name__ == '__main__':
    main()
