"""The per-push diagnosis (evaluation/diagnose.py) on a real episode with tiny models:
every executed push gets a row whose ground-truth fields agree with the episode."""
from __future__ import annotations

import json

import pytest

from push_planner.planner import PlannerConfig
from push_learning.evaluation import diagnose
from push_learning.evaluation.variants import parse_overrides


def test_diagnose_records_every_push_by_ground_truth(weights_dir, tmp_path, capsys):
    out = tmp_path / 'diagnosis.json'
    assert diagnose.main(['--experiment', 'full', '--trials', '1', '--shapes', 'dev_wedge', '--processes', '1',
                          '--samples', '10', '--weights', str(weights_dir), '--out', str(out),
                          '--set', 'candidate_gap=0.004', 'stage1_max_travel=0.05']) == 0
    printed = capsys.readouterr().out
    assert 'episodes 1, success' in printed and 'PPE PCOM error mm by push index' in printed
    document = json.loads(out.read_text())
    assert document['split'] == 'dev' and document['planner']['candidate_gap'] == 0.004
    assert document['provenance']['code']['commit']
    (episode,) = document['episodes']
    pushes = episode['pushes']
    assert len(pushes) == episode['stage1_steps'] + episode['stage2_steps'] > 0
    assert [p['stage'] for p in pushes] == sorted(p['stage'] for p in pushes)      # stage 1 first
    for push in pushes:
        assert 0 < push['length'] <= 0.1 and push['travel_before_contact'] >= 0 and push['ppe_error'] >= 0
        assert push['moved'] >= 0 and 0 <= push['turned_deg'] <= 180
        if push['stage'] == 1:
            assert push['length'] <= 0.012 + 0.05 + 0.01     # gap + the capped travel + a slanted-face back-off
        elif not push['fallback']:
            # 2.5 cm, or longer by the episode's back-offs (4 mm each, less at the pusher's
            # reach) where the executor refused the start.
            back_offs = (push['length'] - 0.025) / PlannerConfig().refused_push_back_off
            assert -1e-6 < back_offs < PlannerConfig().refused_push_retries + 1e-6
            assert 0 <= push['valid_fraction'] <= 1 and set(push['rejected']) >= {'misses', 'too_close'}
            assert push['fde_true_position_mm'] >= 0 and push['fde_planned_orientation_deg'] >= 0


def test_bad_overrides_are_refused():
    with pytest.raises(ValueError, match='NAME=VALUE'):
        parse_overrides(['no_such_field=1'])
    assert parse_overrides(['candidate_gap=null', 'proposal=uniform']) == {'candidate_gap': None,
                                                                         'proposal': 'uniform'}
