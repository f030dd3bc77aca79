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
object masks before and after it and its contact features have all arrived. ("An
observation" below is an object mask message: the mask and VCOM of a good image.)

A PPE that joins an episode late (started or restarted after the reset: the episode's
first observation, stamped with the reset stamp of /push/episode, is not among the
transient-local ones it gets) has lost the episode's history: it starts from the newest
observation it has, and moves that start to each newer one until it steps a push.
"""
from collections import OrderedDict

from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.node import Node

from push_common.qos import EVENTS, LATCHED, STATE
from push_common.node_main import run_node
from push_msgs.msg import ContactFeatures, Episode, ExecutedPush, ObjectMask
from push_perception.camera_listener import CameraListener
from push_perception.messages import mask_from_image, stamp_key
from push_planner.models.bundle import load_bundle
from push_planner.pcom_estimator import WARM_UP_CAMERA, PcomEstimator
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
        declare_torch_threads(self)
        bundle = load_bundle(cap=self.get_parameter('cap_checkpoint').value or None,
                             ppe=self.get_parameter('checkpoint').value or None)
        self.ppe, self.crop_config = bundle.ppe, bundle.crop_config
        # torch's first calls before the node has any endpoint, as the planner node does
        # (planner_node: a restarted node once took 7 s for them under load).
        seconds = PcomEstimator(self.ppe, WARM_UP_CAMERA, self.crop_config).warm_up()
        self.get_logger().info(f'PPE warmed up in {seconds * 1e3:.0f} ms')
        self.estimator = None
        self.episode = None
        self.episode_start = None           # stamp key of the episode's first image
        self.observations = OrderedDict()   # stamp -> ObjectMask (any episode)
        self.contacts = {}                  # stamp before the push -> ContactFeatures
        self.pending = OrderedDict()        # stamp after the push -> ExecutedPush
        self.start_key = None               # stamp the estimate started from (None: not started)
        self.steps = 0                      # pushes stepped since then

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
        self.get_logger().info(f'PPE node up ({bundle.ppe.info["path"]})')

    def on_camera(self, camera):
        self.estimator = PcomEstimator(self.ppe, camera, self.crop_config)   # warmed up at start
        self.get_logger().info('camera model in')
        self.start_key = None
        self.step_ready_pushes()

    def on_episode(self, msg):
        if msg.id != self.episode:
            self.episode, self.episode_start = msg.id, stamp_key(msg.header.stamp)
            # Observations of this episode may have come first (two topics, no order
            # between them): keep those, drop the rest.
            for key in [k for k, m in self.observations.items() if m.episode != msg.id]:
                del self.observations[key]
            self.contacts.clear()
            self.pending.clear()
            self.start_key = None
            self.get_logger().info(f'episode {msg.id}: PPE state reset')
            self.step_ready_pushes()

    def on_observation(self, msg):
        key = stamp_key(msg.header.stamp)
        if key in self.observations and self.observations[key].episode == msg.episode:
            return                      # a re-sent frame of a scene already seen
        # (A frame observed again for a new episode, as perception does with the frame
        # that beat /push/episode, replaces the old observation of that stamp.)
        self.observations[key] = msg
        while len(self.observations) > self.history:
            self.observations.popitem(last=False)
        self.step_ready_pushes()

    def on_contact(self, msg):
        self.contacts[stamp_key(msg.header.stamp)] = msg
        self.step_ready_pushes()

    def on_executed(self, msg):
        if msg.episode == self.episode:
            self.pending[stamp_key(msg.header.stamp)] = msg
            self.step_ready_pushes()

    def episode_observations(self):
        return [(key, msg) for key, msg in self.observations.items() if msg.episode == self.episode]

    def step_ready_pushes(self):
        """Start the episode at its first observation (a late joiner: at its newest),
        then step the LSTM for each pending push (in order) whose inputs have all arrived."""
        seen = self.episode_observations()
        if self.estimator is None or not seen:
            return
        first_key, first = seen[0]
        joined_late = first_key != self.episode_start
        newest_key, newest = seen[-1]
        if self.start_key is None or (joined_late and self.steps == 0 and newest_key > self.start_key):
            start_key, start = (newest_key, newest) if joined_late else (first_key, first)
            self.start_key, self.steps = start_key, 0
            self.estimator.reset((start.vcom.x, start.vcom.y))
            self.publish(start.header.stamp)
            if joined_late:
                self.get_logger().info(f'joined the episode late: PCOM estimate starts at image '
                                       f'{start_key[0]}.{start_key[1]:09d}')
        while self.pending:
            after_key, push = next(iter(self.pending.items()))
            if after_key <= self.start_key:
                del self.pending[after_key]     # a push from before the start: its outcome is in it
                continue
            before_key = stamp_key(push.before_stamp)
            before, after = self.observations.get(before_key), self.observations.get(after_key)
            contact = self.contacts.get(before_key)
            if before is None or after is None or contact is None:
                return
            del self.pending[after_key]
            self.contacts.pop(before_key, None)
            self.steps += 1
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
