"""A test client of the whole graph: reset scenes, send push_to_pose goals, watch /pcom."""
import math
import sys
from pathlib import Path

import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.action import ActionClient

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))
from ros_helpers import spin_until  # noqa: E402
from sim_client import SimClient  # noqa: E402

from push_msgs.action import PushToPose  # noqa: E402


def pose_goal(target_xy, rotation=math.pi, mode=0, configuration=0, num_samples=50, max_steps=20,
              position_tolerance=0.05, orientation_tolerance=math.radians(10), seed=0):
    goal = PushToPose.Goal(goal_type=PushToPose.Goal.GOAL_POSE, mode=mode, configuration=configuration, seed=seed,
                           target_rotation=rotation, num_samples=num_samples, max_steps=max_steps,
                           position_tolerance=position_tolerance, orientation_tolerance=orientation_tolerance)
    goal.target_position.x, goal.target_position.y = target_xy
    return goal


class GraphClient(SimClient):

    def __init__(self):
        super().__init__('graph_test_client')
        self.pcoms, self.feedback = [], []
        self.node.create_subscription(PointStamped, '/pcom', self.pcoms.append, 20)
        self.goal_client = ActionClient(self.node, PushToPose, '/push_to_pose')

    def wait_graph(self, timeout=60):
        """Until every node is up: the sim's services, the planner's action, the PPE's /pcom."""
        return (self.wait_ready(timeout) and spin_until(self.node, self.goal_client.server_is_ready, timeout)
                and spin_until(self.node, lambda: self.node.count_publishers('/pcom') > 0
                               and self.node.count_publishers('/perception/observation') > 0, timeout))

    def send(self, goal):
        """Send a goal; returns its handle once accepted (None if rejected)."""
        future = self.goal_client.send_goal_async(goal, feedback_callback=lambda m: self.feedback.append(m.feedback))
        handle = self.call(future)
        return handle if handle.accepted else None

    def run(self, goal, timeout=300):
        handle = self.send(goal)
        assert handle is not None, 'the planner refused the goal'
        future = handle.get_result_async()
        assert spin_until(self.node, future.done, timeout), 'the goal did not finish in time'
        return future.result().result

    def close(self):
        self.goal_client.destroy()
        super().close()
