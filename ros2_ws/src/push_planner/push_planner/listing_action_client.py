"""An rclpy ActionClient that knows a goal is accepted even when the accept reply is lost.

rmw_fastrtps drops a reply to a client whose reply reader the server has not matched yet
(push_common.qos: REPLY_LOST_AFTER), right after discovery on a busy machine. The goal
was accepted all the same, and the server lists it in its status array. rclpy's client
already takes and decodes every status array; a second subscription to the same topic
decoded each one again. The arrays are long: a server lists every goal whose result it still keeps
(the sim keeps them `EXECUTE_PUSH_RESULT_KEPT`), and it publishes one on every state
change, three per push. Decoding them twice was the largest part of the planner's
graph overhead (docs/results/experiments/status_array_cost.md).
"""
from __future__ import annotations

import collections
import time
import uuid

from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from unique_identifier_msgs.msg import UUID

from push_common.qos import ACCEPT_REPLY_GRACE


class NoAcceptReply(TimeoutError):
    """Neither an accept (or reject) reply nor the server's listing of the goal came."""


class ListingActionClient(ActionClient):
    """ActionClient + `listed_since(goal_id)`, when the server first listed that goal,
    `status_of(goal_id)`, its latest listed status, and `send_goal_until_accepted`,
    which takes a listing without a reply as accepted."""

    def __init__(self, node, action_type, action_name, remember=200, **kwargs):
        super().__init__(node, action_type, action_name, **kwargs)
        self._first_listed = collections.OrderedDict()   # goal id bytes -> time.monotonic()
        self._latest_status = {}                         # goal id bytes -> GoalStatus.status
        self._remember = remember

    async def execute(self, taken_data):
        # Called by the executor that spins this client with what take_data took; the
        # status array is already decoded here, once, for rclpy's own bookkeeping too.
        if 'status' in taken_data:
            now = time.monotonic()
            for status in taken_data['status'].status_list:
                key = bytes(status.goal_info.goal_id.uuid)
                if key not in self._first_listed:
                    self._first_listed[key] = now
                    if len(self._first_listed) > self._remember:
                        self._latest_status.pop(self._first_listed.popitem(last=False)[0], None)
                self._latest_status[key] = status.status
        await super().execute(taken_data)

    def listed_since(self, goal_id: bytes):
        """time.monotonic() when the server first listed `goal_id`, or None if it has not."""
        return self._first_listed.get(bytes(goal_id))

    def status_of(self, goal_id: bytes):
        """The goal's latest status in the server's listing (action_msgs GoalStatus), or
        None if it has not been listed."""
        return self._latest_status.get(bytes(goal_id))

    def send_goal_until_accepted(self, executor, goal, timeout, grace=ACCEPT_REPLY_GRACE,
                                 interrupted=lambda: False, feedback_callback=None):
        """Send `goal`, spin `executor` (the one this client is on) until the server
        answers, and return (ClientGoalHandle, reply_lost).

        The server sends its reply before the status array that lists the goal; when the
        goal has been listed for `grace` seconds and no reply came, the reply is taken as
        lost and the handle is made here (accepted: a server lists only accepted goals).
        The goal is never resent. Raises NoAcceptReply after `timeout` seconds, or as soon
        as `interrupted()` is true (a stopping node)."""
        goal_id = UUID(uuid=list(uuid.uuid4().bytes))
        key = bytes(goal_id.uuid)
        future = self.send_goal_async(goal, feedback_callback=feedback_callback, goal_uuid=goal_id)
        deadline = time.monotonic() + timeout

        def listed_long_enough():
            listed = self.listed_since(key)
            return listed is not None and time.monotonic() - listed >= grace

        while (not future.done() and not listed_long_enough() and time.monotonic() < deadline
               and not interrupted()):
            executor.spin_once(timeout_sec=min(0.05, grace))
        if future.done():
            return future.result(), False
        if listed_long_enough():
            accepted = self._action_type.Impl.SendGoalService.Response(accepted=True)
            return ClientGoalHandle(self, goal_id, accepted), True
        if interrupted():
            raise NoAcceptReply(f'stopped waiting for an answer from {self._action_name}')
        raise NoAcceptReply(f'no answer from {self._action_name} within {timeout:g} s')
