"""Failed trials sorted by how they ended (push_learning.evaluation.failures)."""
from __future__ import annotations

import json
import pathlib

import pytest

from push_learning.evaluation import failures

RESULTS = pathlib.Path(__file__).resolve().parents[2] / 'docs' / 'results'


def trial(shape='object1', success=False, planner_success=False, message=''):
    return {'shape': shape, 'success': success, 'planner_success': planner_success, 'message': message}


@pytest.mark.parametrize('record, kind', [
    (trial(success=True, planner_success=True, message='reached the goal in 3 + 4 pushes'), None),
    (trial(planner_success=True, message='reached the goal in 3 + 4 pushes'), 'perceived_at_goal'),
    (trial(message='not within tolerance after 20 stage-2 pushes'), 'out_of_pushes'),
    (trial(message='aborted: the object fell off the table'), 'fell_off'),
    (trial(message='aborted: perception after the push: 2 saturated regions of [4, 9] pixels; expected one object'),
     'perception'),
    (trial(message='aborted at the start: perception: 2 saturated regions of [4, 9] pixels'), 'perception'),
    (trial(message='aborted: push rejected: start: the pusher (radius 0.01 m) overlaps the object'), 'push_refused'),
    (trial(message='none of 3 x 50 sampled pushes, nor a greedy push, can be executed'), 'no_push'),
    (trial(message='cancelled'), 'other'),
])
def test_each_ending_has_its_kind(record, kind):
    assert failures.failure_kind(record) == kind


def test_counts_tables_and_lines_list_kinds_and_shapes_in_order():
    trials = ([trial('object6', message='not within tolerance after 20 stage-2 pushes')] * 3
              + [trial('object2', message='aborted: the object fell off the table')] * 2
              + [trial('object1', success=True)] * 5)
    assert failures.failure_counts(trials) == {'out_of_pushes': 3, 'fell_off': 2}
    assert failures.failures_by_shape(trials) == {'object6': 3, 'object2': 2}
    assert failures.describe(trials) == '3 out of pushes, 2 fell off; most in object6 (3), object2 (2)'
    table = failures.table_lines([('level a', trials), ('clean', trials[5:])])
    assert len(table) == 3                      # header, rule, one row: the clean level has no failures
    assert table[2] == '| level a | 10 | 5 | 3 | 2 | object6 3, object2 2 |'
    assert failures.describe(trials[5:]) == '' and failures.table_lines([('clean', trials[5:])]) == []


def test_every_committed_failure_has_a_known_kind():
    # The result files the README is generated from: a message this module does not know
    # (a new way for an episode to end) would be counted as 'other' and hide there.
    files = sorted(RESULTS.glob('cells/*.json')) + sorted(RESULTS.glob('**/levels/*.json'))
    assert len(files) > 40
    failed = 0
    for path in files:
        document = json.loads(path.read_text())
        for record in document.get('trials', []):
            if 'message' in record and not record['success']:
                failed += 1
                assert failures.failure_kind(record) != 'other', (path.name, record['message'])
    assert failed > 1000


def test_the_command_prints_a_table_and_refuses_other_files(tmp_path, capsys):
    level = tmp_path / 'level.json'
    level.write_text(json.dumps({'factor': 'mask_change', 'level': -2.0,
                                 'trials': [trial(message='aborted: the object fell off the table')]}))
    assert failures.main([str(level)]) == 0
    assert '| mask_change=-2 | 1 | 1 | 1 |' in capsys.readouterr().out
    other = tmp_path / 'other.json'
    other.write_text('{"rows": []}')
    with pytest.raises(SystemExit):
        failures.main([str(other)])
    assert 'not a cell or level result file' in capsys.readouterr().err
