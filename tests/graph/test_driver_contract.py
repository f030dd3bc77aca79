"""The driver contract (docs/contracts.md): perception, the PPE and the planner, unchanged
and as their own processes, push an object in a world that is not PyBullet: a polygon
moved kinematically and drawn by an ideal camera (kinematic_driver.py)."""
import math
import sys
from pathlib import Path

import pytest
from geometry_msgs.msg import PointStamped

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))
from ros_helpers import Endpoints, NodeProcess, python_process  # noqa: E402

from push_bringup.commander import PushCommander, pose_goal  # noqa: E402
from push_msgs.action import PushToPose  # noqa: E402
from push_common.qos import STATE  # noqa: E402
from push_msgs.msg import ObjectObservation  # noqa: E402
from push_perception.messages import stamp_key  # noqa: E402

DRIVER = Endpoints('kinematic_driver', publishers=['/camera/image_raw', '/push/episode', '/push/executed'],
                   action_servers=['/execute_push'])


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    logs = tmp_path_factory.mktemp('driver_contract')
    driver = python_process(Path(__file__).with_name('kinematic_driver.py'), log_dir=logs)
    nodes = [NodeProcess('push_perception', 'perception', log_dir=logs),
             NodeProcess('push_planner', 'ppe', log_dir=logs),
             NodeProcess('push_planner', 'planner', log_dir=logs)]
    try:
        driver.wait_until_up(60, DRIVER)
        for node in nodes:
            node.wait_until_up()
        yield driver, nodes
    finally:
        codes = [process.interrupt() for process in [*nodes, driver]]
        assert codes == [0, 0, 0, 0], '\n'.join(f'{p.name}: {c}\n{p.log()}' for p, c in zip([*nodes, driver], codes))


def test_the_nodes_push_an_object_the_simulator_never_saw_to_its_goal(graph):
    driver, nodes = graph
    with PushCommander('driver_contract_client') as commander:
        observations, pcoms = [], []
        # Transient-local, as the two are published: the goal may be over (4 pushes in
        # well under a second) before perception and the PPE have discovered this new
        # client, and a volatile subscription gets nothing sent before that (loop run 3
        # at 4eeff90 missed /pcom so). The last STATE.depth of each are kept for it.
        commander.node.create_subscription(ObjectObservation, '/perception/observation', observations.append, STATE)
        commander.node.create_subscription(PointStamped, '/pcom', pcoms.append, STATE)
        # No /sim/reset: the driver started its episode itself; the graph is ready
        # once the planner serves and perception and the PPE publish.
        assert commander.spin_until(lambda: commander.goal_client.server_is_ready()
                                    and commander.node.count_publishers('/pcom') > 0, 60)
        steps = []
        goal = pose_goal((0.05, 0.02), rotation=0.0, mode=PushToPose.Goal.MODE_TRANSLATE, position_tolerance=0.02)
        result = commander.push_to_pose(goal, feedback=steps.append, timeout=300)
        logs = '\n'.join(p.log() for p in [driver, *nodes])
        assert result.success, f'{result.message}\n{logs}'
        assert result.stage1_steps + result.stage2_steps >= 1 and result.final_position_error <= 0.02
        # Every executed push went through perception and the PPE of this world: a /pcom
        # for the start image and one for each post-push image, each its own stamp.
        assert len(steps) < STATE.depth, 'more pushes than a late subscriber is sent'
        assert commander.spin_until(lambda: len({stamp_key(p.header.stamp) for p in pcoms}) >= len(steps) + 1,
                                    10), logs
        # ... each from a good observation of its image (the history may also hold a
        # NO_CAMERA_INFO one of a frame that came before the camera model: that is allowed).
        def good():
            return {stamp_key(o.header.stamp) for o in observations if o.status == ObjectObservation.STATUS_OK}
        assert commander.spin_until(lambda: {stamp_key(p.header.stamp) for p in pcoms} <= good(), 10), logs
        assert all(math.isfinite(p.point.x) and math.isfinite(p.point.y) for p in pcoms)
