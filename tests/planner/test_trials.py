"""The evaluation's splits and trials: stable draws, a test seed range kept apart."""
from __future__ import annotations

import math

import pytest

from push_planner.episode import Mode
from push_learning.evaluation import trials
from push_learning.evaluation.plan import CELLS, TABLE1_SAMPLES
from push_sim import scenes, shapes


def test_splits_are_the_dev_and_novel_shapes():
    assert set(trials.SPLITS['test'].shapes) == set(shapes.NOVEL_SHAPES)
    assert set(trials.SPLITS['dev'].shapes) == set(shapes.DEV_SHAPES)
    assert not set(shapes.DEV_SHAPES) & (set(shapes.NOVEL_SHAPES) | set(shapes.TRAINING_SHAPES))
    assert trials.SPLITS['test'].seed in trials.TEST_SEEDS and trials.SPLITS['dev'].seed not in trials.TEST_SEEDS


def test_test_seeds_only_for_the_test_split():
    trials.check_seed('test', trials.TEST_SEED)
    trials.check_seed('dev', 0)
    with pytest.raises(ValueError, match='reserved for the test split'):
        trials.check_seed('dev', trials.TEST_SEED + 5)
    with pytest.raises(ValueError, match='not a test seed'):
        trials.check_seed('test', 1)


def test_a_trial_depends_on_its_shape_name_not_on_the_set():
    first = trials.make_trial('dev_hook', 4, Mode.FULL, seed=3)
    assert trials.make_trial('dev_hook', 4, Mode.FULL, seed=3) == first
    assert trials.make_trial('dev_hook', 5, Mode.FULL, seed=3) != first
    assert trials.make_trial('dev_hook', 4, Mode.FULL, seed=4) != first
    # The key is fixed by the name (crc32), so adding shapes to a split changes no trial.
    assert trials.shape_key('dev_hook') == __import__('zlib').crc32(b'dev_hook')
    assert len({trials.shape_key(name) for name in shapes.ALL_SHAPES}) == len(shapes.ALL_SHAPES)


@pytest.mark.parametrize('mode', list(Mode))
def test_trials_follow_the_paper(mode):
    for index in range(20):
        trial = trials.make_trial('dev_cross', index, mode, seed=1)
        polygon = shapes.get_shape(trial.shape)
        assert scenes.fits_on_table(polygon, trial.pose)
        assert max(abs(v) for v in trial.target_xy) <= scenes.POSITION_RANGE
        if mode == Mode.ROTATE:
            assert trial.pose[:2] == (0.0, 0.0) == trial.target_xy
        elif mode == Mode.TRANSLATE:
            assert trial.target_xy == (0.0, 0.0)
        assert -math.pi <= trial.pose[2] <= math.pi and 0 <= trial.episode_seed < 2 ** 31


def test_the_plan_has_the_papers_cells():
    table1 = [c for c in CELLS.values() if c.table == 'table1']
    assert [c.variant.num_samples for c in table1] == list(TABLE1_SAMPLES) == [3, 10, 50, 100, 200, 300, 400, 500]
    for table, experiment in (('table2', 'rotate'), ('table3', 'translate')):
        rows = {c.variant.configuration.name.lower() for c in CELLS.values() if c.table == table}
        assert rows == {'proposed', 'known_pcom', 'pcom_is_vcom', 'no_fde'}
        assert all(c.experiment == experiment and c.variant.num_samples == 50
                   for c in CELLS.values() if c.table == table)
    assert {'full-uniform-fde-n50', 'full-uniform-fde-n200', 'full-uniform-fde-n1000', 'full-stage1-only',
            'full-proposed-n50-means'} <= set(CELLS)
    assert not any(c.variant.component_means for c in CELLS.values() if c.table.startswith('table'))


def test_long_stage2_pushes_are_an_extension_apart_from_the_papers_rows():
    from push_learning.evaluation.plan import LONG_STAGE2_PUSH
    long_push = CELLS['translate-proposed-n50-push35mm']
    assert long_push.table == 'extensions' and long_push.variant.stage2_push_length == LONG_STAGE2_PUSH
    config = long_push.variant.planner_config()
    assert config.push_length == config.subgoal_translation == LONG_STAGE2_PUSH
    assert '3.5 cm stage-2 pushes' in long_push.variant.label
    assert long_push.variant.as_dict()['stage2_push_length'] == LONG_STAGE2_PUSH
    # every paper row keeps the paper's 2.5 cm push and sub-goal step, and its cell files their old form
    for cell in CELLS.values():
        if cell.table.startswith('table'):
            assert cell.variant.stage2_push_length is None and 'stage2_push_length' not in cell.variant.as_dict()
            assert cell.variant.planner_config().push_length == 0.025
            assert cell.variant.planner_config().subgoal_translation == 0.025


USER_SET = {'name': 'workshop', 'units': 'cm',
            'shapes': {'block': [[0, 0], [6, 0], [6, 3], [0, 3]],
                       'ell': [[0, 0], [5, 0], [5, 2], [2, 2], [2, 5], [0, 5]]}}


def user_set_file(tmp_path, shapes_cm, name='set.json'):
    path = tmp_path / name
    path.write_text(__import__('json').dumps({**USER_SET, 'shapes': shapes_cm}))
    return str(path)


def test_a_shipped_task_draws_the_same_trials_as_before():
    """The committed results' trials: a Task on the split's set is make_trial by name."""
    task = trials.task_for(trials.SPLITS['dev'], Mode.ROTATE)
    drawn = task.trials(3)
    assert drawn == [trials.make_trial(name, i, Mode.ROTATE, seed=trials.DEV_SEED)
                     for name in sorted(shapes.DEV_SHAPES) for i in range(3)]
    assert all(t.reset_shape == t.shape for t in drawn)
    assert task.record()['shape_set'] == {'name': 'dev', 'source': 'shipped', 'sha256': None,
                                          'shapes': sorted(shapes.DEV_SHAPES)}


def test_adding_a_shape_to_a_user_set_changes_no_existing_trial(tmp_path):
    small = trials.split_with_shape_set('dev', user_set_file(tmp_path, {'block': USER_SET['shapes']['block']}, 'a.json'))
    large = trials.split_with_shape_set('dev', user_set_file(tmp_path, USER_SET['shapes'], 'b.json'))
    before = trials.task_for(small, Mode.FULL).trials(5)
    after = trials.task_for(large, Mode.FULL).trials(5)
    assert [t for t in after if t.shape == 'block'] == before
    assert {t.shape for t in after} == {'block', 'ell'}
    polygon = large.shape_set.polygon('ell')
    assert all(scenes.fits_on_table(polygon, t.pose) for t in after if t.shape == 'ell')
    assert isinstance(after[0].reset_shape, tuple) and len(after[0].reset_shape) == 4   # the sim gets the polygon


def test_the_test_split_takes_no_other_shape_set(tmp_path):
    with pytest.raises(ValueError, match='the test split is the novel shapes only'):
        trials.split_with_shape_set('test', user_set_file(tmp_path, USER_SET['shapes']))
    assert trials.split_with_shape_set('test', 'novel').shapes == trials.SPLITS['test'].shapes
