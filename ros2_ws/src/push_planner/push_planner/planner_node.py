"""Planner node: serves the push_to_pose action with the 2-stage planner.

Serves
  /push_to_pose      push_msgs/action/PushToPose, from the moment the camera model is in
                     and /execute_push and /perception/observation are discovered
Uses
  /execute_push      push_msgs/action/ExecutePush (the sim, or a robot driver)
  /perception/observation, /pcom (and /sim/pcom, from the first known-PCOM goal on)
  /camera/camera_info, /camera/pose
Publishes
  /planner/markers   visualization_msgs/MarkerArray: CAP candidates, the chosen push,
                     VCOM and PCOM of each step (table frame)

The episode loop is push_planner.episode.run_episode, the same the in-process
evaluation runs; this node only maps it onto actions and topics.
"""
import math
import threading
import time

from geometry_msgs.msg import Point
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future
from visualization_msgs.msg import Marker, MarkerArray

from push_common.dataclass_parameters import declare_config
from push_common.node_main import run_node
from push_msgs.action import PushToPose
from push_perception.camera_listener import CameraListener
from push_perception.goal_mask import target_of_goal_mask
from push_perception.messages import mask_from_image
from push_planner.episode import EpisodeAborted, Goal, Mode, Stage, run_episode
from push_planner.goal_thread import GoalThread
from push_planner.graph_environment import GraphEnvironment
from push_planner.models.bundle import load_bundle
from push_planner.pcom_estimator import WARM_UP_CAMERA
from push_planner.planner import Configuration, PlannerConfig, TwoStagePlanner
from push_planner.torch_threads import declare_torch_threads

GOAL_STOP_TIMEOUT = 5.0   # [s] longest wait for the running goal when the node stops


def goal_from_request(request, target_xy, target_rotation):
    return Goal(target_xy=target_xy, target_rotation=target_rotation, mode=Mode(request.mode),
                position_tolerance=request.position_tolerance, orientation_tolerance=request.orientation_tolerance,
                max_steps=int(request.max_steps), num_samples=int(request.num_samples),
                configuration=Configuration(request.configuration))


class PlannerNode(Node):

    def __init__(self):
        super().__init__('planner')
        self.declare_parameter('weights_dir', '', ParameterDescriptor(
            description='directory with cap.pt, fde.pt, ppe.pt; empty = the shipped weights'))
        self.declare_parameter('push_timeout', 30.0, ParameterDescriptor(
            description='[s] longest wait for execute_push to answer'))
        self.declare_parameter('observation_timeout', 10.0, ParameterDescriptor(
            description='[s] longest wait for the observation of a post-push image'))
        self.declare_parameter('pcom_timeout', 10.0, ParameterDescriptor(
            description='[s] longest wait for /pcom of a post-push image'))
        self.declare_parameter('seed', 0, ParameterDescriptor(
            description='seed of CAP sampling; goal k of this node uses seed + k'))
        self.declare_parameter('wait_for_pcom', True, ParameterDescriptor(
            description='serve /push_to_pose only once a first /pcom has come (then the PPE has found the '
                        'sim and perception); false to run without a PPE (known-PCOM and VCOM goals only)',
            read_only=True))
        # Every tuned constant of the planner, as read-only parameters planner.<field>.
        self.config = declare_config(self, PlannerConfig, 'planner')
        declare_torch_threads(self)
        self.bundle = load_bundle(self.get_parameter('weights_dir').value or None)
        self.plane_z = float(self.bundle.crop_config['plane_z'])
        # A process's first torch calls (kernel choice, allocations) take 15-50 ms on a
        # quiet machine and once took 7 s under the test suite's load, after a restart,
        # inside the camera callback, while a goal waited for the camera and gave up. Paid
        # here, before the node has any endpoint, with a nominal camera (the models' input
        # sizes do not depend on it), they never count against a goal's wait.
        # In the thread that will run the goals: torch's first calls are per thread too.
        self.goal_thread = GoalThread('push_to_pose goals')
        seconds = self.goal_thread.submit(TwoStagePlanner(self.bundle, WARM_UP_CAMERA, self.config).warm_up).result()
        self.get_logger().info(f'models warmed up in {seconds * 1e3:.0f} ms')
        self.camera = None
        self.planner = None
        self.goals_served = 0
        self.table_half_size = self.config.table_half_size
        group = ReentrantCallbackGroup()
        self.camera_listener = CameraListener(self, self.on_camera, callback_group=group)
        self.marker_pub = self.create_publisher(MarkerArray, '/planner/markers', 10)
        self.environment = GraphEnvironment(
            self, lambda: self.camera, self.plane_z,
            push_timeout=self.get_parameter('push_timeout').value,
            observation_timeout=self.get_parameter('observation_timeout').value,
            pcom_timeout=self.get_parameter('pcom_timeout').value,
            wait_for_pcom=self.get_parameter('wait_for_pcom').value)
        # One robot, one goal at a time: a goal that arrives while one runs is rejected
        # (the client's send_goal sees accepted = False); cancel the running one first.
        self.busy = threading.Lock()
        # A goal runs in the goal thread (execute); its end wakes the executor.
        self.goal_finished = self.create_guard_condition(lambda: None, callback_group=group)
        self.callback_group = group
        # The action is served once the camera model is in and the executor's server and
        # perception's observations are discovered (serve_when_ready), so that a client
        # that waits for the server (wait_for_server, PushCommander) also waits for them:
        # in a fresh graph DDS discovery alone can take seconds, and a first goal sent
        # before had waited for it inside its first push (docs/contracts.md).
        self.server = None
        self.next_waiting_log = time.monotonic() + 10.0   # the first say after 10 s
        self.readiness_timer = self.create_timer(0.05, self.serve_when_ready, callback_group=group)
        self.get_logger().info('waiting for the camera model (/camera/camera_info, /camera/pose), '
                               '/execute_push and /perception/observation before serving /push_to_pose')

    # -------------------------------------------------------------- camera
    def on_camera(self, camera):
        # No second warm-up here: the constructor's covered torch's first calls.
        self.camera, self.planner = camera, TwoStagePlanner(self.bundle, camera, self.config)
        self.get_logger().info('camera model in')
        self.serve_when_ready()

    def serve_when_ready(self):
        if self.server is not None:
            return
        missing = (['the camera model'] if self.camera is None else []) + self.environment.missing_endpoints()
        if missing:
            if time.monotonic() >= self.next_waiting_log:   # say it now and then, not at 20 Hz
                self.next_waiting_log = time.monotonic() + 10.0
                self.get_logger().info(f'not serving /push_to_pose yet: waiting for {", ".join(missing)}')
            return
        self.readiness_timer.cancel()
        self.server = ActionServer(
            self, PushToPose, '/push_to_pose', execute_callback=self.execute,
            goal_callback=self.on_goal, cancel_callback=lambda goal: CancelResponse.ACCEPT,
            callback_group=self.callback_group, result_timeout=120)   # results kept 2 min, not rclpy's 15
        self.get_logger().info('planner node up')

    # --------------------------------------------------------------- goals
    def on_goal(self, goal):
        if not self.busy.acquire(blocking=False):
            self.get_logger().warning('goal rejected: another goal is running (one goal at a time; cancel it '
                                      'first)')
            return GoalResponse.REJECT
        if goal.configuration == PushToPose.Goal.CONFIG_KNOWN_PCOM:
            self.environment.track_true_pcom()   # here, in the executor's thread
        return GoalResponse.ACCEPT

    async def execute(self, goal_handle):
        # The goal blocks for its whole episode (pushes, waits for observations), so it
        # runs in the goal thread (GoalThread) while the node's single-threaded executor goes on
        # serving its observations, /pcom, cancels and goals to reject. Not rclpy's
        # MultiThreadedExecutor: it re-submits a callback that is ready but not yet
        # started on every turn of its loop, and while the goal held one of its threads
        # that loop ran hundreds of turns a second and queued thousands of copies of one
        # callback, delaying the planner's messages by up to seconds
        # (docs/results/experiments/latency_stalls.md).
        result = Future()

        def run():
            try:
                result.set_result(self.run_goal(goal_handle))
            except BaseException as error:   # the executor re-raises it, as from a callback
                result.set_exception(error)
            finally:
                self.busy.release()
                self.goal_finished.trigger()

        self.goal_thread.submit(run)
        # rclpy resumes this coroutine each time its executor wakes; the guard makes sure
        # it wakes once the goal's thread is done.
        return await result

    def resolve_target(self, request, observation):
        """(target_xy, target_rotation) of a pose goal, or of a mask goal by registration."""
        if request.goal_type == PushToPose.Goal.GOAL_MASK:
            return target_of_goal_mask(mask_from_image(request.target_mask), observation, self.camera, self.plane_z)
        if request.goal_type != PushToPose.Goal.GOAL_POSE:
            raise ValueError(f'goal_type: {request.goal_type}, allowed GOAL_POSE (0) or GOAL_MASK (1)')
        return (request.target_position.x, request.target_position.y), request.target_rotation

    def run_goal(self, goal_handle):
        request = goal_handle.request
        result = PushToPose.Result()
        seed = request.seed or self.get_parameter('seed').value + self.goals_served
        self.goals_served += 1
        try:
            for name in ('mode', 'configuration'):
                allowed = Mode if name == 'mode' else Configuration
                if getattr(request, name) not in set(allowed):
                    raise ValueError(f'{name}: {getattr(request, name)}, allowed {[int(v) for v in allowed]}')
            self.environment.need_pcom = Configuration(request.configuration) in (
                Configuration.PROPOSED, Configuration.NO_FDE)
            if request.goal_type == PushToPose.Goal.GOAL_POSE:   # check what can be checked at once
                goal_from_request(request, (request.target_position.x, request.target_position.y),
                                  request.target_rotation).validate(self.table_half_size)
            start = self.environment.start()
            target_xy, rotation = self.resolve_target(request, start)
            goal = goal_from_request(request, target_xy, rotation)
            goal.validate(self.table_half_size)
        except (ValueError, EpisodeAborted) as error:
            result.message = f'goal rejected: {error}'
            self.get_logger().warning(result.message)
            goal_handle.abort()
            return result

        def on_step(record):
            feedback = PushToPose.Feedback(stage=int(record.stage), step=record.step,
                                           position_error=record.position_error,
                                           orientation_error=record.orientation_error,
                                           contour_offset=record.contour_offset)
            feedback.pcom.x, feedback.pcom.y = record.pcom
            feedback.push.start.x, feedback.push.start.y = record.start
            feedback.push.end.x, feedback.push.end.y = record.end
            goal_handle.publish_feedback(feedback)
            self.publish_markers(record)
            self.get_logger().info(
                f'{Stage(record.stage).name.lower()} step {record.step}: position error '
                f'{record.position_error * 100:.1f} cm, orientation error {math.degrees(record.orientation_error):.1f} deg')

        def should_stop():
            if self.environment.closing.is_set():
                return 'the planner node is shutting down'
            return 'cancelled' if goal_handle.is_cancel_requested else None

        episode = run_episode(self.environment, self.planner, goal, seed=seed, on_step=on_step,
                              should_stop=should_stop)
        result.success = episode.success
        result.stage1_steps, result.stage2_steps = episode.stage1_steps, episode.stage2_steps
        result.final_position_error, result.final_orientation_error = episode.position_error, episode.orientation_error
        result.message = episode.message
        self.get_logger().info(f'goal finished: {episode.message}')
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif episode.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    # ------------------------------------------------------------ stopping
    def before_shutdown(self):
        """Called by run_node once the node stops spinning: abort the running goal (its
        waits end at once) and join the goal thread, so that no thread of ours is in
        rclpy or torch when the interpreter exits. The goal's client hears nothing more
        (the executor no longer spins): it sees the server leave, as after a kill."""
        self.environment.close()
        if not self.goal_thread.stop(timeout=GOAL_STOP_TIMEOUT):
            self.get_logger().warning(f'the running goal did not stop within {GOAL_STOP_TIMEOUT:g} s')

    # ------------------------------------------------------------- markers
    def publish_markers(self, record):
        # Built only for a subscriber (a viewer, a recorder): with its 150 candidate lines it
        # is the planner's largest message, and it is built between two pushes.
        if self.marker_pub.get_subscription_count() == 0:
            return
        stamp = self.get_clock().now().to_msg()
        markers = MarkerArray()

        def marker(ns, kind, rgba, scale):
            m = Marker(ns=ns, id=0, type=kind, action=Marker.ADD)
            m.header.frame_id, m.header.stamp = 'table', stamp
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = scale
            m.color.r, m.color.g, m.color.b, m.color.a = rgba
            markers.markers.append(m)
            return m

        decision = record.decision
        candidates = marker('candidates', Marker.LINE_LIST, (0.3, 0.5, 1.0, 0.5), (0.001, 0, 0))
        if decision is not None and decision.candidates is not None:
            for action in decision.candidates:
                candidates.points += [Point(x=float(action[0]), y=float(action[1])),
                                      Point(x=float(action[2]), y=float(action[3]))]
        chosen = marker('chosen_push', Marker.ARROW, (0.0, 0.8, 0.0, 1.0), (0.004, 0.008, 0.01))
        chosen.points = [Point(x=float(record.start[0]), y=float(record.start[1])),
                         Point(x=float(record.end[0]), y=float(record.end[1]))]
        vcom = self.environment.observation().features.vcom
        for ns, xy, rgba in (('vcom', vcom, (1.0, 1.0, 0.0, 1.0)), ('pcom', record.pcom, (1.0, 0.0, 1.0, 1.0))):
            dot = marker(ns, Marker.SPHERE, rgba, (0.008, 0.008, 0.008))
            dot.pose.position.x, dot.pose.position.y = float(xy[0]), float(xy[1])
        self.marker_pub.publish(markers)


def main(args=None):
    # The default single-threaded executor; goals run in the node's goal thread (execute).
    run_node(PlannerNode, args)


if __name__ == '__main__':
    main()
