"""Typed numbers of the note on the planner near the table edge (docs/evaluation.md,
docs/diagnosis/edge_aim_dev/README.md), each checked against the result files it names."""
import json
import statistics
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
EVALUATION = ' '.join((REPO / 'docs/evaluation.md').read_text().split())    # prose reflowed
DIAGNOSIS = ' '.join((REPO / 'docs/diagnosis/edge_aim_dev/README.md').read_text().split())
DEV, TEST = 'docs/diagnosis/edge_aim_dev', 'docs/results/cells'
FEW_DEV = 'docs/diagnosis/stage1_refined_dev/table1_dev/proposed/cells'
EROSION = 'levels/mask_change=-2.json'
RERUN = 'docs/results/edge_aware_baseline/cells'
SUITE = 'docs/results/outline_calibration/randomised_calibrated'


def cell(path):
    return {(t['shape'], t['trial']): t for t in json.loads((REPO / path).read_text())['trials']}


def successes(path):
    return sum(t['success'] for t in cell(path).values())


def won_lost(first, second):
    a, b = cell(first), cell(second)
    assert a.keys() == b.keys()
    return (sum(b[k]['success'] and not a[k]['success'] for k in a),
            sum(a[k]['success'] and not b[k]['success'] for k in a))


def falls(path):
    return sum('fell off the table' in t['message'] for t in cell(path).values())


def stage1_mean(path):
    return statistics.fmean(t['stage1_steps'] for t in cell(path).values())


def test_dev_choice_numbers_are_the_cells():
    shipped, edge = f'{DEV}/shipped/cells/full-proposed-n50.json', f'{DEV}/edge/cells/full-proposed-n50.json'
    assert (successes(shipped), successes(edge), *won_lost(shipped, edge), falls(shipped), falls(edge)) == \
        (2085, 2095, 11, 1, 6, 1)
    assert 'N = 50 2085 -> 2095 of 2100 (11 won, 1 lost; falls 6 -> 1)' in EVALUATION
    assert '| both edge options | **2095 = 0.998** | 8.80 | 8.51 (9) | 1 | 0 | 3 | 11 / 1 |' in DIAGNOSIS
    assert f'{stage1_mean(shipped):.2f}' == '8.51' and f'{stage1_mean(edge):.2f}' == '8.80'
    # The stage-2 pushes of the successes: means 8.37 -> 8.51, and the share at 8 or fewer
    # that moves the pooled median from 8 to 9.
    pushes = {path: [t['stage2_steps'] for t in cell(path).values() if t['success']] for path in (shipped, edge)}
    assert [f'{statistics.fmean(p):.2f}' for p in pushes.values()] == ['8.37', '8.51']
    assert [statistics.median(p) for p in pushes.values()] == [8, 9]
    assert [f'{100 * sum(v <= 8 for v in p) / len(p):.1f}' for p in pushes.values()] == ['50.6', '49.9']
    assert '8.37 (8)' in DIAGNOSIS and '50.6 % of the successes took 8 or fewer before and 49.9 % after' in DIAGNOSIS
    for n, expected in ((10, (690, 693, 4, 1)), (3, (677, 676, 5, 6))):
        few, few_edge = f'{FEW_DEV}/full-proposed-n{n}.json', f'{DEV}/edge_few/cells/full-proposed-n{n}-edge.json'
        assert (successes(few), successes(few_edge), *won_lost(few, few_edge)) == expected
    assert 'N = 10 690 -> 693 of 700 (4 / 1), N = 3 677 -> 676 (5 / 6' in EVALUATION
    plain, edged = f'{DEV}/erosion_margin3deg/{EROSION}', f'{DEV}/erosion_margin3deg_edge/{EROSION}'
    assert (successes(plain), successes(edged), *won_lost(plain, edged), falls(plain), falls(edged)) == \
        (676, 680, 9, 5, 7, 0)
    assert '676 -> 680 of 700 (9 / 5, falls 7 -> 0)' in EVALUATION


def test_the_test_split_table_is_the_cells_paired_with_todays_rerun():
    for n, stored_successes in ((50, 694), (10, 689), (3, 680)):
        proposed, edge = f'{RERUN}/full-proposed-n{n}.json', f'{TEST}/full-proposed-n{n}-edge.json'
        won, lost = won_lost(proposed, edge)
        row = (f'| N = {n} | {successes(proposed)}/700 | **{successes(edge)}/700** | {won} / {lost} | '
               f'{falls(proposed)} -> {falls(edge)} | {stage1_mean(proposed):.2f} -> {stage1_mean(edge):.2f} |')
        assert row in EVALUATION, row
        assert successes(f'{TEST}/full-proposed-n{n}.json') == stored_successes
    reruns = [successes(f'{RERUN}/full-proposed-n{n}.json') for n in (50, 10, 3)]
    assert reruns == [695, 695, 680]    # N = 3 681 before the re-judgement of a fall (docs/evaluation.md)
    assert ('the reruns give 695, 695 and 680 successes (the N = 3 one 681 before a fall was re-judged, below) '
            'against the stored 694, 689 and 680') in EVALUATION


def test_the_randomised_suite_with_the_edge_options_reaches_095_at_every_level():
    plain, edged = f'{SUITE}_margin3deg/levels', f'{SUITE}_margin3deg_edge/levels'
    names = sorted(path.name for path in (REPO / plain).glob('*.json'))
    assert len(names) == 26 and names == sorted(path.name for path in (REPO / edged).glob('*.json'))
    counts = {name: won_lost(f'{plain}/{name}', f'{edged}/{name}') for name in names}
    assert (sum(w for w, _ in counts.values()), sum(l for _, l in counts.values())) == (86, 2)
    level_successes = {name: successes(f'{edged}/{name}') for name in names}
    assert min(level_successes.values()) == level_successes['mask_change=-2.json'] == 133
    assert min(level_successes.values()) / 140 >= 0.95
    assert sum(v == 140 for v in level_successes.values()) == 18
    assert counts['mask_change=-2.json'] == (6, 1) and successes(f'{plain}/mask_change=-2.json') == 128
    assert ('86 trials won and 2 lost over the 26 trained-range levels, -2 px 0.91 -> **0.95** (133 of 140: '
            '6 won, 1 lost), blur 2 px 0.95 -> 0.96, and 18 of the 26 levels at 140 of 140') in EVALUATION
    assert '86 trials won and 2 lost over the 26 levels' in ' '.join((REPO / 'README.md').read_text().split())
