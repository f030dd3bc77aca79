"""The typed numbers of docs/diagnosis/fde_ensemble_dev (its README, the README's sentence
and docs/evaluation.md's), each checked against the result file it comes from."""
import json
from pathlib import Path

import pytest

from push_learning.evaluation.paired import by_trial, won_lost
from push_learning.evaluation.provenance import sha256 as file_sha256
from learning_support import cell_successes as successes, cell_trials as trials, reflowed, successes_by_shape

REPO = Path(__file__).resolve().parents[2]
FOLDER = REPO / 'docs/diagnosis/fde_ensemble_dev'
SHIPPED = REPO / 'docs/diagnosis/fde_schedule/dev/paper_fde'
F2_ALONE = REPO / 'docs/diagnosis/fde_more_data/dev/more_data_fde'
RUNS = {'f2_and_paper': FOLDER / 'dev/f2_and_paper', 'four_fdes': FOLDER / 'dev/four_fdes'}
LABELS = {'f2_and_paper': "F2 + paper's", 'four_fdes': 'four FDEs'}
CELLS = {'rotation': 'rotate-proposed-n50', 'translation': 'translate-proposed-n50',
         'full task, N = 50': 'full-proposed-n50'}
MEMBERS = {'f2_and_paper': ['ros2_ws/src/push_planner/weights/fde.pt'],
           'four_fdes': ['ros2_ws/src/push_planner/weights/fde.pt', 'docs/diagnosis/fde_schedule/weights/fde.pt',
                         'docs/diagnosis/fde_more_data/weights/fde.pt']}
FIRST = {'f2_and_paper': 'docs/diagnosis/fde_more_data/weights/fde.pt',
         'four_fdes': 'docs/diagnosis/fde_footprint/weights/fde.pt'}

PLAIN = reflowed(FOLDER / 'README.md').replace('**', '')
README = reflowed(REPO / 'README.md')
EVALUATION = reflowed(REPO / 'docs/evaluation.md')


def cell(run, name):
    return run / 'cells' / f'{CELLS[name]}.json'


def sha256(relative):
    return file_sha256(REPO / relative)


@pytest.mark.parametrize('name', CELLS)
def test_the_success_table_is_the_cells(name):
    counts = [successes(cell(run, name)) for run in (SHIPPED, F2_ALONE, RUNS['f2_and_paper'], RUNS['four_fdes'])]
    row = f'| {name} | ' + ' | '.join(f'{count}/700' for count in counts) + ' |'
    assert row in PLAIN, row


@pytest.mark.parametrize('run', RUNS)
@pytest.mark.parametrize('name', CELLS)
def test_the_won_lost_table_is_the_trials(run, name):
    ensemble = by_trial(trials(cell(RUNS[run], name)))
    against_shipped = won_lost(by_trial(trials(cell(SHIPPED, name))), ensemble)
    against_f2 = won_lost(by_trial(trials(cell(F2_ALONE, name))), ensemble)
    row = (f'| {LABELS[run]}, {name.split(",")[0]} | {against_shipped[0]} / {against_shipped[1]} | '
           f'{against_f2[0]} / {against_f2[1]} |')
    assert row in PLAIN, row


@pytest.mark.parametrize('run', RUNS)
def test_each_cell_records_the_script_its_members_and_a_clean_commit(run):
    for name in CELLS:
        record = json.loads(cell(RUNS[run], name).read_text())['provenance']['runs'][-1]
        # run at 142d43d, where the script had its first name (57d2c4b renamed it)
        assert record['command'].startswith('python docs/diagnosis/fde_ensemble_dev/ensemble_reproduce.py ')
        assert record['code']['commit'].startswith('142d43d') and record['code']['clean']
        assert [m['path'] for m in record['fde_ensemble_members']] == MEMBERS[run]
        assert [m['sha256'] for m in record['fde_ensemble_members']] == [sha256(p) for p in MEMBERS[run]]
        assert record['weights_sha256']['fde.pt'] == sha256(FIRST[run])
        assert record['weights_sha256']['cap.pt'] == sha256('ros2_ws/src/push_planner/weights/cap.pt')


def test_the_by_shape_counts():
    runs = (SHIPPED, F2_ALONE, RUNS['f2_and_paper'], RUNS['four_fdes'])
    rotation = [successes_by_shape(trials(cell(run, 'rotation'))) for run in runs]
    translation = [successes_by_shape(trials(cell(run, 'translation'))) for run in runs]
    quad = [r['dev_big_quad'] for r in rotation]
    thin = [t['dev_thin_triangle'] for t in translation]
    wedge = [t['dev_wedge'] for t in translation]
    assert (f'rotation dev_big_quad {quad[0]} (shipped), {quad[1]} (F2), {quad[2]} and {quad[3]} '
            f'(the ensembles) of 100; translation dev_thin_triangle {thin[0]}, {thin[1]}, {thin[2]} and {thin[3]}, '
            f'dev_wedge {wedge[0]}, {wedge[1]}, {wedge[2]} and {wedge[3]}.') in PLAIN


def test_the_reading_quotes_the_tables():
    runs = (SHIPPED, RUNS['f2_and_paper'], RUNS['four_fdes'])
    rot, tra, full = ([successes(cell(run, name)) for run in runs] for name in CELLS)
    f2 = {name: won_lost(by_trial(trials(cell(F2_ALONE, name))), by_trial(trials(cell(RUNS['f2_and_paper'], name))))
          for name in CELLS}
    assert (f"(rotation {f2['rotation'][0]} won and {f2['rotation'][1]} lost against F2, translation "
            f"{f2['translation'][0]} and {f2['translation'][1]})") in PLAIN
    assert (f'(rotation {rot[1]} and {rot[2]} against {rot[0]}, translation {tra[1]} and {tra[2]} against {tra[0]}, '
            f'the full task {full[1]} and {full[2]} against {full[0]})') in PLAIN
    assert (f"F2 with the paper's FDE gives rotation {rot[1]} and translation {tra[1]} of 700 on the dev split, "
            f"against the shipped FDE's {rot[0]} and {tra[0]}") in README
    assert f'(rotation {rot[1]}, translation {tra[1]} of 700 on the dev split)' in EVALUATION


def test_the_cost_table_is_the_benchmarks():
    medians = {}
    for name, label in (('shipped', 'shipped'), ('f2_and_paper', "F2 + paper's"), ('four_fdes', 'four FDEs')):
        document = json.loads((FOLDER / f'benchmark_{name}.json').read_text())
        assert document['provenance']['code']['clean'] and document['provenance']['code']['commit'].startswith('57d2c4b')
        result = document['results']['50']
        medians[name] = result['median_ms']
        row = f"| {label} | {result['median_ms']:.2f} | {result['stages_ms']['FDE + choice']:.2f} |"
        assert row in PLAIN, row
    assert f"at {medians['f2_and_paper']:.2f} ms a decision against {medians['shipped']:.2f}" in README
    assert f"at {medians['f2_and_paper']:.2f} ms a decision:" in EVALUATION
    assert min(medians['f2_and_paper'], medians['four_fdes']) > 2.0     # "over the 2 ms goal"
