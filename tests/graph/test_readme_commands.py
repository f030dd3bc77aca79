"""The README's commands work as written on the wheel install: `ros2 run push_planner
planner` starts the planner, `ros2 topic echo /pcom` prints the PPE's estimate as YAML,
and the main job runs an episode end to end."""
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'ros'))
from ros_helpers import NodeProcess  # noqa: E402
from graph_client import GraphClient  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
README = (REPO / 'README.md').read_text()


def shell(command, **kwargs):
    """Run a README command the way a user does: in bash, after `source env.bash`."""
    return subprocess.Popen(['bash', '-c', f'source "{REPO}/env.bash" && exec {command}'], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ),
                            **kwargs)


@pytest.mark.parametrize('command', ['ros2 run push_planner planner', 'ros2 topic echo /pcom',
                                     'bash scripts/run.sh', 'bash scripts/test.sh'])
def test_the_readme_names_the_command(command):
    assert re.search(rf'^{re.escape(command)}\b', README, re.MULTILINE), command


def test_ros2_run_planner_and_topic_echo_pcom(tmp_path):
    sim = NodeProcess('push_sim', 'sim', log_dir=tmp_path)
    perception = NodeProcess('push_perception', 'perception', log_dir=tmp_path)
    ppe = NodeProcess('push_planner', 'ppe', log_dir=tmp_path)
    planner = shell('ros2 run push_planner planner')
    echo = None
    try:
        for node in (sim, perception, ppe):
            node.wait_until_up()
        echo = shell('ros2 topic echo /pcom --once')
        output, _ = echo.communicate(timeout=60)
        assert echo.returncode == 0, output
        # ros2cli's form: block YAML of the message, then ---
        assert re.search(r"^header:\n  stamp:\n    sec: \d+\n    nanosec: \d+\n  frame_id: table\npoint:\n"
                         r"  x: -?[\d.e-]+\n  y: -?[\d.e-]+\n  z: 0\.0\n---$", output, re.MULTILINE), output
        # Ctrl-C only once the planner serves its action: a planner stopped while it loads
        # its models never says it was up.
        client = GraphClient()
        try:
            assert client.spin_until(client.goal_client.server_is_ready, 120), 'the planner never came up'
        finally:
            client.close()
        planner.send_signal(signal.SIGINT)
        planner_output, _ = planner.communicate(timeout=30)
        assert 'planner node up' in planner_output and planner.returncode == 0, planner_output
    finally:
        for process in (planner, echo):
            if process is not None and process.poll() is None:
                process.kill()
        for node in (ppe, perception, sim):
            assert node.interrupt() == 0, node.log()


def test_the_main_job_pushes_a_novel_object_to_its_goal(tmp_path):
    job = subprocess.run([sys.executable, '-m', 'push_bringup.main_job', '--seed', '3', '--out', str(tmp_path)],
                         capture_output=True, text=True, timeout=600, cwd=REPO)
    assert job.returncode == 0, job.stdout + job.stderr
    assert 'SUCCESS' in job.stdout and 'CAP+FDE step' in job.stdout
    assert (tmp_path / 'episode.png').stat().st_size > 1000
    assert (tmp_path / 'episode.mcap').stat().st_size > 10_000
    assert 'Topic: /pcom | Type: geometry_msgs/msg/PointStamped' in job.stdout
