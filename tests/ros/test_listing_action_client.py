"""ListingActionClient: a goal whose accept reply is lost is taken as accepted once the
server lists it, and its result is still fetched through the handle made for it."""
import time

import pytest
import rclpy
from rclpy.action import ActionServer
from rclpy.executors import SingleThreadedExecutor

from push_msgs.action import ExecutePush
from push_planner.listing_action_client import ListingActionClient, NoAcceptReply
from ros_helpers import spin_in_background


class LosingAcceptReplies(ListingActionClient):
    """Drops every goal (accept) reply it takes, as rmw_fastrtps drops one sent before the
    server has matched the client's reply reader."""

    async def execute(self, taken_data):
        taken_data.pop('goal', None)
        await super().execute(taken_data)


@pytest.fixture
def ros():
    context = rclpy.Context()
    rclpy.init(context=context)
    server_node = rclpy.create_node('listing_test_server', context=context)
    executed = []

    def execute(goal_handle):
        executed.append(goal_handle.goal_id.uuid.tobytes())
        goal_handle.succeed()
        return ExecutePush.Result(success=True, message='pushed')

    server = ActionServer(server_node, ExecutePush, '/listing_test_push', execute_callback=execute)
    server_executor = SingleThreadedExecutor(context=context)
    server_executor.add_node(server_node)

    spinner = spin_in_background(server_executor)
    client_node = rclpy.create_node('listing_test_client', context=context)
    client_executor = SingleThreadedExecutor(context=context)
    client_executor.add_node(client_node)
    yield context, client_node, client_executor, executed
    server.destroy()
    rclpy.try_shutdown(context=context)
    spinner.join(timeout=10)
    server_executor.shutdown(timeout_sec=5)
    client_executor.shutdown(timeout_sec=5)


def result_of(handle, executor, timeout=10.0):
    future = handle.get_result_async()
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert future.done(), 'no result'
    return future.result().result


def a_client(cls, node, **kwargs):
    client = cls(node, ExecutePush, '/listing_test_push', **kwargs)
    assert client.wait_for_server(timeout_sec=30), 'the test server was not discovered'
    return client


def test_an_answered_goal_is_accepted_by_its_reply_and_listed(ros):
    _, node, executor, executed = ros
    client = a_client(ListingActionClient, node)
    handle, reply_lost = client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=30)
    assert (handle.accepted, reply_lost) == (True, False)
    assert result_of(handle, executor).message == 'pushed'
    assert executed == [bytes(handle.goal_id.uuid)]
    assert client.listed_since(bytes(handle.goal_id.uuid)) is not None


def test_a_goal_whose_reply_is_lost_is_accepted_once_listed_and_its_result_comes(ros):
    _, node, executor, executed = ros
    client = a_client(LosingAcceptReplies, node)
    sent = time.monotonic()
    handle, reply_lost = client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=30, grace=0.2)
    key = bytes(handle.goal_id.uuid)
    assert (handle.accepted, reply_lost) == (True, True)
    listed = client.listed_since(key)
    assert sent < listed and time.monotonic() - listed >= 0.2
    assert executed == [key]          # run once, never resent
    assert result_of(handle, executor).message == 'pushed'


def test_no_answer_and_no_listing_is_an_error_naming_the_action(ros):
    context, node, executor, _ = ros
    client = ListingActionClient(node, ExecutePush, '/listing_test_nobody')
    with pytest.raises(NoAcceptReply, match='no answer from /listing_test_nobody within 0.5 s'):
        client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=0.5)


def test_it_remembers_only_the_newest_listed_goals(ros):
    _, node, executor, _ = ros
    client = a_client(ListingActionClient, node, remember=2)
    keys = []
    for _ in range(4):
        handle, _ = client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=30)
        result_of(handle, executor)
        keys.append(bytes(handle.goal_id.uuid))
    # The status array that lists the last goal as done may still be on its way.
    deadline = time.monotonic() + 10
    while client.listed_since(keys[-1]) is None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert [client.listed_since(key) is not None for key in keys] == [False, False, True, True]


def test_the_latest_listed_status_of_a_goal_is_kept(ros):
    _, node, executor, _ = ros
    client = a_client(ListingActionClient, node)
    handle, _ = client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=30)
    result_of(handle, executor)
    key = bytes(handle.goal_id.uuid)
    deadline = time.monotonic() + 10
    while client.status_of(key) != 4 and time.monotonic() < deadline:    # the array after the result may lag
        executor.spin_once(timeout_sec=0.05)
    assert client.status_of(key) == 4          # GoalStatus.STATUS_SUCCEEDED
    assert client.status_of(b'\0' * 16) is None


class LosingTheFirstResultReply(ListingActionClient):
    """Drops the first result reply it takes, as a reply to a fresh participant can be."""
    dropped = 0

    async def execute(self, taken_data):
        if 'result' in taken_data and not self.dropped:
            self.dropped += 1
            taken_data.pop('result')
        await super().execute(taken_data)


def test_the_cli_asks_for_a_result_again_once_the_goal_is_listed_as_ended(ros):
    """`ros2 action send_goal` (push_bringup.ros2cli_verbs): a result reply lost is asked
    for again REPLY_LOST_AFTER s after the server listed the goal as ended."""
    from types import SimpleNamespace
    from push_bringup.ros2cli_verbs import _goal_result
    from push_common.qos import REPLY_LOST_AFTER
    _, node, executor, _ = ros
    client = a_client(LosingTheFirstResultReply, node)
    handle, _ = client.send_goal_until_accepted(executor, ExecutePush.Goal(), timeout=30)
    started = time.monotonic()
    future = _goal_result(SimpleNamespace(executor=executor), client, handle)
    assert client.dropped == 1 and future.result().result.message == 'pushed'
    assert time.monotonic() - started >= REPLY_LOST_AFTER
