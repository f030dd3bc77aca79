"""The typed numbers of docs/diagnosis/fde_more_data (its README, the README's paragraph and
docs/evaluation.md's), each checked against the result file it comes from."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from push_learning.evaluation.failures import failure_kind
from push_learning.evaluation.paired import by_trial, won_lost
from push_learning.evaluation.provenance import sha256
from learning_support import cell_successes as successes, cell_trials as trials, reflowed, successes_by_shape

REPO = Path(__file__).resolve().parents[2]
FOLDER = REPO / 'docs/diagnosis/fde_more_data'
SCHEDULE = REPO / 'docs/diagnosis/fde_schedule'

FOLDER_README = reflowed(FOLDER / 'README.md')
PLAIN = FOLDER_README.replace('**', '')
README = reflowed(REPO / 'README.md')
EVALUATION = reflowed(REPO / 'docs/evaluation.md')
SUMMARY = json.loads((FOLDER / 'summary.json').read_text())
PAPER_POSITION_MM, PAPER_ORIENTATION_DEG = 6.29, 3.03
VALIDATION_ROWS = [('paper_fde', "paper's FDE (shipped)"), ('footprint_fde', '`../fde_footprint` (256 wide)'),
                   ('schedule_fde', 'F (`../fde_schedule`)'), ('more_data_fde', 'F2 (this folder)')]


def series(path):
    document = json.loads(path.read_text())
    return {(s['weights'], s['pcom_input']): s for s in document['series']}, document


def mean(cell, weights, source, axis):
    return cell[(weights, source)][axis]['mean']


@pytest.mark.parametrize('name, label', VALIDATION_ROWS)
def test_the_validation_stream_rows_are_the_cells(name, label):
    cell, document = series(FOLDER / f'validation/{name}/cells/fig10-fde.json')
    assert document['context'] == {'heldout_seed': 57002, 'sequences': 4000, 'stored_sequences': 4000,
                                   'pushes': 22033}
    row = (f"| {label} | {'114,000' if name == 'more_data_fde' else '57,000'}"
           f"{' sequences' if name == 'paper_fde' else ''} | {mean(cell, 'fde.pt', 'pcom', 'position_mm'):.2f} mm | "
           f"{mean(cell, 'fde.pt', 'pcom', 'orientation_deg'):.2f}° | {mean(cell, 'fde.pt', 'vcom', 'orientation_deg'):.2f}° |")
    assert row in PLAIN, row
    assert SUMMARY['validation_stream'][name]['weights_sha256'] == document['provenance']['runs'][0]['weights_sha256']


def test_the_choice_is_the_lowest_validation_error_and_the_committed_weights():
    errors = {name: mean(series(FOLDER / f'validation/{name}/cells/fig10-fde.json')[0], 'fde.pt', 'pcom',
                         'orientation_deg') for name, _ in VALIDATION_ROWS}
    assert min(errors, key=errors.get) == 'more_data_fde'
    f, f2 = f"{errors['schedule_fde']:.2f}°", f"{errors['more_data_fde']:.2f}°"
    assert f"validation stream no FDE trained on (`fde_accuracy --heldout-seed 57002`: {f2} against F's {f})" in README
    assert f"stream of its own seed, {f2} against F's {f})" in EVALUATION
    _, document = series(FOLDER / 'fig10/more_data_fde/cells/fig10-fde.json')
    hashes = document['provenance']['runs'][-1]['weights_sha256']
    assert hashes['fde.pt'] == sha256(FOLDER / 'weights/fde.pt')
    assert hashes['fde_vcom.pt'] == sha256(SCHEDULE / 'weights/fde_vcom.pt')


def test_the_fig10_rows_are_the_cells_and_within_the_paper():
    paper, _ = series(SCHEDULE / 'fig10/paper_fde/cells/fig10-fde.json')
    f, _ = series(SCHEDULE / 'fig10/schedule_fde/cells/fig10-fde.json')
    f2, document = series(FOLDER / 'fig10/more_data_fde/cells/fig10-fde.json')
    assert document['context']['heldout_seed'] == 57001 and document['context']['pushes'] == 10877
    cells = (paper, f, f2)
    position = [f"{mean(c, 'fde.pt', 'pcom', 'position_mm'):.2f} mm" for c in cells]
    orientation = [f"{mean(c, 'fde.pt', 'pcom', 'orientation_deg'):.2f}°" for c in cells]
    vcom = [f"{mean(c, 'fde_vcom.pt', 'vcom', 'orientation_deg'):.2f}°" for c in cells]
    assert f"| with PCOM (fde.pt): position | {' | '.join(position)} | 6.29 mm |" in PLAIN
    assert f"| with PCOM (fde.pt): orientation | {' | '.join(orientation)} | 3.03° |" in PLAIN
    assert f"| with VCOM (fde_vcom.pt): orientation | {' | '.join(vcom)} | 3.77° |" in PLAIN
    degrees, millimetres = mean(f2, 'fde.pt', 'pcom', 'orientation_deg'), mean(f2, 'fde.pt', 'pcom', 'position_mm')
    assert degrees <= PAPER_ORIENTATION_DEG and millimetres <= PAPER_POSITION_MM      # what "within" says
    assert degrees < mean(f2, 'fde_vcom.pt', 'vcom', 'orientation_deg')
    assert f'({degrees:.2f}° against 3.03°, {millimetres:.2f} mm against 6.29 mm)' in FOLDER_README
    assert f'**{degrees:.2f}° and {millimetres:.2f} mm on Fig. 10\'s held-out set, within the paper\'s 3.03° / ' \
           f'6.29 mm** (VCOM {vcom[2]})' in README
    assert f'gives {degrees:.2f}° and {millimetres:.2f} mm on Fig. 10\'s held-out set, within the paper\'s' in EVALUATION


@pytest.mark.parametrize('cell, label', [('full-proposed-n50', 'full task, N = 50'), ('rotate-proposed-n50', 'rotation'),
                                         ('translate-proposed-n50', 'translation')])
def test_the_dev_rows_are_the_cells(cell, label):
    base = SCHEDULE / f'dev/paper_fde/cells/{cell}.json'
    new = FOLDER / f'dev/more_data_fde/cells/{cell}.json'
    earlier = SCHEDULE / f'dev/schedule_fde/cells/{cell}.json'
    won, lost = won_lost(by_trial(trials(base)), by_trial(trials(new)))
    a, b = successes(base), successes(new)
    assert f'| {label} | {a}/700 = {a / 700:.3f} | {b}/700 = {b / 700:.3f} | {won} / {lost} | {successes(earlier)} |' \
        in PLAIN


def shape_successes(path, shape):
    return successes_by_shape(trials(path))[shape]


def test_the_by_shape_counts_and_the_readme_sentences_are_the_cells():
    cells = {run: {cell: (SCHEDULE if run != 'more_data_fde' else FOLDER) / f'dev/{run}/cells/{cell}-proposed-n50.json'
                   for cell in ('full', 'rotate', 'translate')} for run in ('paper_fde', 'schedule_fde', 'more_data_fde')}
    quad = [shape_successes(cells[run]['rotate'], 'dev_big_quad') for run in ('more_data_fde', 'paper_fde', 'schedule_fde')]
    assert f'(%d against %d of 100; F %d)' % tuple(quad) in FOLDER_README
    for shape in ('dev_thin_triangle', 'dev_wedge'):
        ours, shipped = (shape_successes(cells[run]['translate'], shape) for run in ('more_data_fde', 'paper_fde'))
        assert f'{shape} ({ours} against {shipped}' in FOLDER_README
    rotate, translate, full = (successes(cells['more_data_fde'][c]) for c in ('rotate', 'translate', 'full'))
    rotate0, translate0, full0 = (successes(cells['paper_fde'][c]) for c in ('rotate', 'translate', 'full'))
    assert (f'(rotation {rotate}, translation {translate} against {rotate0} and {translate0} of 700, full task {full} '
            f'against {full0})') in README
    assert f'(rotation {rotate}, translation {translate} against {rotate0} and {translate0} of 700)' in EVALUATION


def test_the_training_record_is_the_checkpoints():
    run = SUMMARY['run']
    own = run['own_validation_split']['pcom']
    assert run['code_version'] == '0.1.0+gedefd81'
    assert run['dataset_counts']['sequences'] == 114000 and run['dataset_counts']['pushes'] == 626009
    assert f"at edefd81 (clean), one torch thread, {run['seconds']:,.0f} s, best epoch {run['best_epoch'] + 1} of " \
           f"{run['epochs_run']}" in FOLDER_README
    assert f"{run['val_pushes']:,} pushes) {own['position_mm_mean']:.2f} mm and {own['orientation_deg_mean']:.2f}°" \
        in FOLDER_README
    assert "114,000 sequences, 626,009 pushes" in FOLDER_README
    _, _, options = run['command'].partition('--out ')
    assert options.split(' ', 1)[1].replace(' --no-progress', '') in FOLDER_README     # the options as documented


EXECUTED = json.loads((FOLDER / 'executed_pushes.json').read_text())
EXECUTED_ROWS = [('shipped', "paper's FDE (shipped)", 'paper_fde'), ('footprint', '`../fde_footprint` (256 wide)', None),
                 ('F', 'F', 'schedule_fde'), ('F2', 'F2', 'more_data_fde')]
DIAGNOSED_AT = {'footprint': '0.1.0+ga433333'}      # the others at 166589a; the README says which


@pytest.mark.parametrize('run, label, folder', EXECUTED_ROWS)
def test_the_executed_push_rows_are_the_diagnoses(run, label, folder):
    record = EXECUTED['runs'][run]
    assert record['episodes'] == 700
    if folder is not None:                                                        # the cell's trials again
        cell = (FOLDER if folder == 'more_data_fde' else SCHEDULE) / f'dev/{folder}/cells/rotate-proposed-n50.json'
        assert record['successes'] == successes(cell)
    assert record['code']['clean'] and record['code']['version'] == DIAGNOSED_AT.get(run, '0.1.0+g166589a')
    pushes, error = record['all'], record['all']['orientation_error_deg']
    quad = record['by_shape']['dev_big_quad']
    row = (f"| {label} | {pushes['pushes']:,} | {error['median']:.2f}° | {error['p90']:.2f}° | "
           f"{100 * error['share_over_15']:.1f} % | {100 * pushes['share_barely_turned']:.1f} % | "
           f"{100 * quad['share_barely_turned']:.1f} % |")
    assert row in FOLDER_README, row


def test_the_executed_push_file_is_what_its_script_writes_from_the_diagnoses():
    arguments = EXECUTED['command'].split()[2:]
    written = subprocess.run([sys.executable, str(FOLDER / 'executed_pushes.py'), *arguments], check=True,
                             capture_output=True, text=True).stdout
    assert json.loads(written) == EXECUTED
    diagnosed = EXECUTED['runs']['F2']['weights_sha256']['fde.pt']
    assert diagnosed == sha256(FOLDER / 'weights/fde.pt')


def test_the_out_of_pushes_count_is_the_cells():
    f2 = trials(FOLDER / 'dev/more_data_fde/cells/rotate-proposed-n50.json')
    failed = [t for t in f2 if not t['success']]
    out_of_pushes = [t for t in failed if failure_kind(t) == 'out_of_pushes']
    assert f"({len(out_of_pushes)} of F2's {len(failed)} failures run out of pushes)" in FOLDER_README


def test_the_footprint_sentence_is_its_diagnosis():
    footprint = EXECUTED['runs']['footprint']
    quad = footprint['by_shape']['dev_big_quad']
    shipped_quad = EXECUTED['runs']['shipped']['by_shape']['dev_big_quad']
    assert (f"({100 * footprint['all']['orientation_error_deg']['share_over_15']:.1f} %, "
            f"{100 * footprint['all']['share_barely_turned']:.1f} %) and loses no trial ({footprint['successes']} of 700, "
            f"as shipped)") in FOLDER_README
    assert footprint['successes'] == EXECUTED['runs']['shipped']['successes']
    f_quad = EXECUTED['runs']['F']['by_shape']['dev_big_quad']
    assert f"barely-turned share is near F's ({100 * quad['share_barely_turned']:.1f} % against " \
           f"{100 * f_quad['share_barely_turned']:.1f} %) with the shipped weights' {shipped_quad['successes']} " \
           f"successes" in FOLDER_README
    assert quad['successes'] == shipped_quad['successes']
    assert abs(quad['share_barely_turned'] - f_quad['share_barely_turned']) < 0.01      # what "near" says


def test_the_ratios_against_the_shipped_fde_are_the_files():
    runs = EXECUTED['runs']
    over = [runs[r]['all']['orientation_error_deg']['share_over_15'] / runs['shipped']['all']['orientation_error_deg'][
        'share_over_15'] for r in ('F2', 'F')]
    barely = [runs[r]['all']['share_barely_turned'] / runs['shipped']['all']['share_barely_turned'] for r in ('F', 'F2')]
    assert f"nearly twice as often as the paper's FDE ({min(over):.1f} and {max(over):.1f} times)" in FOLDER_README
    assert f"and {barely[0]:.1f} and {barely[1]:.1f} times as many of their pushes barely turn" in FOLDER_README


def test_the_commits_typed_are_the_cells():
    for name, _ in VALIDATION_ROWS:
        _, document = series(FOLDER / f'validation/{name}/cells/fig10-fde.json')
        run = document['provenance']['runs'][-1]
        assert run['code']['clean'] and run['code']['version'] == '0.1.0+g9b0422d'
        assert document['provenance']['dataset_code_version'] == '0.1.0+g0ebce0b'
    assert '(at 9b0422d, clean; the stream collected at 0ebce0b)' in FOLDER_README
    _, document = series(FOLDER / 'fig10/more_data_fde/cells/fig10-fde.json')
    assert document['provenance']['runs'][-1]['code']['version'] == '0.1.0+g9b0422d'
    assert document['provenance']['dataset_code_version'] == '0.1.0+g484fa1d'
    assert 'at 9b0422d (clean), on the held-out set of `../fde_schedule/fig10`' in FOLDER_README
    assert 'read as collected at 484fa1d' in FOLDER_README


def test_the_stream_agrees_with_fig10_for_the_earlier_fdes():
    pairs = {'paper_fde': SCHEDULE / 'fig10/paper_fde', 'footprint_fde': SCHEDULE / 'fig10/footprint_fde',
             'schedule_fde': SCHEDULE / 'fig10/schedule_fde'}
    stream, held_out = {}, {}
    for name, folder in pairs.items():
        stream[name] = mean(series(FOLDER / f'validation/{name}/cells/fig10-fde.json')[0], 'fde.pt', 'pcom',
                            'orientation_deg')
        held_out[name] = mean(series(folder / 'cells/fig10-fde.json')[0], 'fde.pt', 'pcom', 'orientation_deg')
    assert sorted(stream, key=stream.get) == sorted(held_out, key=held_out.get)       # "ranks ... as"
    assert max(abs(stream[n] - held_out[n]) for n in pairs) <= 0.05 + 1e-9           # "within 0.05°"
    typed = ', '.join(f'{held_out[n]:.2f}°' for n in pairs)
    assert f'within 0.05° of their Fig. 10 errors ({typed})' in FOLDER_README


def test_the_readme_tail_sentence_is_the_file():
    runs = EXECUTED['runs']
    over = [runs[r]['all']['orientation_error_deg']['share_over_15'] / runs['shipped']['all'][
        'orientation_error_deg']['share_over_15'] for r in ('F', 'F2')]
    medians = [runs[r]['all']['orientation_error_deg']['median'] for r in ('shipped', 'F', 'F2')]
    assert 1.5 < min(over) and max(over) < 2 and medians[0] > max(medians[1:])         # "nearly twice", "err less"
    assert 'the wider FDEs err less on a typical push and nearly twice as often by more than 15°' in README
