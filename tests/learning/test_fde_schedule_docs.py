"""The typed numbers of docs/diagnosis/fde_schedule (its README, the README's paragraph and
docs/evaluation.md's), each checked against the result file it comes from."""
import hashlib
import json
from pathlib import Path

import pytest

from push_learning.evaluation.paired import by_trial, won_lost
from push_learning.evaluation.failures import failure_kind
from learning_support import cell_successes as successes, cell_trials as trials, reflowed, successes_by_shape

REPO = Path(__file__).resolve().parents[2]
FOLDER = REPO / 'docs/diagnosis/fde_schedule'


FOLDER_README = reflowed(FOLDER / 'README.md')
README = reflowed(REPO / 'README.md')
EVALUATION = reflowed(REPO / 'docs/evaluation.md')
SUMMARY = {run['run']: run for run in json.loads((FOLDER / 'summary.json').read_text())['runs']}


def fig10(name):
    series = json.loads((FOLDER / f'fig10/{name}/cells/fig10-fde.json').read_text())['series']
    return {(s['weights'], s['pcom_input']): s for s in series}


@pytest.mark.parametrize('run', ['A', 'B', 'D', 'E', 'C', 'F', 'G', 'F_vcom'])
def test_the_validation_rows_are_the_checkpoints_metrics(run):
    record = SUMMARY[run]
    pcom, vcom = record['validation']['pcom'], record['validation']['vcom']
    row = (f"| {record['epochs_run']} ({record['best_epoch']}) | {pcom['position_mm_mean']:.2f} | "
           f"{pcom['orientation_deg_mean']:.2f} ({pcom['orientation_deg_median']:.2f}) | "
           f"{vcom['orientation_deg_mean']:.2f} |")
    plain = FOLDER_README.replace('**', '')
    assert row in plain, row
    assert f'| {run} |' in plain


def test_the_chosen_run_is_the_lowest_validation_orientation_and_the_committed_weights():
    errors = {run: record['validation']['pcom']['orientation_deg_mean'] for run, record in SUMMARY.items()
              if run != 'F_vcom'}
    assert min(errors, key=errors.get) == 'F'
    cell = json.loads((FOLDER / 'fig10/schedule_fde/cells/fig10-fde.json').read_text())
    for name in ('fde.pt', 'fde_vcom.pt'):
        digest = hashlib.sha256((FOLDER / 'weights' / name).read_bytes()).hexdigest()
        assert cell['provenance']['runs'][-1]['weights_sha256'][name] == digest, name


def test_the_fig10_rows_are_the_cells():
    cells = {name: fig10(name) for name in ('paper_fde', 'footprint_fde', 'schedule_fde')}
    with_pcom = [cells[name][('fde.pt', 'pcom')] for name in cells]
    assert ('| with PCOM (fde.pt): position | ' + ' | '.join(f"{s['position_mm']['mean']:.2f} mm" for s in with_pcom)
            .replace(f"{with_pcom[2]['position_mm']['mean']:.2f} mm", f"**{with_pcom[2]['position_mm']['mean']:.2f} mm**")
            ) in FOLDER_README
    orientations = [f"{s['orientation_deg']['mean']:.2f}°" for s in with_pcom]
    assert f'| {orientations[0]} | {orientations[1]} | **{orientations[2]}** | 3.03° |' in FOLDER_README
    vcom = [f"{cells[name][('fde_vcom.pt', 'vcom')]['orientation_deg']['mean']:.2f}°" for name in cells]
    fed = [f"{cells[name][('fde.pt', 'vcom')]['orientation_deg']['mean']:.2f}°" for name in cells]
    assert ' | '.join(vcom) + ' | 3.77° |' in FOLDER_README
    assert ' | '.join(fed) + ' | – |' in FOLDER_README
    chosen = cells['schedule_fde']
    degrees, millimetres = orientations[2], f"{chosen[('fde.pt', 'pcom')]['position_mm']['mean']:.2f} mm"
    assert f'{degrees} and {millimetres} on Fig. 10' in EVALUATION
    assert f'**{degrees[:-1]}° and {millimetres}** (the paper 3.03° / 6.29 mm: orientation 0.04° over)' in README
    assert round(float(degrees[:-1]) - 3.03, 2) == 0.04
    assert all(s['count'] == 10877 for cell in cells.values() for s in cell.values())


@pytest.mark.parametrize('cell, label', [('full-proposed-n50', 'full task, N = 50'), ('rotate-proposed-n50', 'rotation'),
                                         ('translate-proposed-n50', 'translation')])
def test_the_dev_rows_are_the_cells(cell, label):
    base, new = FOLDER / f'dev/paper_fde/cells/{cell}.json', FOLDER / f'dev/schedule_fde/cells/{cell}.json'
    old_trials, new_trials = trials(base), trials(new)
    won, lost = won_lost(by_trial(old_trials), by_trial(new_trials))
    a, b = successes(base), successes(new)
    plain = FOLDER_README.replace('**', '')
    assert f'| {label} | {a}/700 = {a / 700:.3f} | {b}/700 = {b / 700:.3f} | {won} / {lost} |' in plain
    if cell == 'rotate-proposed-n50':
        assert f'({b} against {a} of 700, dev_big_quad' in EVALUATION and f'({b} against {a} of 700, dev_big_quad' in README
        by_shape = [successes_by_shape(ts)['dev_big_quad'] for ts in (old_trials, new_trials)]
        assert f'dev_big_quad {by_shape[1]} against {by_shape[0]}' in EVALUATION
        assert f'dev_big_quad {by_shape[0]} → {by_shape[1]} of 100' in FOLDER_README


def test_the_area_and_cost_figures_are_their_files():
    areas = json.loads((FOLDER / 'area_range.json').read_text())
    quad = areas['dev_shapes']['dev_big_quad']
    assert (f"its polygon {quad['area_cm2']:.1f} cm² against the training pushes' perceived areas, "
            f"p99 {areas['train_area_cm2']['p99']:.1f} cm², max {areas['train_area_cm2']['max']:.1f} cm²") in FOLDER_README
    assert f"at the training p99 of {areas['train_gyration_cm2']['p99']:.2f}" in FOLDER_README
    assert quad['area_cm2'] > areas['train_area_cm2']['max']
    paired = json.loads((FOLDER / 'benchmark_decision.json').read_text())['against']['results']['50']
    assert (f"at N = 50, {paired['median_ms']:.2f} ms against {paired['against_median_ms']:.2f} ms interleaved "
            f"(+{-paired['paired_difference_ms']:.2f} ms)") in FOLDER_README


@pytest.mark.parametrize('cell, label, base', [
    ('full-proposed-n50', 'full task, N = 50', REPO / 'docs/results/long_push_ppe/shipped_here/cells'),
    ('rotate-proposed-n50', 'rotation', FOLDER / 'test/paper_fde_here/cells'),
    ('translate-proposed-n50', 'translation', FOLDER / 'test/paper_fde_here/cells')])
def test_the_test_split_rows_are_the_cells(cell, label, base):
    old_trials, new_trials = trials(base / f'{cell}.json'), trials(FOLDER / f'test/schedule_fde/cells/{cell}.json')
    won, lost = won_lost(by_trial(old_trials), by_trial(new_trials))   # refuses cells of other trials
    a, b = (sum(t['success'] for t in ts) for ts in (old_trials, new_trials))
    plain = FOLDER_README.replace('**', '')
    assert f'| {label} | {a}/700 = {a / 700:.3f} | {b}/700 = {b / 700:.3f} | {won} / {lost} |' in plain
    rates = {shape: count / 100 for shape, count in successes_by_shape(new_trials).items()}   # 100 trials a shape
    assert all(sum(t['shape'] == shape for t in new_trials) == 100 for shape in rates)
    if cell == 'rotate-proposed-n50':
        assert f"rotation {b} against the shipped weights' {a} of 700 on the same machine" in README
        assert f'rotation {b} against {a} of 700 for the shipped weights on the same machine' in EVALUATION
        out_of_pushes = sum(failure_kind(t) == 'out_of_pushes' for t in new_trials)
        assert f'({out_of_pushes} of its {700 - b} rotation failures run out of pushes)' in FOLDER_README
        assert (f"object2 {rates['object2']:.2f}, object7 {rates['object7']:.2f}, object3 {rates['object3']:.2f}, "
                f"others {min(r for s, r in rates.items() if s not in ('object2', 'object3', 'object7')):.2f}–1.00"
                ) in FOLDER_README
    else:
        assert f'{min(rates.values()):.2f}–{max(rates.values()):.2f} |' in FOLDER_README
