"""The graph tests' client: push_bringup's PushCommander, the library users get, plus
what the tests watch (/pcom, camera images, goal feedback) and their shorthands."""
import sys
from pathlib import Path

from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))

from push_bringup.commander import CommanderError, GoalRejected, PushCommander, pose_goal  # noqa: E402,F401


class GraphClient(PushCommander):
    """Spin it with its own `spin_until` (its node belongs to the commander's executor)."""

    def __init__(self):
        super().__init__('graph_test_client')
        self.pcoms, self.feedback, self.images = [], [], []
        self.node.create_subscription(PointStamped, '/pcom', self.pcoms.append, 20)
        self.node.create_subscription(Image, '/camera/image_raw', self.images.append, 10)

    def wait_graph(self, timeout=60):
        """Whether every node came up (PushCommander.wait_until_ready) within `timeout` s."""
        try:
            self.wait_until_ready(timeout)
        except CommanderError:
            return False
        return True

    def wait_ready(self, timeout=30):
        """Whether the sim's reset service came up within `timeout` s."""
        return self.spin_until(self.reset_client.service_is_ready, timeout)

    def send(self, goal):
        """Send a goal; its handle once accepted, None if the planner rejected it."""
        try:
            return self.send_goal(goal, feedback=self.feedback.append)
        except GoalRejected:
            return None

    def run(self, goal, timeout=300):
        """Send a goal and return its result (PushToPose.Result)."""
        handle = self.send(goal)
        assert handle is not None, 'the planner refused the goal'
        return self.wait_for_result(handle, timeout)
