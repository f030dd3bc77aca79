"""The planner serves /push_to_pose only once it can run a goal at once: its camera
model in, an /execute_push server and a /perception/observation publisher discovered,
and a first /pcom received (the PPE has then found its peers too).

A client that waits for the action server (wait_for_server, PushCommander) then also
waits for those, which DDS discovery can bring seconds after the planner started
(docs/contracts.md); before, a first goal waited for them inside its first push.
"""
import rclpy
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.action import ActionClient, ActionServer
from sensor_msgs.msg import CameraInfo

from push_common.qos import LATCHED, STATE
from push_msgs.action import ExecutePush, PushToPose
from push_msgs.msg import ObjectObservation
from ros_helpers import Endpoints, NodeProcess, spin_until, wait_for_endpoints


def test_the_action_appears_once_camera_model_executor_and_perception_are_there(tmp_path):
    planner = NodeProcess('push_planner', 'planner', log_dir=tmp_path)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('planner_readiness_probe', context=context)
    client = ActionClient(node, PushToPose, '/push_to_pose')
    try:
        # Its constructor has made its endpoints (the markers publisher is among the last;
        # the action server once came right after it), and with no camera model in the
        # graph (nor executor, nor perception) it offers no action.
        assert wait_for_endpoints(Endpoints('planner', publishers=['/planner/markers']), 120,
                                  alive=lambda: planner.process.poll() is None), planner.log()
        assert not client.server_is_ready(), planner.log()
        info = CameraInfo(width=184, height=184, distortion_model='plumb_bob')
        info.k = [200.0, 0.0, 92.0, 0.0, 200.0, 92.0, 0.0, 0.0, 1.0]
        pose = PoseStamped()
        pose.header.frame_id = 'table'
        pose.pose.position.z = 0.8
        pose.pose.orientation.x, pose.pose.orientation.w = 1.0, 0.0   # looking straight down
        info_pub = node.create_publisher(CameraInfo, '/camera/camera_info', LATCHED)
        info_pub.publish(info)
        pose_pub = node.create_publisher(PoseStamped, '/camera/pose', LATCHED)
        pose_pub.publish(pose)
        observation_pub = node.create_publisher(ObjectObservation, '/perception/observation', STATE)
        executor = ActionServer(node, ExecutePush, '/execute_push', execute_callback=lambda handle: None)
        # Everything but the PPE's first /pcom: once the planner's endpoints have matched
        # ours, it still offers no action (it checks every 50 ms; absence can only be
        # waited for a bounded time).
        pcom_pub = node.create_publisher(PointStamped, '/pcom', STATE)
        matched = [pcom_pub, info_pub, pose_pub, observation_pub]
        assert spin_until(node, lambda: all(p.get_subscription_count() >= 1 for p in matched), 60), planner.log()
        assert not spin_until(node, client.server_is_ready, 2.0), planner.log()
        pcom_pub.publish(PointStamped())
        assert spin_until(node, client.server_is_ready, 60), planner.log()
        executor.destroy()
    finally:
        client.destroy()
        node.destroy_node()
        rclpy.shutdown(context=context)
        assert planner.interrupt() == 0, planner.log()
