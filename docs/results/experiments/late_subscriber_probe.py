"""How long a fresh subscriber waits for the sim's latched camera info, and why.

    python docs/results/experiments/late_subscriber_probe.py --runs 6 [--delay 2] --out FILE.json

Starts a sim node (publish_rate 0: the camera model is sent once, latched) and four idle
nodes on ROS_DOMAIN_ID 0, then, one after the other, `--runs` fresh processes that each
create a node, wait `--delay` s (spinning; a planner loads its models for about that long
before it subscribes), subscribe to /camera/camera_info with the graph's LATCHED profile
and record when their graph first shows the sim's publisher (discovery) and when the
message arrives. A probe, not a test: it measures DDS discovery on this machine.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

SUBSCRIBER = r'''
import json, sys, time, rclpy
from sensor_msgs.msg import CameraInfo
from push_common.qos import LATCHED
rclpy.init()
node = rclpy.create_node('late_subscriber_probe')
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.01)
got, seen = [], None
subscribed = time.monotonic()
node.create_subscription(CameraInfo, '/camera/camera_info', lambda m: got.append(time.monotonic()), LATCHED)
while not got and time.monotonic() - subscribed < 10:
    rclpy.spin_once(node, timeout_sec=0.005)
    if seen is None and node.count_publishers('/camera/camera_info') > 0:
        seen = time.monotonic()
print(json.dumps(dict(publisher_seen_s=None if seen is None else seen - subscribed,
                      message_s=got[0] - subscribed if got else None)))
'''


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=6)
    parser.add_argument('--delay', type=float, default=0.0, help='[s] spun before subscribing')
    parser.add_argument('--out', required=True)
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID='0', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    from push_bringup.executables import find_executable
    background = [subprocess.Popen([str(find_executable('push_sim', 'sim')), '--ros-args', '-p', 'publish_rate:=0.0'],
                                   env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    background += [subprocess.Popen([sys.executable, '-c', f'import rclpy; rclpy.init(); '
                                     f'rclpy.spin(rclpy.create_node("idle_{k}"))'], env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for k in range(4)]
    runs = []
    try:
        time.sleep(6)   # the sim is up and has published (a probe: a test would wait on the graph)
        for k in range(args.runs):
            line = subprocess.run([sys.executable, '-c', SUBSCRIBER, str(args.delay)], env=env, capture_output=True,
                                  text=True, timeout=60, check=True).stdout.strip().splitlines()[-1]
            runs.append(json.loads(line))
            print(f'[probe] run {k + 1}/{args.runs}: {runs[-1]}', flush=True)
    finally:
        for process in background:
            process.terminate()
            try:
                process.wait(20)
            except subprocess.TimeoutExpired:   # a bare rclpy.spin node can miss SIGTERM (node_main's docstring)
                process.kill()
                process.wait(20)
    version = subprocess.run(['git', 'describe', '--always', '--dirty'], capture_output=True, text=True).stdout.strip()
    Path(args.out).write_text(json.dumps(dict(command=' '.join(sys.argv), code=version, runs=runs), indent=1) + '\n')


if __name__ == '__main__':
    main()
