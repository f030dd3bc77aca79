"""Sim node: the PyBullet pushing world behind ROS 2 topics, an action and a service.

Publishes
  /camera/image_raw    sensor_msgs/Image (rgb8), after every reset and push, and at
                       `publish_rate` and to each new subscriber (re-sent with the
                       stamp of the scene it shows)
  /camera/camera_info  sensor_msgs/CameraInfo, transient local; re-sent with every
                       reset and with the stream, at most once a second (below)
  /camera/pose         geometry_msgs/PoseStamped of the optical frame in `table`,
                       transient local (the wheel install has no tf2); re-sent likewise
  /sim/object_pose     geometry_msgs/PoseStamped, ground truth (evaluation and recording only), transient local
  /sim/pcom            geometry_msgs/PointStamped, ground truth PCOM in `table` (idem), transient local
  /push/episode         push_msgs/Episode, transient local
  /push/executed       push_msgs/ExecutedPush
  /clock               rosgraph_msgs/Clock, if `publish_clock`
Serves
  /execute_push        push_msgs/action/ExecutePush (no feedback: a push is simulated in
                       milliseconds, and the result says it is done)
  /sim/reset           push_msgs/srv/ResetScene

Stamps are simulated time: a clock that only advances while Bullet steps, kept across
episodes so that stamps never go backwards. It starts at the wall-clock second the node
started, and episode ids at that second too (then +1 per reset): a restarted sim never
reuses an episode id of the one before, so perception, the PPE and the planner (which
key their per-episode state on the id and their messages on the stamp) start afresh.
"""
import math
import time

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point32, PointStamped, PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, GoalResponse
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image

from push_common.dataclass_parameters import declare_config
from push_common.qos import EVENTS, EXECUTE_PUSH_RESULT_KEPT, LATCHED, STATE, STREAM
from push_common.node_main import run_node
from push_msgs.action import ExecutePush
from push_msgs.msg import Episode, ExecutedPush
from push_msgs.srv import ResetScene
from push_sim import request_fields, scenes, shapes
from push_sim.world import PushWorld, WorldConfig

TABLE_FRAME = 'table'
CAMERA_FRAME = 'overhead_camera_optical'
CAMERA_MODEL_RESEND_PERIOD = 1.0   # [s] shortest gap between two stream-tick re-sends



def stamp_of(seconds):
    """builtin_interfaces/Time of a time in seconds."""
    nanoseconds = int(round(seconds * 1e9))
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def yaw_quaternion(yaw):
    """(x, y, z, w) of a rotation by yaw about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


class SimNode(Node):

    def __init__(self):
        super().__init__('sim')
        self.declare_parameter('publish_rate', 2.0, ParameterDescriptor(
            description='[Hz] rate at which the last image is re-published; 0 = only after resets and pushes'))
        self.declare_parameter('publish_clock', False, ParameterDescriptor(
            description='publish simulated time on /clock'))
        self.declare_parameter('initial_shape', 'object1', ParameterDescriptor(
            description='shape spawned at start-up at the table centre; "" = empty table'))
        # The simulated world: every WorldConfig field is a read-only parameter
        # world.<field>, described and ranged from the dataclass (a bad one stops the node).
        self.world_config = declare_config(self, WorldConfig, 'world')
        self.world = PushWorld(self.world_config)
        started = int(time.time())
        self.clock_offset = float(started)  # start + simulated seconds of the episodes before this one
        self.episode = started % 2**31      # the first reset makes it start + 1
        self.episode_active = False
        self.last_image = None
        self.last_image_stamp = stamp_of(0.0)

        # A subscriber that joins after the last frame would wait for the next push (there
        # is no re-send at publish_rate 0): each new one is sent the current frame.
        self.image_pub = self.create_publisher(
            Image, '/camera/image_raw', STREAM,
            event_callbacks=PublisherEventCallbacks(matched=self.on_image_subscriber_change))
        self.info_pub = self.create_publisher(CameraInfo, '/camera/camera_info', LATCHED)
        self.camera_pose_pub = self.create_publisher(PoseStamped, '/camera/pose', LATCHED)
        # Ground truth is state: the last few latched for late joiners (an evaluator, a
        # restarted planner testing with the known PCOM).
        self.pose_pub = self.create_publisher(PoseStamped, '/sim/object_pose', STATE)
        self.pcom_pub = self.create_publisher(PointStamped, '/sim/pcom', STATE)
        self.episode_pub = self.create_publisher(Episode, '/push/episode', LATCHED)
        self.executed_pub = self.create_publisher(ExecutedPush, '/push/executed', EVENTS)
        self.clock_pub = (self.create_publisher(Clock, '/clock', 10)
                          if self.get_parameter('publish_clock').value else None)
        self.reset_srv = self.create_service(ResetScene, '/sim/reset', self.on_reset)
        # Results are kept EXECUTE_PUSH_RESULT_KEPT (rclpy's default is 900 s): the client
        # asks for a push's result as soon as the push is accepted, and every kept goal is
        # in each of the three status messages a push makes the server send and each
        # client decode.
        self.push_server = ActionServer(
            self, ExecutePush, '/execute_push', execute_callback=self.on_execute_push,
            goal_callback=lambda goal: GoalResponse.ACCEPT, result_timeout=EXECUTE_PUSH_RESULT_KEPT)
        rate = float(self.get_parameter('publish_rate').value)
        if rate > 0:
            self.create_timer(1.0 / rate, self.on_stream_tick)

        self.publish_camera_model()
        initial = self.get_parameter('initial_shape').value
        if initial:
            self.start_episode(lambda: self.world.reset(initial))
        else:
            self.publish_image()
        self.get_logger().info(f'sim node up: {self.world_config.image_size} px camera, initial shape {initial!r}')

    # ------------------------------------------------------------------ time
    def now_sim(self):
        return stamp_of(self.clock_offset + self.world.sim_time)

    # ---------------------------------------------------------------- topics
    def publish_camera_model(self):
        """Publish camera info and pose (latched), again with each reset and with the stream.

        A late joiner gets the latched copy only once DDS discovery has matched it with
        this writer, which took up to 2.3 s for a fresh subscriber here, and then not
        always at once (docs/contracts.md); a re-sent sample reaches every matched reader
        at once, and readers ignore an unchanged model (CameraListener)."""
        intrinsics = self.world.camera_intrinsics()
        info = CameraInfo()
        info.header.frame_id = CAMERA_FRAME
        info.width, info.height = intrinsics['width'], intrinsics['height']
        k = np.asarray(intrinsics['K'], dtype=float)
        info.k = k.reshape(-1).tolist()
        info.p = np.hstack([k, np.zeros((3, 1))]).reshape(-1).tolist()
        info.r = np.eye(3).reshape(-1).tolist()
        info.distortion_model = 'plumb_bob'
        info.d = [0.0] * 5
        self.info_pub.publish(info)
        position, quaternion = self.world.camera_pose()
        pose = PoseStamped()
        pose.header.frame_id = TABLE_FRAME
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = position
        (pose.pose.orientation.x, pose.pose.orientation.y,
         pose.pose.orientation.z, pose.pose.orientation.w) = quaternion
        self.camera_pose_pub.publish(pose)
        self.camera_model_sent = time.monotonic()

    def publish_image(self, rgb=None):
        """Publish a freshly rendered image (or `rgb`) with the current sim stamp."""
        self.send_image(self.image_message(rgb))

    def image_message(self, rgb=None):
        """A freshly rendered image (or `rgb`) as a message with the current sim stamp."""
        rgb = self.world.render() if rgb is None else rgb
        msg = Image()
        msg.header.stamp = self.now_sim()
        msg.header.frame_id = CAMERA_FRAME
        msg.height, msg.width = rgb.shape[:2]
        msg.encoding = 'rgb8'
        msg.step = msg.width * 3
        msg.data = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
        return msg

    def send_image(self, msg):
        self.last_image, self.last_image_stamp = msg, msg.header.stamp
        self.image_pub.publish(msg)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=msg.header.stamp))

    def on_image_subscriber_change(self, status):
        if status.current_count_change > 0:
            self.republish_image()

    def republish_image(self):
        if self.last_image is not None:
            self.image_pub.publish(self.last_image)

    def on_stream_tick(self):
        # The camera model at most once a second: enough for a late joiner, and a 10 Hz
        # stream's recording is not half camera models.
        if time.monotonic() - self.camera_model_sent >= CAMERA_MODEL_RESEND_PERIOD:
            self.publish_camera_model()
        self.republish_image()

    def publish_ground_truth(self):
        if self.world.spawn is None:
            return
        stamp = self.now_sim()
        x, y, yaw = self.world.object_pose()
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, TABLE_FRAME
        pose.pose.position.x, pose.pose.position.y = x, y
        (pose.pose.orientation.x, pose.pose.orientation.y,
         pose.pose.orientation.z, pose.pose.orientation.w) = yaw_quaternion(yaw)
        self.pose_pub.publish(pose)
        pcom = PointStamped()
        pcom.header.stamp, pcom.header.frame_id = stamp, TABLE_FRAME
        pcom.point.x, pcom.point.y = self.world.pcom_world()
        self.pcom_pub.publish(pcom)

    def publish_episode(self, message=''):
        msg = Episode()
        msg.header.stamp, msg.header.frame_id = self.now_sim(), TABLE_FRAME
        msg.id = self.episode
        msg.shape = self.world.spawn.shape_name if self.world.spawn else ''
        msg.active, msg.message = self.episode_active, message
        self.episode_pub.publish(msg)

    # ------------------------------------------------------------- episodes
    def start_episode(self, reset):
        """Run `reset` (a world.reset call); on success announce the new episode."""
        elapsed = self.world.sim_time
        spawn = reset()   # raises ValueError on bad input, leaving the old scene
        # One time step for the reset itself, so every scene has a stamp of its own
        # even after an episode without pushes.
        self.clock_offset += elapsed + self.world.config.time_step
        self.episode += 1
        self.episode_active = True
        self.publish_episode()
        self.publish_camera_model()   # before the scene's first image, which needs it
        self.publish_image()
        self.publish_ground_truth()
        return spawn

    def end_episode(self, message):
        self.episode_active = False
        self.publish_episode(message)
        self.get_logger().warning(f'episode {self.episode} ended: {message}')

    def on_reset(self, request, response):
        try:
            spawn = self.start_episode(lambda: self.reset_world(request))
        except ValueError as error:
            response.success, response.message = False, f'reset rejected: {error}'
            self.get_logger().warning(response.message)
            return response
        response.success = True
        response.shape = spawn.shape_name
        response.polygon.points = [Point32(x=float(px), y=float(py)) for px, py in spawn.polygon]
        response.x, response.y, response.yaw = spawn.pose
        response.pcom_x, response.pcom_y = spawn.pcom_offset
        response.area = spawn.area
        response.episode = self.episode
        response.message = (f'episode {self.episode}: {spawn.shape_name} at '
                            f'({spawn.pose[0]:.3f}, {spawn.pose[1]:.3f}, {math.degrees(spawn.pose[2]):.1f} deg), '
                            f'PCOM offset ({spawn.pcom_offset[0]:.4f}, {spawn.pcom_offset[1]:.4f}) m')
        self.get_logger().info(response.message)
        return response

    def reset_world(self, request):
        """world.reset from a ResetScene request (random pose and PCOM if asked)."""
        if request.shape:
            shape = request.shape
        elif len(request.polygon.points) > 0:
            shape = [(p.x, p.y) for p in request.polygon.points]
        else:
            raise ValueError('shape: give a shipped shape name or a polygon of at least 3 points')
        scale = request.scale if request.scale != 0 else 1.0
        aspect = request.aspect if request.aspect != 0 else 1.0
        for name, value in (('scale', scale), ('aspect', aspect)):
            if not (math.isfinite(value) and 0.2 <= value <= 5.0):
                raise ValueError(f'{name}: must be in [0.2, 5] (or 0 for 1), got {value}')
        friction = request_fields.zero_means_default('friction', request.friction)
        if request.randomize:
            rng = np.random.default_rng(request_fields.check_seed(request.seed))
            polygon = shapes.scaled(shapes.get_shape(shape) if isinstance(shape, str)
                                    else shapes.validate_polygon(shape), scale, aspect)
            pose = scenes.random_pose(polygon, rng)
            pcom = scenes.random_pcom_offset(polygon, rng)
        else:
            pose = (request.x, request.y, request_fields.check_yaw('yaw', request.yaw))
            pcom = (request.pcom_x, request.pcom_y)
        return self.world.reset(shape, scale=scale, aspect=aspect, pose=pose,
                                pcom_offset=pcom, friction=friction)

    # ----------------------------------------------------------------- pushes
    def on_execute_push(self, goal_handle):
        push = goal_handle.request.push
        result = ExecutePush.Result()
        if not self.episode_active:
            goal_handle.abort()
            result.message = 'no active episode: call /sim/reset first'
            self.get_logger().warning(f'push rejected: {result.message}')
            return result
        before_stamp = self.last_image_stamp
        # No progress feedback (a robot driver in the sim's place may send it): the two
        # messages of 0 and 1 said nothing the result does not, and each one woke the
        # planner's push client (docs/results/experiments/fewer_wakes.md).
        try:
            speed = request_fields.zero_means_default('speed', push.speed, ' m/s')
            outcome = self.world.push((push.start.x, push.start.y), (push.end.x, push.end.y), speed=speed)
        except ValueError as error:
            goal_handle.abort()
            result.message = f'push rejected: {error}'
            self.get_logger().warning(result.message)
            return result
        image = self.image_message(outcome.image)
        executed = ExecutedPush()
        executed.header.stamp, executed.header.frame_id = image.header.stamp, TABLE_FRAME
        executed.before_stamp = before_stamp
        executed.episode = self.episode
        executed.push.start.x, executed.push.start.y = outcome.start
        executed.push.end.x, executed.push.end.y = outcome.end
        executed.push.speed = self.world.config.push_speed if speed is None else speed
        executed.touched, executed.fell_off = outcome.touched, outcome.fell_off
        # The push before its image: perception computes the push's contact features
        # (against the contour before it) first, and the PPE has them when the image's
        # mask comes (docs/contracts.md; either order works).
        self.executed_pub.publish(executed)
        self.send_image(image)
        self.publish_ground_truth()
        if outcome.fell_off:
            self.end_episode('the object fell off the table')
        goal_handle.succeed()
        result.success = True
        result.message = 'the object fell off the table; the episode is over' if outcome.fell_off else ''
        result.executed, result.touched, result.fell_off = executed.push, outcome.touched, outcome.fell_off
        if outcome.touched:
            result.contact_travel = outcome.contact_travel
        result.settled_stamp = self.last_image_stamp
        return result

    def destroy_node(self):
        self.push_server.destroy()
        self.world.close()
        super().destroy_node()


def main(args=None):
    run_node(SimNode, args)


if __name__ == '__main__':
    main()
