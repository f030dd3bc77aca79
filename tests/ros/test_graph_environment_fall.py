"""The planner's GraphEnvironment raises ObjectFellOff when the executor says the push
ended with the object off the table, so the episode (run_episode) flags the fall and the
harness never counts it a success (tests/planner/test_fall_is_a_failure.py covers that
half; tests/ros/test_sim_node.py the sim's half, ExecutePush.Result.fell_off).

A stand-in /execute_push server answers here: the fall is the executor's verdict, and a
stand-in gives it for certain where a pushed PyBullet object only may slide off.
"""

import pytest
import rclpy
from rclpy.action import ActionServer
from rclpy.executors import SingleThreadedExecutor

from push_msgs.action import ExecutePush
from push_planner.episode import ObjectFellOff, PushRejected
from push_planner.graph_environment import GraphEnvironment
from ros_helpers import spin_in_background


@pytest.fixture
def executor_says():
    """Start a /execute_push server whose every result is `answer` (set by the test);
    yield (answer, a GraphEnvironment of a planner-side node)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    answer = ExecutePush.Result()
    server_node = rclpy.create_node('fall_test_executor', context=context)

    def execute(goal_handle):
        goal_handle.succeed()
        return answer

    server = ActionServer(server_node, ExecutePush, '/execute_push', execute_callback=execute)
    server_executor = SingleThreadedExecutor(context=context)
    server_executor.add_node(server_node)

    spinner = spin_in_background(server_executor)
    planner_node = rclpy.create_node('fall_test_planner', context=context)
    environment = GraphEnvironment(planner_node, camera_source=lambda: None, plane_z=0.0, push_timeout=30.0)
    yield answer, environment
    environment.close()
    server.destroy()
    rclpy.try_shutdown(context=context)
    spinner.join(timeout=10)
    server_executor.shutdown(timeout_sec=5)
    environment.client_executor.shutdown(timeout_sec=5)


def test_a_push_that_ends_off_the_table_raises_a_fall(executor_says):
    answer, environment = executor_says
    answer.success, answer.touched, answer.fell_off = True, True, True
    answer.contact_travel, answer.message = 0.02, 'the object fell off the table; reset the scene'
    with pytest.raises(ObjectFellOff, match='fell off the table'):
        environment.execute((0.2, 0.0), (0.3, 0.0))
    assert environment.contact_travel() == pytest.approx(0.02)    # the push itself is still known


def test_a_refused_push_is_not_a_fall(executor_says):
    # The sim refuses pushes once the object is off (the episode has ended): a refusal,
    # which the episode reports as such, not a second fall.
    answer, environment = executor_says
    answer.success, answer.fell_off, answer.message = False, False, 'the episode has ended; reset the scene'
    with pytest.raises(PushRejected, match='reset the scene'):
        environment.execute((0.0, 0.1), (0.0, 0.12))
