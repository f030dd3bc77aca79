"""Cells of the same trials paired with a reference (push_learning.evaluation.paired)."""
from __future__ import annotations

import json

import pytest

from push_learning.evaluation import paired


def cell(tmp_path, name, outcomes):
    """A cell file whose trial k of object1 succeeded if outcomes[k] is 's', else fell off."""
    trials = [{'shape': 'object1', 'trial': k, 'success': o == 's', 'planner_success': o == 's',
               'stage1_steps': 4 + k, 'stage2_steps': 10 + k,
               'message': 'reached the goal in 1 + 1 pushes' if o == 's' else 'aborted: the object fell off the table'}
              for k, o in enumerate(outcomes)]
    path = tmp_path / f'{name}.json'
    path.write_text(json.dumps({'cell': {'key': name}, 'trials': trials}))
    return path


def test_each_run_is_counted_against_the_first(tmp_path, capsys):
    base, other = cell(tmp_path, 'base', 'ssff'), cell(tmp_path, 'other', 'sfss')
    assert paired.main([str(base), str(other), '--labels', 'base', 'changed']) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith('| run | success | stage-1 pushes, mean |') and 'fell off |' in lines[0]
    assert lines[2] == '| base | 2/4 = 0.500 | 5.50 | 10.5 | 2 | 0 / 0 |'
    assert lines[3] == '| changed | 3/4 = 0.750 | 5.50 | 12 | 1 | 2 / 1 |'


def test_cells_of_other_trials_are_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        paired.main([str(cell(tmp_path, 'base', 'ss')), str(cell(tmp_path, 'other', 'sss'))])
    assert 'not hold the same trials' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        paired.main([str(cell(tmp_path, 'base', 'ss'))])
