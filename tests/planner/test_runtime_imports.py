"""The runtime (planner and PPE nodes, the graph environment) loads no dataset,
training or evaluation code and no simulator: a robot install needs none of them."""
import subprocess
import sys

RUNTIME = ['push_planner.planner_node', 'push_planner.ppe_node', 'push_planner.graph_environment',
           'push_perception.perception_node']
NOT_RUNTIME = ('push_learning', 'push_sim', 'pybullet')


def test_the_nodes_import_no_learning_pipeline_and_no_simulator():
    script = ('import sys\n' + ''.join(f'import {module}\n' for module in RUNTIME)
              + f'print(sorted(m for m in sys.modules if m.startswith({NOT_RUNTIME!r})))\n')
    run = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == '[]', f'the runtime loads {run.stdout.strip()}'
