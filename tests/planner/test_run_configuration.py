"""The in-process runs read the graph file's perception settings as they read its
planner's and world's: the evaluation sees what the graph's perception node would."""
import json
import math

import numpy as np
import pytest

from push_bringup.graph import graph_configuration, graph_nodes
from push_learning.evaluation import closed_loop
from push_learning.run_configuration import PerceptionSettings, RunConfiguration
from push_learning.world_environment import WorldEnvironment
from push_perception.segmentation import SegmentationParams
from push_planner.planner import PlannerConfig
from push_sim.world import PushWorld, WorldConfig

GRAPH_FILE = ('sim:\n  ros__parameters:\n    publish_rate: 0.0\n    world.table_friction: 0.25\n'
              'perception:\n  ros__parameters:\n    history: 20\n    segmentation.min_saturation: 180\n'
              '    plane_height: 0.021\n    max_step_rotation_deg: 60.0\n'
              'planner:\n  ros__parameters:\n    planner.sample_rounds: 4\n')


def test_a_graph_file_gives_the_planner_world_and_perception_settings(tmp_path):
    path = tmp_path / 'graph.yaml'
    path.write_text(GRAPH_FILE)
    configuration = RunConfiguration.from_file(path)
    assert configuration.planner.sample_rounds == 4 and configuration.world.table_friction == 0.25
    assert configuration.perception == PerceptionSettings(SegmentationParams(min_saturation=180), 0.021, 60.0)
    assert RunConfiguration.from_file(None) == RunConfiguration(PlannerConfig(), WorldConfig(), PerceptionSettings())
    record = configuration.record()
    assert record['perception'] == {'segmentation': {'min_saturation': 180, 'min_value': 40, 'min_object_pixels': 12},
                                    'plane_height': 0.021, 'max_step_rotation_deg': 60.0}
    json.dumps(record)
    # The join of a broken-up mask (an extension) is recorded when it is set, only.
    joined = PerceptionSettings(SegmentationParams(join_gap_px=8)).record()
    assert joined['segmentation']['join_gap_px'] == 8


@pytest.mark.parametrize('lines, message', [
    ('    segmentation.min_saturation: 300\n', 'perception: min_saturation must be in [0, 255], got 300'),
    ('    segmentation.threshold: 3\n', 'segmentation.threshold: not a parameter of SegmentationParams'),
    ('    max_step_rotation_deg: 0.0\n', 'perception: max_step_rotation_deg must be in (0, 180] degrees, got 0.0'),
    ('    plane_height: high\n', "perception: plane_height: expected a number, got 'high'"),
])
def test_a_bad_perception_setting_is_refused_naming_the_file_and_the_parameter(tmp_path, lines, message):
    path = tmp_path / 'graph.yaml'
    path.write_text('perception:\n  ros__parameters:\n' + lines)
    with pytest.raises(ValueError) as error:
        RunConfiguration.from_file(path)
    assert str(error.value).startswith(f'{path}: ') and message in str(error.value)


def test_the_graphs_record_and_the_in_process_record_are_the_same(tmp_path):
    path = tmp_path / 'graph.yaml'
    path.write_text(GRAPH_FILE)
    recorded = graph_configuration(graph_nodes(config=path))
    assert recorded['perception']['segmentation']['min_saturation'] == 180
    assert {k: v for k, v in recorded.items() if k != 'parameters'} == RunConfiguration.from_file(path).record()


def test_the_world_environment_perceives_with_the_settings(weights_dir):
    """The same scene is seen with the default segmentation and not seen when the
    settings want more object pixels than it covers: the setting reaches segmentation."""
    from push_planner.episode import EpisodeAborted
    from push_planner.models.bundle import load_bundle
    world, bundle = PushWorld(), load_bundle(weights_dir)
    try:
        world.reset('dev_wedge', pose=(0.05, -0.02, 0.3))
        environment = WorldEnvironment(world, bundle, PerceptionSettings(max_step_rotation_deg=45.0))
        assert environment.perceiver.tracker.max_step_rotation == pytest.approx(math.radians(45.0))
        assert environment.perceiver.plane_z == world.config.object_thickness
        area = int(np.count_nonzero(environment.start().mask))
        assert area > 50
        strict = PerceptionSettings(SegmentationParams(min_object_pixels=area + 1), plane_height=0.03)
        environment = WorldEnvironment(world, bundle, strict)
        assert environment.perceiver.plane_z == 0.03
        with pytest.raises(EpisodeAborted, match='perception'):
            environment.start()
    finally:
        world.close()


def test_the_closed_loop_workers_and_result_file_use_the_graph_files_perception(weights_dir, tmp_path):
    path = tmp_path / 'graph.yaml'
    path.write_text(GRAPH_FILE)
    closed_loop._init(str(weights_dir), RunConfiguration.from_file(path))
    try:
        perceiver = closed_loop._worker['environment'].perceiver
        assert perceiver.segmentation.min_saturation == 180 and perceiver.plane_z == 0.021
        assert closed_loop._worker['world'].config.table_friction == 0.25
    finally:
        closed_loop._worker['world'].close()
        closed_loop._worker.clear()
    out = tmp_path / 'results.json'
    assert closed_loop.main(['--experiment', 'rotate', '--trials', '1', '--shapes', 'dev_wedge',
                             '--weights', str(weights_dir), '--processes', '1', '--config', str(path),
                             '--out', str(out)]) == 0
    document = json.loads(out.read_text())
    assert document['perception'] == RunConfiguration.from_file(path).perception.record()
    assert document['world']['table_friction'] == 0.25
    assert document['planner']['rotate/proposed-n50']['sample_rounds'] == 4


def test_a_trial_perception_cannot_start_is_a_failure_not_a_crash(weights_dir):
    from push_learning.evaluation.variants import Variant
    blind = RunConfiguration(perception=PerceptionSettings(SegmentationParams(min_object_pixels=10 ** 6)))
    closed_loop._init(str(weights_dir), blind)
    try:
        trial = closed_loop.trials_for('rotate', 'dev', 1, ['dev_wedge'])[0]
        variant = Variant()
        goal = variant.goal(closed_loop.EXPERIMENTS['rotate'])
        _, result = closed_loop._run((None, trial, goal, variant.planner_config(PlannerConfig())))
    finally:
        closed_loop._worker['world'].close()
        closed_loop._worker.clear()
    assert not result['success'] and result['stage1_steps'] == result['stage2_steps'] == 0
    assert result['message'].startswith('aborted at the start: perception')
    assert result['position_error'] < 0.01        # by ground truth: the object stayed where it was
