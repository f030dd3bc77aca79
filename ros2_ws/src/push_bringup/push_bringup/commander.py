"""PushCommander: a blocking Python client of the pushing graph, in the manner of
nav2_simple_commander's BasicNavigator.

    from push_bringup.commander import PushCommander, pose_goal

    with PushCommander() as commander:
        commander.wait_until_ready()
        commander.reset(shape='object3', x=0.0, y=0.0, yaw=0.3)
        result = commander.push_to_pose(pose_goal((0.06, 0.0), rotation=3.14),
                                        feedback=lambda f: print(f.stage, f.step, f.position_error))
        print(result.success, result.message)

Every wait is bounded and says what did not come: CommanderError (TimeoutError) when a
service or goal does not answer in time, GoalRejected when the planner refuses a goal,
ServerLost when the push_to_pose server leaves the graph while a goal runs (a killed
planner: its DDS participant is dropped when its lease runs out, 20 s with Fast DDS's
defaults, plus `lost_after`), instead of waiting for a result that cannot come.

A reply lost at start-up is recovered: rmw_fastrtps serves a request that arrives
before the server has matched this client's reply reader, waits 100 ms for that match
and then drops the reply ("client will not receive response"); right after discovery
on a busy machine that happens (the test suite saw it about once in 2,800 tests). The
request itself was served, so after REPLY_LOST_AFTER seconds without a reply a reset is
sent again (the scene is made twice; the second episode is the current one), and a
goal is taken as accepted once the server's status lists its id.
"""
import math
import time
import uuid

from push_common import protocol
from push_common.qos import REPLY_LOST_AFTER
from push_msgs.action import PushToPose
from push_msgs.srv import ResetScene


class CommanderError(TimeoutError):
    """A bounded wait of the commander ran out."""


class GoalRejected(RuntimeError):
    """The planner did not accept the goal (another goal runs)."""


class ServerLost(RuntimeError):
    """The push_to_pose action server left the graph while a goal ran."""


def pose_goal(target_xy, rotation=math.pi, mode=PushToPose.Goal.MODE_FULL,
              position_tolerance=protocol.POSITION_TOLERANCE, orientation_tolerance=protocol.ORIENTATION_TOLERANCE,
              max_steps=protocol.MAX_STEPS, num_samples=protocol.NUM_SAMPLES,
              configuration=PushToPose.Goal.CONFIG_PROPOSED, seed=0):
    """A GOAL_POSE goal: move the VCOM to target_xy [m, table] and rotate by `rotation` [rad];
    tolerances, pushes and samples default to the paper's (push_common.protocol)."""
    goal = PushToPose.Goal(goal_type=PushToPose.Goal.GOAL_POSE, mode=mode, target_rotation=float(rotation),
                           position_tolerance=position_tolerance, orientation_tolerance=orientation_tolerance,
                           max_steps=max_steps, num_samples=num_samples, configuration=configuration, seed=seed)
    goal.target_position.x, goal.target_position.y = (float(v) for v in target_xy)
    return goal


class PushCommander:
    """An rclpy context and node of its own; reset scenes and run push_to_pose goals."""

    def __init__(self, node_name='push_commander', lost_after=5.0):
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor
        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(node_name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lost_after = float(lost_after)
        self.reset_client = self.node.create_client(ResetScene, '/sim/reset')
        self.goal_client = ActionClient(self.node, PushToPose, '/push_to_pose')
        self._goal_handle = None
        # The server's goal statuses, to see a goal accepted when its reply was lost.
        from action_msgs.msg import GoalStatusArray
        from rclpy.qos import qos_profile_action_status_default
        self._listed_goals = set()
        self.node.create_subscription(
            GoalStatusArray, '/push_to_pose/_action/status',
            lambda msg: self._listed_goals.update(bytes(s.goal_info.goal_id.uuid) for s in msg.status_list),
            qos_profile_action_status_default)

    # ------------------------------------------------------------- spinning
    def spin_until(self, predicate, timeout):
        """Spin until predicate() is true or `timeout` s passed; return predicate()."""
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(deadline - time.monotonic(), 0.0)))
        return predicate()

    def _result_of(self, future, timeout, what):
        if not self.spin_until(future.done, timeout):
            raise CommanderError(f'{what}: no answer within {timeout:g} s')
        return future.result()

    # ---------------------------------------------------------------- graph
    def graph_ready(self):
        """The sim's reset service, the planner's action, the PPE's /pcom and perception's
        observations are all in the graph."""
        return (self.reset_client.service_is_ready() and self.goal_client.server_is_ready()
                and self.node.count_publishers('/pcom') > 0
                and self.node.count_publishers('/perception/observation') > 0)

    def subscribed(self, node_name, topics):
        """Does the graph show node `node_name` subscribed to every topic of `topics`?"""
        return all(any(info.node_name == node_name for info in self.node.get_subscriptions_info_by_topic(topic))
                   for topic in topics)

    def wait_until_ready(self, timeout=60.0):
        if not self.spin_until(self.graph_ready, timeout):
            missing = [name for name, ready in (
                ('/sim/reset', self.reset_client.service_is_ready()),
                ('/push_to_pose', self.goal_client.server_is_ready()),
                ('/pcom (PPE)', self.node.count_publishers('/pcom') > 0),
                ('/perception/observation', self.node.count_publishers('/perception/observation') > 0)) if not ready]
            raise CommanderError(f'the graph is not up after {timeout:g} s: no {", ".join(missing)}')

    # ---------------------------------------------------------------- calls
    def reset(self, timeout=30.0, **fields):
        """Call /sim/reset with ResetScene fields; returns the response (check .success).
        A reply lost at start-up (module docstring) is asked for again by a second reset."""
        deadline = time.monotonic() + timeout
        if not self.spin_until(self.reset_client.service_is_ready, timeout):
            raise CommanderError(f'/sim/reset: no service within {timeout:g} s (is the sim running?)')
        while True:
            future = self.reset_client.call_async(ResetScene.Request(**fields))
            remaining = deadline - time.monotonic()
            if self.spin_until(future.done, min(REPLY_LOST_AFTER, max(remaining, 0.0))):
                return future.result()
            self.reset_client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise CommanderError(f'/sim/reset: no answer within {timeout:g} s')
            self.node.get_logger().warning(f'/sim/reset: no reply in {REPLY_LOST_AFTER:g} s, taken as lost; '
                                           'resetting again')

    def send_goal(self, goal, feedback=None, timeout=30.0):
        """Send a goal and return its handle once accepted (GoalRejected otherwise)."""
        if not self.spin_until(self.goal_client.server_is_ready, timeout):
            raise CommanderError(f'/push_to_pose: no action server within {timeout:g} s (is the planner running? '
                                 'it serves once it has the camera model and sees /execute_push and /perception/observation)')
        from rclpy.action.client import ClientGoalHandle
        from unique_identifier_msgs.msg import UUID
        callback = (lambda message: feedback(message.feedback)) if feedback else None
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        future = self.goal_client.send_goal_async(goal, feedback_callback=callback, goal_uuid=goal_id)
        sent = time.monotonic()

        def answered_or_listed():
            return future.done() or (time.monotonic() - sent >= REPLY_LOST_AFTER
                                     and bytes(goal_id.uuid) in self._listed_goals)
        if not self.spin_until(answered_or_listed, timeout):
            raise CommanderError(f'/push_to_pose goal: no answer within {timeout:g} s')
        if future.done():
            handle = future.result()
        else:       # accepted (the server lists it), its reply lost: a handle of our own
            self.node.get_logger().warning('/push_to_pose: the goal reply was lost; the server lists the goal, '
                                           'so it was accepted')
            handle = ClientGoalHandle(self.goal_client, goal_id,
                                      PushToPose.Impl.SendGoalService.Response(accepted=True))
        if not handle.accepted:
            raise GoalRejected('the planner rejected the goal (one goal at a time: cancel the running one first)')
        self._goal_handle = handle
        return handle

    def wait_for_result(self, handle, timeout=None):
        """The goal's result message (PushToPose.Result). Raises ServerLost if the server
        is gone from the graph for `lost_after` s while waiting, CommanderError after
        `timeout` s (None: no limit but the server's presence)."""
        future = handle.get_result_async()
        deadline = None if timeout is None else time.monotonic() + timeout
        gone_since = None
        while not future.done():
            if deadline is not None and time.monotonic() >= deadline:
                raise CommanderError(f'/push_to_pose: no result within {timeout:g} s')
            self.executor.spin_once(timeout_sec=0.1)
            if self.goal_client.server_is_ready():
                gone_since = None
            elif gone_since is None:
                gone_since = time.monotonic()
            elif time.monotonic() - gone_since >= self.lost_after and not future.done():
                raise ServerLost('/push_to_pose: the action server left the graph while the goal ran '
                                 '(was the planner stopped or killed?)')
        self._goal_handle = None
        return future.result().result

    def push_to_pose(self, goal, feedback=None, timeout=None):
        """Send `goal` (see pose_goal), block until it ends, return PushToPose.Result."""
        return self.wait_for_result(self.send_goal(goal, feedback), timeout)

    def cancel(self, timeout=10.0):
        """Cancel the running goal, if any; returns whether a cancel was accepted."""
        if self._goal_handle is None:
            return False
        response = self._result_of(self._goal_handle.cancel_goal_async(), timeout, '/push_to_pose cancel')
        return bool(response.goals_canceling)

    def close(self):
        self.goal_client.destroy()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.close()
