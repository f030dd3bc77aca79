"""docs/evaluation.md's table of issue 10's goals: every figure recomputed from the file
it comes from, and each verdict from the figures and the goal."""
import json
from pathlib import Path

import numpy as np
import pytest

from push_learning.evaluation.paper_results import TABLE1
from push_learning.evaluation.report import wilson_interval
from learning_support import cell_successes, cell_trials, reflowed, successes_by_shape

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / 'docs/results'
EVALUATION = reflowed(REPO / 'docs/evaluation.md')
QUICK_STAGE1 = 'refined-pcom-handover60mm-straight5deg'


def trials(name):
    return cell_trials(RESULTS / 'cells' / f'{name}.json')


def total(name):
    return cell_successes(RESULTS / 'cells' / f'{name}.json')


def rates(name):
    """{shape: success rate}, 100 trials a shape."""
    cell = trials(name)
    assert all(sum(t['shape'] == shape for t in cell) == 100 for shape in {t['shape'] for t in cell})
    return {shape: count / 100 for shape, count in sorted(successes_by_shape(cell).items())}


def span(values):
    return f'{min(values):.2f}–{max(values):.2f}'


def row(goal, measured, verdict):
    text = f'| {goal} | {measured} | {verdict} |'
    assert text in EVALUATION, text


@pytest.mark.parametrize('n, floor', [(50, 0.98), (10, 0.95)])
def test_table1_rows(n, floor):
    r = rates(f'full-proposed-n{n}')
    assert min(r.values()) >= floor
    row(f'Table I, N = {n} ≥ {floor:.2f} on every object', f'{span(r.values())} ({total(f"full-proposed-n{n}")} of 700)',
        'met')


def test_table1_n3_against_the_paper():
    r = rates('full-proposed-n3')
    assert all(ours >= paper for ours, paper in zip(r.values(), TABLE1[3]))
    row("Table I, N = 3 ≥ the paper's on every object",
        f"{span(r.values())} against {span(TABLE1[3])} ({total('full-proposed-n3')} of 700)", 'met')


def test_table2_and_table3_rows():
    rotation, translation = rates('rotate-proposed-n50'), rates('translate-proposed-n50')
    assert [s for s, v in rotation.items() if v < 0.98] == ['object3'] and rotation['object3'] == 0.97
    row('Table II, proposed ≥ 0.98 on every object',
        f"{span(rotation.values())} ({total('rotate-proposed-n50')} of 700; object3 0.97)",
        'missed on object3 by 1 trial')
    below = [s for s, v in translation.items() if v < 0.98]
    row('Table III, proposed ≥ 0.98 on every object',
        f"{span(translation.values())} ({total('translate-proposed-n50')} of 700; object1 {translation['object1']:.2f}, "
        f"object7 {translation['object7']:.2f})", f'missed on {len(below)} of 7 objects')


def test_test_model_rows():
    known_t, proposed_t = total('translate-known_pcom-n50'), total('translate-proposed-n50')
    known_r, proposed_r = total('rotate-known_pcom-n50'), total('rotate-proposed-n50')
    assert known_t >= proposed_t and proposed_r - known_r == 1
    row('test model 1 (known PCOM) ≥ proposed, pooled',
        f'translation {known_t} against {proposed_t}, rotation {known_r} against {proposed_r}',
        'translation met; rotation missed by 1 trial')
    vcom_r = total('rotate-pcom_is_vcom-n50')
    assert vcom_r <= proposed_r
    row('test model 2 (PCOM = VCOM) ≤ proposed in rotation', f'{vcom_r} against {proposed_r}', 'met')
    row('test model 3 (no FDE) reported',
        f"rotation {total('rotate-no_fde-n50')}, translation {total('translate-no_fde-n50')} of 700", 'reported')


def test_fig10_rows():
    series = {(s['weights'], s['pcom_input']): s
              for s in json.loads((RESULTS / 'cells/fig10-fde.json').read_text())['series']}
    shipped = series[('fde.pt', 'pcom')]
    f2 = {(s['weights'], s['pcom_input']): s for s in json.loads(
        (REPO / 'docs/diagnosis/fde_more_data/fig10/more_data_fde/cells/fig10-fde.json').read_text())['series']}
    f2 = f2[('fde.pt', 'pcom')]
    miss = shipped['orientation_deg']['mean'] - 3.03
    assert f2['orientation_deg']['mean'] <= 3.03 and f2['position_mm']['mean'] <= 6.29
    row('Fig. 10, FDE with PCOM ≤ 6.29 mm and ≤ 3.03°',
        f"shipped FDE {shipped['position_mm']['mean']:.2f} mm, {shipped['orientation_deg']['mean']:.2f}°; "
        f"extension F2 {f2['position_mm']['mean']:.2f} mm, {f2['orientation_deg']['mean']:.2f}°",
        f'shipped: orientation missed by {miss:.2f}°; met by F2 (not shipped)')
    vcom = series[('fde_vcom.pt', 'vcom')]
    assert vcom['orientation_deg']['mean'] > shipped['orientation_deg']['mean']
    row('Fig. 10, FDE with PCOM better than with VCOM on orientation',
        f"{shipped['orientation_deg']['mean']:.2f}° against {vcom['orientation_deg']['mean']:.2f}°", 'met')


def test_valid_fraction_decision_time_and_stage2_pushes():
    valid = np.mean([t['valid_fraction_mean'] for t in trials('full-proposed-n50') if t['valid_fraction_mean'] is not None])
    assert valid >= 0.6
    row('CAP valid fraction ≥ 0.6 at N = 50', f'{valid:.2f} (Table I N = 50, mean over trials)', 'met')
    median_ms = json.loads((RESULTS / 'benchmark_decision.json').read_text())['results']['50']['median_ms']
    assert median_ms <= 2.0
    row('stage-2 decision ≤ 2 ms at N = 50, one core', f'{median_ms:.2f} ms median', 'met')
    by_shape = {}
    for t in trials('full-proposed-n50'):
        if t['success']:
            by_shape.setdefault(t['shape'], []).append(t['stage2_steps'])
    medians = [float(np.median(v)) for v in by_shape.values()]
    assert max(medians) <= 14 and min(medians) <= 8
    row('median stage-2 pushes no worse than 8–14 per object (Table I N = 50)', f'{min(medians):.0f}–{max(medians):.0f}',
        'met')


def test_stage1_row():
    shipped = np.mean([t['stage1_steps'] for t in trials('full-proposed-n50')])
    quick = np.mean([t['stage1_steps'] for t in trials(f'full-proposed-n50-{QUICK_STAGE1}')])
    counts = {n: (total(f'full-proposed-n{n}-{QUICK_STAGE1}'), total(f'full-proposed-n{n}')) for n in (50, 10, 3)}
    assert quick < 6 <= shipped and counts[50][0] == counts[50][1]
    assert counts[10][0] < counts[10][1] and counts[3][0] < counts[3][1]
    row('stage-1 pushes < 6 a trial without lowering any success rate (an extension row)',
        f'shipped {shipped:.2f}; extension {quick:.2f} at N = 50 ({counts[50][0]} of 700, as shipped), but N = 10 '
        f'{counts[10][0]} against {counts[10][1]}, N = 3 {counts[3][0]} against {counts[3][1]}',
        'missed: met at N = 50 only')


def test_the_why_paragraph_quotes_its_files():
    assert f"(3.5 cm pushes, an extension row, give {total('translate-proposed-n50-push35mm')} of 700)" in EVALUATION
    low, high = wilson_interval(97, 100)
    assert f'(95 % Wilson intervals {low:.2f}–{high:.2f} for 97 of 100)' in EVALUATION
    # the stage-2 row of the translation diagnosis with the shipped 4 mm gap: object moved, turned (medians)
    stage2 = next(line.split() for line in (REPO / 'docs/diagnosis/translate_gap0.004.txt').read_text().splitlines()
                  if line.split()[:1] == ['2'])
    moved, turned = float(stage2[4]), float(stage2[7])
    assert round(moved) == 18 and round(turned, 1) == 6.5
    assert 'moves the object about 18 mm and turns it about 6.5°' in EVALUATION


def test_the_readme_points_at_the_table():
    title = "Issue 10's goals on the test split, where they stand"
    assert f'## {title}' in (REPO / 'docs/evaluation.md').read_text()
    assert f'table "{title}" in docs/evaluation.md' in reflowed(REPO / 'README.md')
