"""The ROS graph as an episode Environment: pushes through the execute_push action,
observations from perception, PCOM from the PPE node.

Every wait is bounded: a push, the post-push observation and the post-push /pcom must
arrive within their timeouts, else the episode is aborted with a message naming what
did not come. The node must spin in another thread while run_episode blocks (the
planner node runs each goal in a thread of its own). `close()` ends every wait at once
(the running episode is aborted), so that a stopping node can join that thread.
"""
from __future__ import annotations

import math
import threading
import time

import rclpy
from action_msgs.msg import GoalStatus
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from geometry_msgs.msg import PointStamped

from push_common.qos import LATCHED, STATE
from push_msgs.action import ExecutePush
from push_msgs.msg import Episode, ObjectObservation, Push
from push_perception.messages import observation_from_message, stamp_key
from push_planner.episode import EpisodeAborted, Environment, ObjectFellOff, PushRejected
from push_planner.listing_action_client import ListingActionClient, NoAcceptReply




class StampedLatest:
    """Messages by stamp, with a wait for a given stamp (thread-safe)."""

    def __init__(self, keep=50):
        self.keep = keep
        self.messages = {}
        self.order = []
        self.condition = threading.Condition()
        self.closed = False

    def close(self):
        """End every wait now and from now on (they return what they have)."""
        with self.condition:
            self.closed = True
            self.condition.notify_all()

    def add(self, msg):
        key = stamp_key(msg.header.stamp)
        with self.condition:
            if key not in self.messages:
                self.order.append(key)
                if len(self.order) > self.keep:
                    self.messages.pop(self.order.pop(0), None)
            self.messages[key] = msg
            self.condition.notify_all()

    def latest(self):
        with self.condition:
            return self.messages[self.order[-1]] if self.order else None

    def wait_for_at_or_before(self, key, floor, timeout):
        """The message at `key`, or else the newest one in [floor, key]; waits for one."""
        deadline = time.monotonic() + timeout
        with self.condition:
            while True:
                if key in self.messages:
                    return self.messages[key]
                earlier = [k for k in self.messages if floor <= k <= key]
                if earlier:
                    return self.messages[max(earlier)]
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.closed:
                    return None
                self.condition.wait(remaining)

    def wait_for(self, key, timeout, accept=lambda msg: True):
        """The message at `key` once one that `accept`s has come (a later message with
        the same stamp replaces an earlier one); None after `timeout`, or the last one
        if it never was accepted."""
        deadline = time.monotonic() + timeout
        with self.condition:
            while key not in self.messages or not accept(self.messages[key]):
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.closed:
                    return self.messages.get(key)
                self.condition.wait(remaining)
            return self.messages[key]


class GraphEnvironment(Environment):
    """Talks to the sim (or a robot driver), perception and the PPE node."""

    def __init__(self, node, camera_source, plane_z, push_timeout=30.0, observation_timeout=10.0,
                 pcom_timeout=10.0, need_pcom=True, wait_for_pcom=True):
        """`camera_source()` returns the current push_perception CameraModel (or None);
        `wait_for_pcom`: a first /pcom is among what `missing_endpoints` waits for."""
        self.wait_for_pcom = wait_for_pcom
        self.node = node
        self.camera_source = camera_source
        self.plane_z = plane_z
        self.push_timeout, self.observation_timeout, self.pcom_timeout = push_timeout, observation_timeout, pcom_timeout
        self.need_pcom = need_pcom
        group = ReentrantCallbackGroup()
        self.observations = StampedLatest()
        self.pcoms = StampedLatest()
        self.true_pcoms = StampedLatest()
        node.create_subscription(ObjectObservation, '/perception/observation', self.observations.add,
                                 STATE, callback_group=group)
        # Transient local, as their publishers: a planner (re)started mid-episode gets the
        # current estimate and ground truth at once.
        node.create_subscription(PointStamped, '/pcom', self.pcoms.add, STATE, callback_group=group)
        # /sim/pcom only once a goal needs it (track_true_pcom): it comes with every push,
        # and each one woke this node for nothing in the other configurations.
        self.true_pcom_subscription = None
        self.callback_group = group
        self.episode = None
        node.create_subscription(Episode, '/push/episode', self.on_episode, LATCHED, callback_group=group)
        # The action client lives on a node of its own, spun only by the thread that
        # sends the goal: rclpy's ActionClient drops a goal response that arrives (on an
        # executor thread) before send_goal_async has registered its future.
        # use_global_arguments=False: a bare `__node:=NAME` on the command line renames
        # every node of the process, which would make this one a second /NAME. It has no
        # parameters, so no parameter services: each would be one more entity in the wait
        # set that the goal thread builds anew on every spin, several times a push.
        self.client_node = rclpy.create_node(f'{node.get_name()}_push_client', context=node.context,
                                             use_global_arguments=False, start_parameter_services=False)
        self.client_executor = SingleThreadedExecutor(context=node.context)
        self.client_executor.add_node(self.client_node)
        # A push whose accept reply was lost is known to run once the server lists it
        # (listed_since). A push is never resent.
        self.push_client = ListingActionClient(self.client_node, ExecutePush, '/execute_push')
        self.current = None          # (ObjectObservation msg, library Observation)
        self.last_contact_travel = None  # of the last executed push (ExecutePush.Result.contact_travel)
        self.state_key = None        # stamp of the /pcom and /sim/pcom that go with it
        self.closing = threading.Event()

    def close(self):
        """Abort the running episode's wait, whichever it is, and every later one: the
        node is stopping (thread-safe; the episode then ends with EpisodeAborted)."""
        self.closing.set()
        for messages in (self.observations, self.pcoms, self.true_pcoms):
            messages.close()

    def _abort_if_closing(self):
        if self.closing.is_set():
            raise EpisodeAborted('the planner node is shutting down')

    def on_episode(self, msg):
        self.episode = msg

    def track_true_pcom(self):
        """Subscribe to the sim's ground-truth /sim/pcom (the known-PCOM configuration),
        once; call it from the node's executor thread. Its publisher keeps the last
        values for late joiners, so a first goal gets the current one as soon as DDS
        has matched the two (true_pcom waits up to pcom_timeout)."""
        if self.true_pcom_subscription is None:
            self.true_pcom_subscription = self.node.create_subscription(
                PointStamped, '/sim/pcom', self.true_pcoms.add, STATE, callback_group=self.callback_group)

    def missing_endpoints(self):
        """What a goal needs at once that this process has not discovered or received
        yet: the /execute_push server, a /perception/observation publisher and, with
        `wait_for_pcom`, a first /pcom. The PPE publishes one once it has the sim's
        episode and camera model and perception's first observation of it, so its own
        discovery is done too: before, a fresh graph's first goal could wait 1.5 s in
        its first push for a PPE that had found the sim late."""
        missing = []
        if not self.push_client.server_is_ready():
            missing.append('the /execute_push server')
        if self.node.count_publishers('/perception/observation') == 0:
            missing.append('a /perception/observation publisher')
        if self.wait_for_pcom and self.pcoms.latest() is None:
            missing.append('a first /pcom from the PPE')
        return missing

    # ------------------------------------------------------------ helpers
    def _wait_future(self, future, timeout, what):
        # Not executor.spin_until_future_complete: in rclpy 7.1 (jazzy) each of its spins
        # adds a done callback to the future, each of which becomes a task of this
        # executor, so repeated waits cost more and more (a push round trip went from 12 ms
        # to 250 ms over 1,200 pushes, ros2/rclpy#1702); spin_once adds nothing.
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline and not self.closing.is_set():
            self.client_executor.spin_once(timeout_sec=min(0.1, max(deadline - time.monotonic(), 0.0)))
        self._abort_if_closing()
        if not future.done():
            raise EpisodeAborted(f'no answer from {what} within {timeout:.0f} s')
        return future.result()

    def _observation_at(self, key, what):
        # An image that reached a (re)started perception before the latched camera model
        # is observed again, with the same stamp, once the model is in.
        msg = self.observations.wait_for(key, self.observation_timeout,
                                         accept=lambda m: m.status != ObjectObservation.STATUS_NO_CAMERA_INFO)
        self._abort_if_closing()
        if msg is None:
            raise EpisodeAborted(f'no observation of the image {key[0]}.{key[1]:09d} {what} within '
                                 f'{self.observation_timeout:.0f} s (is perception running?)')
        if msg.status != ObjectObservation.STATUS_OK:
            raise EpisodeAborted(f'perception {what}: {msg.message}')
        camera = self.camera_source()
        if camera is None:
            raise EpisodeAborted('no camera info and camera pose received')
        return msg, observation_from_message(msg, camera, self.plane_z)

    def _pcom_at(self, key):
        # Waited for before the push is reported (on_step): a report ahead of its /pcom
        # moved the soak's SIGSTOP of a recorder to the moment its messages arrive, and
        # 4 of 165 stops then stalled the graph's writers for 2.4-2.8 s
        # (docs/results/experiments/fewer_wakes.md).
        if self.need_pcom and self.pcoms.wait_for(key, self.pcom_timeout) is None:
            self._abort_if_closing()
            raise EpisodeAborted(f'no /pcom for the image {key[0]}.{key[1]:09d} within '
                                 f'{self.pcom_timeout:.0f} s (is the PPE node running?)')
        self.state_key = key

    def _episode_floor(self):
        return stamp_key(self.episode.header.stamp) if self.episode is not None else (0, 0)

    def _start_pcom(self, key):
        """At the start of a goal the PCOM estimate is the PPE's newest of this episode up
        to the start image: frames that came without a push (a streaming camera) get no
        /pcom of their own, and the estimate only changes with pushes."""
        if self.need_pcom:
            msg = self.pcoms.wait_for_at_or_before(key, self._episode_floor(), self.pcom_timeout)
            if msg is None:
                self._abort_if_closing()
                raise EpisodeAborted(f'no /pcom of this episode up to the image {key[0]}.{key[1]:09d} within '
                                     f'{self.pcom_timeout:.0f} s (is the PPE node running?)')
            self.state_key = stamp_key(msg.header.stamp)
        else:
            self.state_key = key

    # ---------------------------------------------------------- Environment
    def start(self, timeout=None):
        """Take the latest observation of the current episode as the start (waits for one)."""
        deadline = time.monotonic() + (timeout or self.observation_timeout)
        while time.monotonic() < deadline:
            self._abort_if_closing()
            latest = self.observations.latest()
            if self.episode is not None and not self.episode.active:
                raise EpisodeAborted(f'the episode has ended: {self.episode.message}; reset the scene first')
            if (latest is not None and latest.status == ObjectObservation.STATUS_OK
                    and (self.episode is None or latest.episode == self.episode.id)):
                key = stamp_key(latest.header.stamp)
                self.current = self._observation_at(key, 'at the start')
                self._start_pcom(key)
                return self.current[1]
            self.closing.wait(0.02)
        self._abort_if_closing()
        raise EpisodeAborted('no good observation of the object to start from (is perception running?)')

    def observation(self):
        return self.current[1]

    def execute(self, start, end):
        deadline = time.monotonic() + self.push_timeout
        while (not self.push_client.server_is_ready() and time.monotonic() < deadline
               and not self.closing.is_set()):
            self.client_executor.spin_once(timeout_sec=0.05)
        self._abort_if_closing()
        if not self.push_client.server_is_ready():
            raise EpisodeAborted('the execute_push action server is not available')
        goal = ExecutePush.Goal(push=Push())
        goal.push.start.x, goal.push.start.y = float(start[0]), float(start[1])
        goal.push.end.x, goal.push.end.y = float(end[0]), float(end[1])
        try:
            handle, reply_lost = self.push_client.send_goal_until_accepted(
                self.client_executor, goal, self.push_timeout, interrupted=self.closing.is_set)
        except NoAcceptReply as error:
            self._abort_if_closing()
            raise EpisodeAborted(str(error)) from None
        if reply_lost:
            self.node.get_logger().warning('execute_push: the accept reply was lost; the executor lists the push')
        if not handle.accepted:
            raise EpisodeAborted('execute_push rejected the push')
        response = self._wait_future(handle.get_result_async(), self.push_timeout, 'execute_push')
        if response.status == GoalStatus.STATUS_UNKNOWN:
            # Asked for too late (the server no longer keeps it): the push may have run.
            raise EpisodeAborted('execute_push: the server no longer knows the push; its outcome is unknown')
        result = response.result
        if not result.success:
            raise PushRejected(f'execute_push: {result.message}')
        # ExecutePush: contact_travel -1 = the executor cannot tell.
        self.last_contact_travel = (math.nan if not result.touched else
                                    None if result.contact_travel < 0 else float(result.contact_travel))
        if result.fell_off:
            raise ObjectFellOff('the object fell off the table')
        key = stamp_key(result.settled_stamp)
        self.current = self._observation_at(key, 'after the push')
        self._pcom_at(key)
        return self.current[1]

    def contact_travel(self):
        return self.last_contact_travel

    def estimated_pcom(self):
        msg = self.pcoms.wait_for(self.state_key, self.pcom_timeout)
        if msg is None:
            self._abort_if_closing()
            raise EpisodeAborted('no /pcom for the current observation')
        return msg.point.x, msg.point.y

    def true_pcom(self):
        msg = self.true_pcoms.wait_for_at_or_before(stamp_key(self.current[0].header.stamp), self._episode_floor(),
                                                    self.pcom_timeout)
        if msg is None:
            self._abort_if_closing()
            raise EpisodeAborted('no ground-truth /sim/pcom (KNOWN_PCOM needs the simulator)'
                                 if self.true_pcom_subscription is not None else
                                 'no /sim/pcom subscription: call track_true_pcom() first')
        return msg.point.x, msg.point.y
