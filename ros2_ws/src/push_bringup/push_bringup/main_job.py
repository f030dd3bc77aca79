"""The main job: the node graph pushes a novel object to a target pose, recorded to MCAP.

Brings the four nodes up as separate processes (push_bringup.launcher), records every
topic to MCAP (push_bringup.recorder), resets a novel shape at a random pose with a
random PCOM, sends a push_to_pose goal with a 180 degree reorientation, prints every
step, writes a picture of the episode, and exits 0 if the object reached the goal
(within 5 cm and 10 degrees by ground truth).

    python -m push_bringup.main_job [--shape object3] [--seed 1] [--out runs/NAME]
    python -m push_bringup.main_job --shape-set my_shapes.json [--shape mug]   # objects of your own
"""
import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
from geometry_msgs.msg import Point32, Polygon, PoseStamped
from sensor_msgs.msg import CameraInfo, Image

from push_common import protocol
from push_common.qos import LATCHED
from push_bringup.bag_metadata import format_info
from push_bringup.bag_reader import BagReader
from push_bringup.commander import PushCommander, pose_goal
from push_bringup.graph import graph_nodes
from push_bringup.launcher import Launcher
from push_msgs.action import PushToPose
from push_msgs.msg import ExecutedPush
from push_perception.camera import DEFAULT_PLANE_Z
from push_perception.messages import camera_from_messages, stamp_key
from push_planner.episode import Mode
from push_learning.evaluation.trials import TEST_SEEDS, make_trial
from push_sim import scenes
from push_sim.shape_sets import load_shape_set, shipped_set

GRAPH_TOPICS = ['/camera/image_raw', '/camera/camera_info', '/camera/pose', '/push/episode', '/sim/object_pose',
                '/push/executed', '/perception/object_mask', '/perception/observation', '/perception/contact', '/pcom',
                '/planner/markers']
RECORDER_NODE = 'main_job_recorder'
STAGES = {PushToPose.Feedback.STAGE_GREEDY: 'greedy', PushToPose.Feedback.STAGE_CAP_FDE: 'CAP+FDE'}


class JobClient(PushCommander):
    """The job's commander, with what it needs for the picture: images, ground-truth
    poses, executed pushes and the camera model."""

    def __init__(self):
        super().__init__('main_job')
        self.images = {}
        self.poses = []
        self.executed = []      # settled stamps of the executed pushes
        self.camera_messages = {}
        self.node.create_subscription(ExecutedPush, '/push/executed',
                                      lambda m: self.executed.append(stamp_key(m.header.stamp)), 50)
        self.node.create_subscription(Image, '/camera/image_raw', self.on_image, 10)
        self.node.create_subscription(PoseStamped, '/sim/object_pose', self.poses.append, 10)
        self.node.create_subscription(CameraInfo, '/camera/camera_info',
                                      lambda m: self.camera_messages.update(info=m), LATCHED)
        self.node.create_subscription(PoseStamped, '/camera/pose',
                                      lambda m: self.camera_messages.update(pose=m), LATCHED)

    def on_image(self, msg):
        image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
        self.images[stamp_key(msg.header.stamp)] = image.copy()


def yaw_of(pose_msg):
    q = pose_msg.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


def episode_picture(frames, camera, target_polygon, path, columns=8, plane_z=DEFAULT_PLANE_Z):
    """A grid of the frames (start, then after each push) with the target outline."""
    outline = np.round(camera.table_to_pixel(target_polygon, plane_z)).astype(np.int32)
    tiles = []
    for label, image in frames:
        tile = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
        cv2.polylines(tile, [outline], True, (0, 160, 0), 1, cv2.LINE_AA)
        cv2.putText(tile, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        tiles.append(tile)
    rows = [tiles[i:i + columns] for i in range(0, len(tiles), columns)]
    blank = np.full_like(tiles[0], 255)
    grid = np.vstack([np.hstack(row + [blank] * (columns - len(row))) for row in rows])
    cv2.imwrite(str(path), grid)


def run_job(args):
    out = Path(args.out or f'runs/{time.strftime("%Y%m%d-%H%M%S")}')
    out.mkdir(parents=True, exist_ok=True)
    log = open(out / 'graph.log', 'w')
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    planner_parameters = {'weights_dir': args.weights} if args.weights else {}
    ppe_parameters = ({'checkpoint': str(Path(args.weights) / 'ppe.pt'), 'cap_checkpoint': str(Path(args.weights) / 'cap.pt')}
                      if args.weights else {})
    launcher = Launcher(graph_nodes(sim_parameters={'publish_rate': 1.0}, planner_parameters=planner_parameters,
                                    ppe_parameters=ppe_parameters), output=log, env=env).start()
    bag = out / 'episode.mcap'
    recorder_log = out / 'recorder.log'
    recorder = subprocess.Popen([sys.executable, '-m', 'push_bringup.recorder', '-a', '-o', str(bag),
                                 '--node-name', RECORDER_NODE],
                                stdout=open(recorder_log, 'w'), stderr=subprocess.STDOUT, env=env)
    client = JobClient()
    try:
        print(f'[job] bringing the graph up (node logs: {out / "graph.log"})')
        if not client.spin_until(lambda: client.graph_ready() or launcher.failed(), args.timeout):
            raise RuntimeError(f'the graph did not come up in {args.timeout:.0f} s; see {out / "graph.log"}')
        if launcher.failed():
            spec, code = launcher.failed()
            raise RuntimeError(f'node {spec.name} exited with code {code}; see {out / "graph.log"}')
        # Discovery between processes can take seconds: start the episode only once the
        # graph shows the recorder subscribed to every topic of the graph.
        if not client.spin_until(lambda: client.subscribed(RECORDER_NODE, GRAPH_TOPICS),
                                 args.timeout):
            raise RuntimeError(f'the recorder did not find every topic of the graph; see {recorder_log}')
        shape_set = load_shape_set(args.shape_set)
        trial = make_trial(args.shape, args.seed, Mode.FULL, seed=args.seed, shape_set=shape_set)
        seen_before = set(client.images)
        # A shipped shape by name (the sim knows it), a user shape as its polygon.
        shape = ({'shape': trial.shape} if shape_set.shipped else
                 {'polygon': Polygon(points=[Point32(x=float(x), y=float(y)) for x, y in trial.reset_shape])})
        response = client.reset(**shape, x=trial.pose[0], y=trial.pose[1], yaw=trial.pose[2],
                                pcom_x=trial.pcom_offset[0], pcom_y=trial.pcom_offset[1])
        if not response.success:
            raise RuntimeError(response.message)
        print(f'[job] {response.message}')
        print(f'[job] goal: VCOM to ({trial.target_xy[0]:.3f}, {trial.target_xy[1]:.3f}) m, rotate 180 deg; '
              f'{args.samples} CAP samples per step, at most 20 stage-2 pushes')
        client.spin_until(lambda: client.poses and set(client.images) - seen_before
                          and len(client.camera_messages) == 2, 10)
        start_yaw = trial.pose[2]
        first_stamp = min(set(client.images) - seen_before)
        labels = ['start']
        goal = pose_goal(trial.target_xy, rotation=math.pi, num_samples=args.samples, seed=args.seed + 1)

        def on_feedback(f):
            print(f'[job] {STAGES.get(f.stage, f.stage):>7} step {f.step:2d}: position error '
                  f'{f.position_error * 100:5.1f} cm, orientation error {math.degrees(f.orientation_error):5.1f} deg, '
                  f'PCOM ({f.pcom.x:+.3f}, {f.pcom.y:+.3f})')
            labels.append(f'{"G" if f.stage == PushToPose.Feedback.STAGE_GREEDY else "S"}{f.step}')

        # Bounded: a planner that dies mid-goal is noticed when it leaves the graph.
        result = client.push_to_pose(goal, feedback=on_feedback, timeout=args.timeout + 600)
        # The picture and the ground-truth check need the scene after the last push: wait
        # (bounded) for its /push/executed, its image and a pose at least as new.
        pushes = result.stage1_steps + result.stage2_steps

        def final_scene_received():
            executed = [key for key in client.executed if key >= first_stamp]
            last = max(executed, default=first_stamp)
            return (len(executed) >= pushes and last in client.images and client.poses
                    and stamp_key(client.poses[-1].header.stamp) >= last)
        client.spin_until(final_scene_received, 10)
        gt = client.poses[-1]
        position_error = math.hypot(gt.pose.position.x - trial.target_xy[0], gt.pose.position.y - trial.target_xy[1])
        orientation_error = abs(math.remainder(yaw_of(gt) - start_yaw - math.pi, 2 * math.pi))
        success = (position_error <= protocol.POSITION_TOLERANCE
                   and orientation_error <= protocol.ORIENTATION_TOLERANCE)
        # One image per scene: the reset, then one after each push (re-sent frames share a stamp).
        stamps = sorted(key for key in client.images if key >= first_stamp)
        frames = [(label, client.images[key]) for label, key in zip(labels, stamps)]
        target_polygon = scenes.polygon_in_table(shape_set.polygon(trial.shape),
                                                 (*trial.target_xy, start_yaw + math.pi))
        picture = out / 'episode.png'
        camera = camera_from_messages(client.camera_messages['info'], client.camera_messages['pose'])
        episode_picture(frames, camera, target_polygon, picture)
        print(f'[job] planner: {result.message}')
        print(f'[job] {"SUCCESS" if success else "FAILURE"}: {result.stage1_steps} greedy + {result.stage2_steps} '
              f'CAP+FDE pushes; final error {position_error * 100:.1f} cm, {math.degrees(orientation_error):.1f} deg '
              f'(ground truth; success within 5 cm and 10 deg)')
        print(f'[job] picture: {picture}')
        return (0 if success else 1), bag
    finally:
        client.close()
        recorder.send_signal(2)
        try:
            recorder.wait(20)
        except subprocess.TimeoutExpired:
            recorder.kill()
        launcher.stop()
        log.close()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--shape-set', default='novel', metavar='SET',
                        help='the objects: a shipped set (novel, dev, train) or a JSON file of polygons '
                             '(push_sim.shape_sets)')
    parser.add_argument('--shape', default=None, help='a shape of the set (default: drawn from the seed among '
                        f'its shapes; novel: {", ".join(shipped_set("novel").names)})')
    parser.add_argument('--seed', type=int, default=1, help='seed of the scene and of CAP sampling')
    parser.add_argument('--samples', type=int, default=50, help='CAP samples per stage-2 step (1..5000)')
    parser.add_argument('--out', default=None, help='output folder (default runs/<date-time>)')
    parser.add_argument('--weights', default=None, help='directory with cap.pt, fde.pt, ppe.pt (default: shipped)')
    parser.add_argument('--timeout', type=float, default=120.0, help='[s] for the graph to come up')
    args = parser.parse_args(argv)
    try:
        names = load_shape_set(args.shape_set).names
    except ValueError as error:
        parser.error(f'--shape-set: {error}')
    args.shape = args.shape or names[args.seed % len(names)]
    if args.shape not in names:
        parser.error(f'--shape: {args.shape!r} is not in shape set {args.shape_set}; choose from {list(names)}')
    if not 1 <= args.samples <= 5000:
        parser.error('--samples must be in 1..5000')
    if args.seed in TEST_SEEDS or args.seed < 0:
        parser.error(f'--seed: {args.seed}; use a seed >= 0 outside {TEST_SEEDS.start}..{TEST_SEEDS.stop - 1}, '
                     'which is reserved for the evaluation\'s test split (docs/evaluation.md)')
    try:
        code, bag = run_job(args)
    except (RuntimeError, TimeoutError) as error:     # the commander's errors among them
        print(f'[job] error: {error}', file=sys.stderr)
        return 1
    if bag.exists():
        print(f'[job] recorded: {bag}')
        print(format_info(BagReader(bag).summary()))
    return code


if __name__ == '__main__':
    sys.exit(main())
