"""A live view of the graph in Foxglove: its topics over Foxglove's WebSocket protocol.

    ros2 run push_bringup foxglove_bridge                 # ws://127.0.0.1:8765, every topic
    ros2 run push_bringup foxglove_bridge --port 8766 -e '^/(camera|perception|pcom|planner)'

then in Foxglove: Open connection, Foxglove WebSocket, ws://127.0.0.1:8765. Built on
the `foxglove-sdk` package (the wheel install has no ROS foxglove_bridge; a full
install's `ros-jazzy-foxglove-bridge` does the same job).

`FoxgloveBridge` is a `recorder.TopicTap` (the topic selection, discovery and QoS of
`ros2 bag record`) whose sink is a Foxglove server: each ROS topic becomes a channel
with message encoding `cdr` and a `ros2msg` schema, the same schema text the recorder
writes into bags, so Foxglove decodes the CDR bytes as they come, as it does a bag.
Messages are logged with their receive time; a client gets those of the channels it
subscribes to from then on. The server listens on 127.0.0.1 unless --host says
otherwise. SIGINT and SIGTERM stop it (exit 0).

The graph states the camera's extrinsics as `/camera/pose` (the optical frame's pose in
`table`, docs/contracts.md), not as /tf; so that Foxglove can place the camera and
project the table-frame markers into the image, the bridge also logs each camera pose
as a Foxglove FrameTransform `table` -> the frame of /camera/camera_info on `/tf`
(again each second, for clients that connect later).

For viewers that show only images, the bridge also publishes `/live_view/annotated_image`
(a ROS topic, and so a channel too): each camera image with the mask, contour, VCOM,
PCOM, the chosen push and the CAP candidates drawn into it (`annotated_image`).
"""
import argparse
import sys

import foxglove
import foxglove.channels
import foxglove.messages as fm
from geometry_msgs.msg import PointStamped
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from visualization_msgs.msg import MarkerArray

from push_bringup.annotated_image import ImageAnnotator
from push_msgs.msg import ObjectObservation
from push_perception.camera_listener import CameraListener

from push_bringup.cli_graph import signal_stopped_node, spin_until_set
from push_bringup.recorder import DEFAULT_POLLING_INTERVAL_MS, TopicTap

DEFAULT_HOST = '127.0.0.1'
DEFAULT_PORT = 8765
# Where the bridge logs the camera's transform (Foxglove's FrameTransforms schema).
CAMERA_TRANSFORM_TOPIC = '/tf'
ANNOTATED_IMAGE_TOPIC = '/live_view/annotated_image'
TRANSFORM_PERIOD = 1.0


class FoxgloveBridge(TopicTap):
    """Logs the selected topics of the graph `node` sees to a Foxglove context (and so
    to the WebSocket server started on it)."""

    verb = 'bridging'

    def __init__(self, node, context, **selection):
        super().__init__(node, **selection)
        self.context = context
        self._camera = None         # push_perception CameraListener: camera info + pose
        self._transforms = None
        self.annotator = ImageAnnotator()
        self._annotated_pub = None

    def start(self):
        self._transforms = foxglove.channels.FrameTransformsChannel(CAMERA_TRANSFORM_TOPIC, context=self.context)
        node = self.node
        self._camera = CameraListener(node, self._on_camera)
        # Best effort: compatible with every publisher's reliability; only the latest matters.
        for message_type, topic, callback in (
                (ObjectObservation, '/perception/observation', self.annotator.on_observation),
                (PointStamped, '/pcom', self.annotator.on_pcom),
                (MarkerArray, '/planner/markers', self.annotator.on_markers),
                (Image, '/camera/image_raw', self._on_image)):
            node.create_subscription(message_type, topic, callback, qos_profile_sensor_data)
        self._annotated_pub = node.create_publisher(Image, ANNOTATED_IMAGE_TOPIC, qos_profile_sensor_data)
        # Logged again each second: a client that connects later gets it too (the pose is latched
        # on the ROS side, but a Foxglove channel sends a client only what comes after it subscribed).
        self._start_discovery((TRANSFORM_PERIOD, self._log_camera_transform))
        return self

    def _on_camera(self, camera):
        self.annotator.on_camera(camera)
        self._log_camera_transform()

    def _on_image(self, image):
        annotated = self.annotator.annotated(image)
        if annotated is not None and not self.closed:
            self._annotated_pub.publish(annotated)

    def _log_camera_transform(self):
        """`table` -> camera optical frame, from /camera/pose, once info and pose are known."""
        if self._camera is None or self._camera.info is None or self._camera.pose is None or self.closed:
            return
        pose = self._camera.pose
        position, orientation = pose.pose.position, pose.pose.orientation
        transform = fm.FrameTransform(
            timestamp=fm.Timestamp(sec=pose.header.stamp.sec, nsec=pose.header.stamp.nanosec),
            parent_frame_id=pose.header.frame_id, child_frame_id=self._camera.info.header.frame_id,
            translation=fm.Vector3(x=position.x, y=position.y, z=position.z),
            rotation=fm.Quaternion(x=orientation.x, y=orientation.y, z=orientation.z, w=orientation.w))
        self._transforms.log(fm.FrameTransforms(transforms=[transform]))

    def close(self):
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._stop_discovery()
            for channel in [*self._channels.values(), *filter(None, [self._transforms])]:
                channel.close()

    def _open_channel(self, topic, type_name, definition, publishers):
        schema = foxglove.Schema(name=type_name, encoding='ros2msg', data=definition.encode())
        return foxglove.Channel(topic, message_encoding='cdr', schema=schema, context=self.context)

    def _take(self, channel, topic, data, received_ns, published_ns):
        channel.log(data, log_time=received_ns)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='foxglove_bridge', description=__doc__.split('\n\n')[0])
    parser.add_argument('--host', default=DEFAULT_HOST, help=f'address to listen on (default {DEFAULT_HOST})')
    parser.add_argument('--port', type=int, default=DEFAULT_PORT, help=f'port (default {DEFAULT_PORT}; 0: any free one)')
    parser.add_argument('--topics', nargs='+', metavar='Topic', help='only these topics (default: all)')
    parser.add_argument('-e', '--regex', default='', help='only the topics matching this regular expression')
    parser.add_argument('--exclude-regex', default='', help='never the topics matching this regular expression')
    parser.add_argument('--include-hidden-topics', action='store_true', help='also hidden topics (action internals)')
    args, ros_arguments = parser.parse_known_args(argv)
    with signal_stopped_node('foxglove_bridge', ros_arguments) as (node, stop):
        context = foxglove.Context()
        try:
            server = foxglove.start_server(name='push_bringup', host=args.host, port=args.port, context=context)
        except RuntimeError as error:   # FoxgloveError: Failed to bind port: ...
            print(f'error: cannot serve on {args.host}:{args.port}: {error}', file=sys.stderr)
            return 1
        bridge = FoxgloveBridge(node, context, topics=args.topics, regex=args.regex or None,
                                exclude_regex=args.exclude_regex or None, include_hidden=args.include_hidden_topics,
                                discovery_period=DEFAULT_POLLING_INTERVAL_MS / 1000.0)
        try:
            node.get_logger().info(f'Foxglove WebSocket server on ws://{args.host}:{server.port}')
            bridge.start()
            spin_until_set(node, stop)
            return 0
        finally:
            bridge.close()
            server.stop()


if __name__ == '__main__':
    sys.exit(main())
