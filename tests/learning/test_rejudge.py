"""Stored trials judged again by today's success rule (push_learning.evaluation.rejudge):
a fall judged a success becomes a failure, the summary is recomputed by the function
that wrote it, the provenance says so, and the committed results need none."""
from __future__ import annotations

import json
import pathlib

import pytest

from push_learning.evaluation import closed_loop, rejudge, robustness
from push_learning.evaluation.reproduce import dump_cell

REPO = pathlib.Path(__file__).resolve().parents[2]
FELL = 'aborted: the object fell off the table'


def trial(shape, index, success, message='reached the goal in 3 + 4 pushes', stage2=4):
    return {'shape': shape, 'trial': index, 'success': success, 'planner_success': success, 'stage1_steps': 5,
            'stage2_steps': stage2, 'message': message, 'pcom_error_mm': [3.0, 2.0]}


def cell(trials):
    return {'cell': {'key': 'full-proposed-n50'}, 'context': {'split': 'test'}, 'provenance': {'runs': []},
            'summary': closed_loop.summarise(trials), 'trials': trials}


def level(trials):
    return {'factor': 'push_speed', 'label': 'pusher speed', 'level': 0.05, 'training': True,
            'provenance': {'command': 'x'}, 'summary': robustness.summarise_level(trials), 'trials': trials}


TRIALS = [trial('object1', 0, True), trial('object1', 1, True, FELL, stage2=9), trial('object1', 2, False, FELL),
          trial('object2', 0, True, stage2=6)]


@pytest.mark.parametrize('make, summarise', [(cell, closed_loop.summarise), (level, robustness.summarise_level)])
def test_a_fall_judged_a_success_becomes_a_failure(make, summarise):
    document = make(TRIALS)
    new, changed = rejudge.rejudged(document, summarise, ['docs/results'])
    assert [(t['shape'], t['trial']) for t in changed] == [('object1', 1)]
    assert [t['success'] for t in new['trials']] == [True, False, False, True]
    assert new['summary'] == summarise(new['trials']) != document['summary']
    record, = new['provenance']['rejudged']
    assert record['trials'] == [['object1', 1]] and record['command'].endswith('rejudge docs/results')
    assert document['trials'][1]['success'] is True          # the input is not changed in place
    again, none = rejudge.rejudged(new, summarise, [])
    assert none == [] and again is new


def test_a_summary_from_elsewhere_is_refused():
    document = cell(TRIALS)
    document['summary']['object1']['successes'] = 3
    with pytest.raises(ValueError, match='summary'):
        rejudge.rejudged(document, closed_loop.summarise, [])


def test_other_json_files_are_not_result_files():
    assert rejudge.writer({'trials': []}) is None
    assert rejudge.writer([1, 2]) is None
    assert rejudge.writer(cell(TRIALS))[0] is closed_loop.summarise


def test_the_command_rewrites_files_in_their_own_form(tmp_path, capsys):
    (tmp_path / 'cells').mkdir()
    (tmp_path / 'levels').mkdir()
    cell_path, level_path = tmp_path / 'cells' / 'a.json', tmp_path / 'levels' / 'b.json'
    cell_path.write_text(dump_cell(cell(TRIALS)))
    level_path.write_text(rejudge.level_text(level(TRIALS)))
    (tmp_path / 'other.json').write_text('{"trials": 3}')
    assert rejudge.main([str(tmp_path), '--check']) == 1
    assert 'would re-judge' in capsys.readouterr().out
    assert rejudge.main([str(tmp_path)]) == 0
    assert rejudge.main([str(tmp_path), '--check']) == 0
    stored = json.loads(cell_path.read_text())
    assert cell_path.read_text() == dump_cell(stored)       # one line per trial, as reproduce writes it
    assert stored['summary']['object1']['successes'] == 1
    assert json.loads(level_path.read_text())['summary']['success_rate'] == 0.5


def test_a_missing_path_is_an_error(tmp_path):
    with pytest.raises(SystemExit):
        rejudge.main([str(tmp_path / 'nothing')])


def test_no_published_result_counts_a_fall_as_a_success():
    assert rejudge.main([str(REPO / 'docs' / 'results'), '--check']) == 0


def test_the_dev_records_left_as_run_are_the_ones_docs_evaluation_counts(capsys):
    """docs/diagnosis keeps the dev runs as they were judged (docs/evaluation.md, "A fall
    judged a success"): one such trial in each of 18 files."""
    assert rejudge.main([str(REPO / 'docs' / 'diagnosis'), '--check']) == 1
    listed = [line for line in capsys.readouterr().out.splitlines() if line.startswith('would re-judge')]
    assert len(listed) == 18 and all(line.count(',') == 0 for line in listed)
    text = ' '.join((REPO / 'docs' / 'evaluation.md').read_text().split())
    assert '18 of their files hold one such trial each' in text
