"""The long-push PPE's typed prose numbers (docs/evaluation.md and the two folders' READMEs),
each checked against the result files they come from."""
import json
import re
from pathlib import Path

import pytest

from learning_support import cell_successes as successes, cell_trials as cell, reflowed

REPO = Path(__file__).resolve().parents[2]
DEV = REPO / 'docs/diagnosis/stage1_long_ppe'
TEST = REPO / 'docs/results/long_push_ppe'

EVALUATION = reflowed(REPO / 'docs/evaluation.md')
DEV_README = reflowed(DEV / 'README.md')
TEST_README = reflowed(TEST / 'README.md')


def stage1_mean(path):
    trials = cell(path)
    return f"{sum(t['stage1_steps'] for t in trials) / len(trials):.2f}"


def test_the_known_pcom_ceiling_is_the_diagnose_summaries():
    means = {}
    for travel in ('0.05', '0.07', '0.087'):
        text = (DEV / 'known_pcom' / f'travel_{travel}.txt').read_text()
        means[travel] = re.search(r'stage-1 pushes mean ([\d.]+)', text).group(1)
    assert (f"{means['0.05']} greedy pushes a trial with 5 cm pushes, {means['0.07']} with 7 cm, "
            f"{means['0.087']} with 8.7 cm") in EVALUATION
    assert (means['0.05'], means['0.07'], means['0.087']) == ('7.29', '6.00', '5.51')


def test_the_ppe_errors_are_ppe_accuracy_s():
    record = json.loads((DEV / 'ppe_accuracy.json').read_text())
    by_ppe = {Path(path).parent.name: groups for path, groups in record['results'].items()}
    long_first = 'first push over 3 cm'
    new = by_ppe['weights_long_push_ppe'][long_first]['pcom_mm_by_interaction'][0]
    shipped = by_ppe['weights'][long_first]['pcom_mm_by_interaction'][0]
    assert f"{new:.1f} mm off after a long first push against the shipped PPE's {shipped:.1f} mm" in EVALUATION


def test_the_dev_choice_numbers_are_the_cells():
    chosen, base = DEV / 'dev/lp_t0.087_w180', DEV / 'dev/base'
    counts = {n: (successes(chosen / f'full-proposed-n{n}.json'), successes(base / f'full-proposed-n{n}.json'))
              for n in (3, 10, 50)}
    assert (f"{counts[50][0]} of 700 against the shipped planner's {counts[50][1]} at N = 50, "
            f"{counts[3][0]} against {counts[3][1]} at N = 3 and {counts[10][0]} against {counts[10][1]} at N = 10"
            ) in EVALUATION
    pushes = stage1_mean(chosen / 'full-proposed-n50.json'), stage1_mean(base / 'full-proposed-n50.json')
    assert f'with {pushes[0]} greedy pushes a trial against {pushes[1]}' in EVALUATION
    shipped_long = stage1_mean(DEV / 'dev/ship_t0.087_w180/full-proposed-n50.json')
    assert f'(the shipped PPE with the same pushes: {shipped_long})' in EVALUATION
    twins = sum(t['planner_success'] and not t['success'] for t in cell(DEV / 'dev/lp_t0.087/full-proposed-n50.json'))
    assert f'but {twins} trials stopped at a perceived goal' in EVALUATION


@pytest.mark.parametrize('n', [3, 10, 50])
def test_the_test_split_rows_are_the_cells(n):
    new, stored = TEST / f'cells/full-proposed-n{n}.json', REPO / f'docs/results/cells/full-proposed-n{n}.json'
    here = TEST / f'shipped_here/cells/full-proposed-n{n}.json'
    for path in (new, stored, here):
        assert f'{successes(path)}/700' in TEST_README, path
    assert (f'{stage1_mean(new)} greedy pushes a trial against {stage1_mean(here)} (the committed cells: '
            f'{stage1_mean(stored)})') in TEST_README


def test_the_evaluation_summary_of_the_test_split_is_the_cells():
    new = {n: successes(TEST / f'cells/full-proposed-n{n}.json') for n in (3, 10, 50)}
    here = {n: successes(TEST / f'shipped_here/cells/full-proposed-n{n}.json') for n in (3, 10, 50)}
    assert (f'N = 3 {new[3]} against {here[3]}, N = 10 {new[10]} against {here[10]}, '
            f'N = 50 {new[50]} against {here[50]} of 700') in EVALUATION
    pushes = (stage1_mean(TEST / 'cells/full-proposed-n50.json'), stage1_mean(TEST / 'shipped_here/cells/full-proposed-n50.json'))
    totals = (pushes_a_trial(TEST / 'cells/full-proposed-n50.json')[1],
              pushes_a_trial(TEST / 'shipped_here/cells/full-proposed-n50.json')[1])
    assert (f'with {pushes[0]} greedy pushes a trial against {pushes[1]} (and {totals[0]} pushes in all '
            f'against {totals[1]} at N = 50') in EVALUATION


def pushes_a_trial(path):
    trials = cell(path)
    stage1 = sum(t['stage1_steps'] for t in trials) / len(trials)
    stage2 = sum(t['stage2_steps'] for t in trials) / len(trials)
    return f'{stage2:.2f}', f'{stage1 + stage2:.2f}'


def test_the_pushes_in_all_are_the_cells():
    stage2, total = {}, {}
    for n in (3, 10, 50):
        new = pushes_a_trial(TEST / f'cells/full-proposed-n{n}.json')
        here = pushes_a_trial(TEST / f'shipped_here/cells/full-proposed-n{n}.json')
        stage2[n], total[n] = (new[0], here[0]), (here[1], new[1])
    assert (f'{stage2[3][0]} against {stage2[3][1]} at N = 3, {stage2[10][0]} against {stage2[10][1]} at N = 10, '
            f'{stage2[50][0]} against {stage2[50][1]} at N = 50') in TEST_README
    assert (f'fall from {total[3][0]} to {total[3][1]}, {total[10][0]} to {total[10][1]} and '
            f'{total[50][0]} to {total[50][1]}') in TEST_README


EDGE = REPO / 'docs/results/long_push_ppe_edge'
EDGE_README = reflowed(EDGE / 'README.md')


def test_the_edge_rows_are_the_cells():
    counts = {n: [successes(path) for path in (EDGE / f'cells/full-proposed-n{n}.json',
                                               TEST / f'shipped_here/cells/full-proposed-n{n}.json',
                                               EDGE / f'edge_here/cells/full-proposed-n{n}.json')]
              for n in (3, 10, 50)}
    assert (f'N = 3 {counts[3][0]} against {counts[3][1]} (22 won, 11 lost), N = 10 {counts[10][0]} against '
            f'{counts[10][1]}, N = 50 {counts[50][0]} against {counts[50][1]} of 700') in EDGE_README
    assert (f'N = 3 {counts[3][0]}, N = 10 {counts[10][0]}, N = 50 {counts[50][0]} of 700 against the shipped '
            f"planner's {counts[3][1]}, {counts[10][1]}, {counts[50][1]} on the same machine") in EVALUATION
    assert f'give {counts[3][2]}, {counts[10][2]}, {counts[50][2]})' in EVALUATION
    assert all(new >= shipped for new, shipped, _ in counts.values())
    pushes = stage1_mean(EDGE / 'cells/full-proposed-n50.json'), stage1_mean(EDGE / 'edge_here/cells/full-proposed-n50.json')
    assert f'with {pushes[0]} greedy pushes a trial' in EVALUATION and float(pushes[0]) < 6
    assert f'{pushes[0]} greedy pushes a trial against the shipped planner' in EDGE_README
    assert f'the edge options alone ({pushes[1]} greedy pushes)' in EDGE_README
    totals = [pushes_a_trial(EDGE / f'cells/full-proposed-n{n}.json')[1] for n in (3, 10, 50)]
    assert f'{totals[0]}, {totals[1]}, {totals[2]} at N = 3, 10, 50' in EDGE_README
    dev = DEV / 'dev'
    dev_counts = [(successes(dev / f'long_edge/full-proposed-n{n}.json'), successes(dev / f'base/full-proposed-n{n}.json'))
                  for n in (3, 10, 50)]
    assert (f'{dev_counts[0][0]}, {dev_counts[1][0]}, {dev_counts[2][0]} of 700 at N = 3, 10, 50 with '
            f'{stage1_mean(dev / "long_edge/full-proposed-n50.json")} greedy pushes, against {dev_counts[0][1]}, '
            f'{dev_counts[1][1]}, {dev_counts[2][1]}') in EVALUATION
