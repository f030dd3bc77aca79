"""The robustness suite's shifts do what they say, and its command runs, reports and
resumes (on the tiny test weights: these check the plumbing, not the planner's skill)."""
import dataclasses
import json
import math
import pathlib

import numpy as np
import pytest

from push_learning.dataset.collect import camera_of
from push_learning.evaluation import robustness
from push_learning.evaluation.shifts import SensingShift, believed_camera, corrupt_image, rgb8, shifted_trial
from push_learning.evaluation.trials import ALL_SHIPPED, make_trial
from push_learning.run_configuration import RunConfiguration
from push_learning.world_environment import WorldEnvironment
from push_perception.segmentation import segment_object
from push_planner.episode import Mode
from push_sim.world import PushWorld, WorldConfig


@pytest.fixture(scope='module')
def world():
    world = PushWorld()
    world.reset('dev_wedge', pose=(0.1, -0.05, 0.4))
    yield world
    world.close()


def test_a_believed_camera_off_its_pose_moves_where_perception_puts_points(world):
    camera = camera_of(world)
    pixel = camera.table_to_pixel(np.array([[0.1, -0.05]]))
    moved = believed_camera(camera, SensingShift(camera_offset_mm=5.0)).pixel_to_table(pixel)
    assert moved[0] == pytest.approx([0.105, -0.05], abs=2e-4)
    turned = believed_camera(camera, SensingShift(camera_yaw_deg=1.0)).pixel_to_table(pixel)
    assert math.hypot(*(turned[0] - [0.1, -0.05])) == pytest.approx(math.radians(1.0) * math.hypot(0.1, 0.05),
                                                                    rel=0.05)
    longer = believed_camera(camera, SensingShift(focal_error=0.01)).pixel_to_table(pixel)
    assert math.hypot(*longer[0]) == pytest.approx(math.hypot(0.1, 0.05) / 1.01, rel=2e-3)
    assert believed_camera(camera, SensingShift()).pixel_to_table(pixel) == pytest.approx(
        camera.pixel_to_table(pixel))


def test_image_shifts_change_the_mask_by_their_pixels_and_are_reproducible(world):
    image = world.render()
    colours = rgb8(WorldConfig().object_rgba), rgb8(WorldConfig().table_rgba)
    area = np.count_nonzero(segment_object(image).mask)
    areas = {px: np.count_nonzero(segment_object(corrupt_image(image, SensingShift(mask_change_px=px),
                                                               np.random.default_rng(0), *colours)).mask)
             for px in (-1, 1)}
    assert areas[-1] < area < areas[1]
    noisy = [corrupt_image(image, SensingShift(noise_std=10.0), np.random.default_rng(3), *colours) for _ in range(2)]
    np.testing.assert_array_equal(noisy[0], noisy[1])
    assert 8 < np.std(noisy[0].astype(float) - image[..., :3]) < 12
    assert not SensingShift().changes_images
    with pytest.raises(ValueError):
        SensingShift(mask_change_px=9)


def test_the_environment_perceives_through_the_shift(world, weights_dir):
    from push_planner.models.bundle import load_bundle
    bundle = load_bundle(weights_dir)
    plain = WorldEnvironment(world, bundle).start().features.vcom
    shifted = WorldEnvironment(world, bundle, shift=SensingShift(camera_offset_mm=10.0)).start().features.vcom
    assert np.subtract(shifted, plain) == pytest.approx([0.01, 0.0], abs=1e-3)


def test_a_farther_pcom_stays_where_the_world_accepts_one():
    from shapely.geometry import Point
    from push_sim import scenes
    polygon = ALL_SHIPPED.polygon('dev_wedge')
    region = scenes.pcom_region(polygon, box_fraction=1.0)
    for index in range(6):
        trial = make_trial('dev_wedge', index, Mode.FULL)
        for scale in (1.5, 3.0):
            offset = np.asarray(shifted_trial(trial, SensingShift(pcom_scale=scale), polygon).pcom_offset)
            assert region.contains(Point(*offset))
            ratio = np.linalg.norm(offset) / np.linalg.norm(trial.pcom_offset)
            assert 1.0 <= ratio <= scale + 1e-9
            np.testing.assert_allclose(offset, ratio * np.asarray(trial.pcom_offset))   # along the same line
    near = make_trial('dev_wedge', 0, Mode.FULL)
    assert shifted_trial(near, SensingShift(), polygon) is near


def test_a_physics_level_changes_the_world_and_keeps_perceptions_height():
    configuration, shift = robustness.FACTORS['object_height'].configure(0.04)
    assert configuration.world.object_thickness == 0.04 and configuration.perception.plane_height == 0.02
    configuration, _ = robustness.FACTORS['table_friction'].configure(2.0)
    assert configuration.world.table_friction == 2 * WorldConfig().table_friction and shift == SensingShift()


def test_a_level_shifts_the_given_configuration_not_the_shipped_one(tmp_path):
    base = RunConfiguration(world=dataclasses.replace(WorldConfig(), table_friction=0.8, push_speed=0.08))
    configuration, _ = robustness.FACTORS['table_friction'].configure(2.0, base)
    # A relative level multiplies the training value; the other fields stay the base's.
    assert configuration.world.table_friction == 2 * WorldConfig().table_friction
    assert configuration.world.push_speed == 0.08 and configuration.planner == base.planner


def test_config_and_set_reach_the_planner_and_bad_ones_are_refused(weights_dir, tmp_path, capsys):
    args = ['--factors', 'image_noise', '--trials', '1', '--shapes', 'dev_wedge', '--weights', str(weights_dir),
            '--processes', '1', '--out', str(tmp_path)]
    assert robustness.main([*args, '--set', 'refused_push_retries=9']) == 0
    document = json.loads((tmp_path / 'levels' / 'image_noise=0.json').read_text())
    assert document['configuration']['planner']['refused_push_retries'] == 9
    for bad in (['--set', 'no_such=1'], ['--set', 'refused_push_retries=-1'], ['--config', str(tmp_path / 'none.yaml')]):
        with pytest.raises(SystemExit):
            robustness.main([*args, *bad])
        assert '--config/--set' in capsys.readouterr().err


def test_a_shape_set_of_ones_own_runs_on_the_dev_split_only(weights_dir, tmp_path, capsys):
    shapes = tmp_path / 'thin.json'
    shapes.write_text(json.dumps({'name': 'thin', 'units': 'cm', 'shapes': {
        'thin_u': [[0, 0], [6, 0], [6, 5], [4, 5], [4, 2], [2, 2], [2, 5], [0, 5]]}}))
    args = ['--factors', 'mask_change', '--levels', '-1', '--trials', '1', '--weights', str(weights_dir),
            '--processes', '1', '--shape-set', str(shapes)]
    assert robustness.main([*args, '--out', str(tmp_path / 'dev')]) == 0
    document = json.loads((tmp_path / 'dev' / 'levels' / 'mask_change=-1.json').read_text())
    assert [trial['shape'] for trial in document['trials']] == ['thin_u']
    assert document['configuration']['shape_set']['name'] == 'thin'
    with pytest.raises(SystemExit):
        robustness.main([*args, '--split', 'test', '--out', str(tmp_path / 'test')])
    assert '--shape-set: shape set: the test split is the novel shapes only' in capsys.readouterr().err


def test_levels_runs_only_those_and_a_level_a_factor_lacks_is_refused(weights_dir, tmp_path, capsys):
    args = ['--factors', 'mask_change', '--trials', '1', '--shapes', 'dev_wedge', '--weights', str(weights_dir),
            '--processes', '1', '--out', str(tmp_path), '--set', 'calibrate_contour=true']
    assert robustness.main([*args, '--levels', '2']) == 0
    assert [p.name for p in (tmp_path / 'levels').glob('*.json')] == ['mask_change=2.json']
    trial = json.loads((tmp_path / 'levels' / 'mask_change=2.json').read_text())['trials'][0]
    # A calibrated run records the offset each push was planned with; the first has none yet.
    assert len(trial['contour_offset_mm']) == trial['stage1_steps'] + trial['stage2_steps'] > 1
    assert trial['contour_offset_mm'][0] == 0.0 and min(trial['contour_offset_mm']) < -3.0
    with pytest.raises(SystemExit):
        robustness.main([*args, '--levels', '3'])
    assert '--levels: [3.0] are not levels of mask_change ([-2, -1, 0, 1, 2])' in capsys.readouterr().err


def test_an_outline_calibrated_level_runs_with_the_offset_its_known_square_measured(weights_dir, tmp_path, capsys):
    from push_learning.evaluation.outline_calibration import calibrated_outline_offset
    assert calibrated_outline_offset(WorldConfig(), SensingShift(mask_change_px=-2)).offset_px == 2
    assert calibrated_outline_offset(WorldConfig(), SensingShift(mask_change_px=1)).offset_px == -1
    assert calibrated_outline_offset(WorldConfig()).offset_px == 0
    args = ['--factors', 'mask_change', '--trials', '1', '--shapes', 'dev_wedge', '--weights', str(weights_dir),
            '--processes', '1', '--levels', '-2', '0', '--calibrate-outline', '--out', str(tmp_path)]
    assert robustness.main(args) == 0
    assert 'mask_change=-2: success' in capsys.readouterr().out
    eroded = json.loads((tmp_path / 'levels' / 'mask_change=-2.json').read_text())['configuration']
    assert eroded['outline_calibration']['offset_px'] == 2
    assert eroded['perception']['segmentation']['outline_offset_px'] == 2
    # An offset of 0 records the configuration every run without the calibration records.
    unshifted = json.loads((tmp_path / 'levels' / 'mask_change=0.json').read_text())['configuration']
    assert unshifted['outline_calibration']['offset_px'] == 0
    assert 'outline_offset_px' not in unshifted['perception']['segmentation']


def test_the_suite_runs_reports_and_resumes(weights_dir, tmp_path, capsys):
    args = ['--factors', 'image_noise', 'table_friction', '--trials', '1', '--shapes', 'dev_wedge',
            '--weights', str(weights_dir), '--processes', '1', '--out', str(tmp_path)]
    assert robustness.main(args) == 0
    levels = sorted((tmp_path / 'levels').glob('*.json'))
    assert len(levels) == len(robustness.FACTORS['image_noise'].levels) + len(robustness.FACTORS['table_friction'].levels)
    document = json.loads((tmp_path / 'levels' / 'image_noise=10.json').read_text())
    assert document['configuration']['shift']['noise_std'] == 10.0 and len(document['trials']) == 1
    assert json.loads((tmp_path / 'levels' / 'table_friction=2.json').read_text())[
        'configuration']['world']['table_friction'] == 1.0
    trial = document['trials'][0]
    assert len(trial['pcom_error_mm']) == trial['stage1_steps'] + trial['stage2_steps'] > 0
    assert all(0 <= e < 100 for e in trial['pcom_error_mm'])
    assert document['summary']['pcom_error_median_mm']['1'] == trial['pcom_error_mm'][0]
    report = (tmp_path / 'robustness.md').read_text()
    assert '| Gaussian image noise [0..255] | 0* |' in report and (tmp_path / 'image_noise.png').stat().st_size > 0
    block = '\n'.join(robustness.readme_lines(list(robustness.read_levels(tmp_path).values())))
    assert '| Gaussian image noise [0..255] | 0*: ' in block and 'Below 0.9 with these weights' in block
    assert f'weights {weights_dir}' in block
    written = {path.name: path.read_text() for path in levels}
    capsys.readouterr()
    assert robustness.main(args) == 0         # resumes: every level is read back, none run again
    assert {path.name: path.read_text() for path in levels} == written
    # --report rewrites the same report from the level files alone, with its split and
    # trials (its factors in the suite's order, not --factors' order).
    (tmp_path / 'robustness.md').unlink()
    assert robustness.main(['--report', '--out', str(tmp_path)]) == 0
    rewritten = (tmp_path / 'robustness.md').read_text()
    assert sorted(rewritten.splitlines()) == sorted(report.splitlines()) and rewritten != report
    with pytest.raises(SystemExit):
        robustness.main(['--report', '--out', str(tmp_path / 'nothing')])
    assert 'no level results' in capsys.readouterr().err


def test_two_runs_compare_level_by_level_and_refuse_different_trials(weights_dir, tmp_path, capsys):
    common = ['--factors', 'mask_change', '--trials', '1', '--shapes', 'dev_wedge', '--weights', str(weights_dir),
              '--processes', '1']
    assert robustness.main([*common, '--out', str(tmp_path / 'paper')]) == 0
    assert robustness.main([*common, '--out', str(tmp_path / 'other')]) == 0
    assert robustness.main(['--compare', str(tmp_path / 'paper'), str(tmp_path / 'other'),
                            '--out', str(tmp_path / 'cmp')]) == 0
    table = (tmp_path / 'cmp' / 'comparison.md').read_text()
    rows = [line for line in table.splitlines() if line.startswith('| object region')]
    assert len(rows) == len(robustness.FACTORS['mask_change'].levels) and all('| +0 |' in r for r in rows)
    level = tmp_path / 'other' / 'levels' / 'mask_change=1.json'
    document = json.loads(level.read_text())
    document['trials'][0]['trial'] = 99
    level.write_text(json.dumps(document))
    with pytest.raises(SystemExit):
        robustness.main(['--compare', str(tmp_path / 'paper'), str(tmp_path / 'other'), '--out', str(tmp_path)])
    assert 'mask_change=1: the two runs ran different trials' in capsys.readouterr().err


def test_the_readmes_robustness_block_is_generated_from_the_committed_results():
    from push_learning.evaluation.publish import find_repo
    repo = find_repo(pathlib.Path(__file__))
    results = repo / 'docs' / 'results' / 'robustness'
    assert robustness.publish(results, repo / 'README.md', check=True) == 0, \
        f'run python -m push_learning.evaluation.robustness --out {results} --publish'


def test_the_unshifted_comparison_states_the_cost_and_refuses_other_trials(tmp_path):
    from push_learning.evaluation import robustness_comparison

    def cell(path, successes):
        trials = [{'shape': shape, 'trial': k, 'success': k < successes[shape]}
                  for shape in ('object1', 'object2') for k in range(10)]
        summary = {shape: {'success_rate': successes[shape] / 10} for shape in successes}
        path.write_text(json.dumps({'cell': {'key': 'full-proposed-n50', 'label': 'proposed, N = 50'},
                                    'summary': summary, 'trials': trials}))
        return path
    reference = cell(tmp_path / 'a.json', {'object1': 10, 'object2': 9})
    other = cell(tmp_path / 'b.json', {'object1': 9, 'object2': 9})
    lines = robustness_comparison.unshifted_lines(reference, other, ['paper', 'randomised'])
    assert '| paper | 1.00 | 0.90 | 0.950 ' in lines[4] and '| randomised | 0.90 | 0.90 | 0.900 ' in lines[5]
    assert 'costs +0.050 (over the 0.01 allowed)' in lines[-1]
    document = json.loads(other.read_text())
    document['trials'][0]['trial'] = 99
    other.write_text(json.dumps(document))
    with pytest.raises(ValueError, match='different trials'):
        robustness_comparison.unshifted_lines(reference, other, ['paper', 'randomised'])


def test_the_readmes_comparison_block_is_the_committed_comparison():
    """The shipped and the randomised weights on the same shifted and unshifted trials."""
    from push_learning.evaluation import robustness_comparison
    from push_learning.evaluation.publish import find_repo
    repo = find_repo(pathlib.Path(__file__))
    results = repo / 'docs' / 'results'
    cell = 'cells/full-proposed-n50.json'
    assert robustness_comparison.publish(results / 'robustness', results / 'randomised' / 'robustness',
                                         (results / cell, results / 'randomised' / cell), check=True,
                                         readme=repo / 'README.md') == 0, \
        'run python -m push_learning.evaluation.robustness --compare ... --publish (README: "Weights trained on randomised data")'


def test_levels_run_with_other_weights_files_are_flagged():
    from push_learning.evaluation.robustness import other_weights_lines
    level = {'provenance': {'weights_sha256': {'cap.pt': 'a' * 64, 'fde.pt': 'f' * 64}}}
    assert other_weights_lines([level], {'cap.pt': 'a' * 64, 'fde.pt': 'f' * 64}) == []
    warning = ' '.join(other_weights_lines([level], {'cap.pt': 'b' * 64, 'fde.pt': 'f' * 64}))
    assert 'Measured with other weights' in warning and 'cap.pt' in warning and 'fde.pt' not in warning
    assert 'a' * 16 in warning and 'b' * 16 in warning
