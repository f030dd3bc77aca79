"""The whole evaluation in --quick mode, end to end: cells, report, figures, metadata,
resuming, and the bit-for-bit check of a cell (on the tiny test weights: the pipeline,
not the method)."""
from __future__ import annotations

import hashlib
import json
import os

import pytest

from push_learning.evaluation import provenance, reproduce
from push_learning.evaluation.plan import CELLS
from push_learning.evaluation.trials import SPLITS
from push_learning.evaluation.report import wilson_interval

PNG = b'\x89PNG\r\n\x1a\n'


#: one shape, not --quick's two: the pipeline is the same, and every cell's trials take half the time
SHAPES = ['dev_big_quad']


@pytest.fixture(scope='module')
def quick(weights_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp('results')
    args = ['--quick', '--split', 'dev', '--shapes', *SHAPES, '--out', str(out), '--weights', str(weights_dir),
            '--processes', '1']
    assert reproduce.main(args) == 0
    return out, args


def test_every_cell_is_written_with_its_provenance(quick, weights_dir):
    out, _ = quick
    assert {p.stem for p in (out / 'cells').glob('*.json')} == set(CELLS) | {'fig10-fde'}
    hashes = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in weights_dir.glob('*.pt')}
    shapes = SHAPES
    for key, cell in CELLS.items():
        document = json.loads((out / 'cells' / f'{key}.json').read_text())
        assert document['context'] == {'split': 'dev', 'seed': SPLITS['dev'].seed, 'trials': 1, 'shapes': shapes,
                                       'weights_sha256': hashes}
        assert [(t['shape'], t['trial']) for t in document['trials']] == [(s, 0) for s in shapes]
        (run,) = document['provenance']['runs']
        assert run['command'].startswith('python -m push_learning.evaluation.reproduce --quick --split dev')
        assert len(run['code']['commit']) == 40 and isinstance(run['code']['clean'], bool)
        assert run['weights_sha256'] == hashes
        assert run['machine']['cores'] == os.cpu_count() and run['machine']['cpu_model']
        assert run['machine']['torch_threads_per_process'] == 1
        planner = document['configuration']['planner']
        assert planner['include_component_means'] == cell.variant.component_means
        assert planner['proposal'] == cell.variant.proposal.value and planner['stage2'] == cell.variant.stage2.value
        assert document['configuration']['goal']['num_samples'] == cell.variant.num_samples
        assert document['configuration']['world']['image_size'] > 0
        assert document['summary'] and all(t['stage2_steps'] <= 20 for t in document['trials'])


def test_the_report_and_figures_are_written(quick):
    out, _ = quick
    report = (out / 'REPORT.md').read_text()
    for heading in ('## Table I', '## Table II', '## Table III', '## Baselines', '## Extension', '## Fig. 10',
                    '## How these numbers were made'):
        assert heading in report
    assert 'Split: **dev**' in report and 'not run yet' not in report
    for name in ('fig7_full_steps', 'fig8_rotate_steps', 'fig9_translate_steps', 'fig10_fde_errors'):
        assert (out / f'{name}.png').read_bytes()[:8] == PNG
    fig10 = json.loads((out / 'cells' / 'fig10-fde.json').read_text())
    assert fig10['context']['stored_sequences'] >= 1 and fig10['series']
    assert all(len(s['position_mm']['percentiles']) == 101 for s in fig10['series'])


def test_a_run_resumes_where_it_stopped_and_a_cell_reruns_bit_for_bit(quick, capsys):
    out, args = quick
    (out / 'cells' / 'rotate-proposed-n50.json').unlink()
    assert reproduce.main(args + ['--no-fig10']) == 0
    runs = json.loads((out / 'runs.json').read_text())
    assert runs[-1]['trials_run'] == 1 and runs[0]['trials_run'] == len(CELLS)
    capsys.readouterr()
    assert reproduce.main(args + ['--verify', '--cells', 'translate-proposed-n50']) == 0
    assert 'verify translate-proposed-n50: 1/1 trials identical, summary identical' in capsys.readouterr().out
    (record,) = json.loads((out / 'verifications.json').read_text())
    assert record['cells'] == [{'cell': 'translate-proposed-n50', 'trials': 1, 'identical_trials': 1,
                                'summary_identical': True, 'stored_by': [record['code']['commit']],
                                'stored_on': [provenance.cpu_kind(record['machine'])]}]
    assert '1/1 trials identical' in reproduce.report.render(out)[0]
    # Stored on another CPU kind (model name, or family/model, or torch's kernels): said,
    # as trials then go their own ways; a record from before cpu_isa says it is unknown.
    path = out / 'cells' / 'translate-proposed-n50.json'
    document = json.loads(path.read_text())
    for run in document['provenance']['runs']:
        run['machine']['cpu_model'] = 'Another CPU'
    path.write_text(json.dumps(document))
    capsys.readouterr()
    reproduce.main(args + ['--verify', '--cells', 'translate-proposed-n50'])
    printed = capsys.readouterr().out
    assert 'stored on Another CPU family ' in printed
    assert 'identical only on the same CPU kind' not in printed      # they were identical
    for run in document['provenance']['runs']:
        run['machine']['cpu_model'] = record['machine']['cpu_model']
        run['machine']['cpu_isa']['model'] = 'another'
    path.write_text(json.dumps(document))
    reproduce.main(args + ['--verify', '--cells', 'translate-proposed-n50'])
    assert 'model another stepping' in capsys.readouterr().out
    for run in document['provenance']['runs']:
        del run['machine']['cpu_isa']
    path.write_text(json.dumps(document))
    reproduce.main(args + ['--verify', '--cells', 'translate-proposed-n50'])
    assert '(family/model not recorded), rerun on ' in capsys.readouterr().out
    # A stored result that the rerun does not reproduce is reported.
    path = out / 'cells' / 'translate-proposed-n50.json'
    document = json.loads(path.read_text())
    document['trials'][0]['stage2_steps'] += 1
    path.write_text(json.dumps(document))
    capsys.readouterr()
    assert reproduce.main(args + ['--verify', '--cells', 'translate-proposed-n50']) == 1
    assert 'rerun on ' in (printed := capsys.readouterr().out)
    assert 'trials are identical only on the same CPU kind' in printed    # a difference explained


def test_results_of_another_split_are_not_mixed_in(quick, weights_dir):
    out, _ = quick
    with pytest.raises(SystemExit, match='holds results of another run'):
        reproduce.main(['--quick', '--split', 'dev', '--trials', '1', '--shapes', 'dev_wedge', '--out', str(out),
                        '--weights', str(weights_dir), '--processes', '1', '--no-fig10'])


def test_partial_trials_of_other_code_are_not_resumed(quick, weights_dir, tmp_path):
    # A cell interrupted mid-run leaves OUT/trials/KEY.jsonl; a run at another commit
    # must not finish it with its own trials.
    source, args = quick
    cell = json.loads((source / 'cells' / 'translate-proposed-n50.json').read_text())
    out = tmp_path / 'results'
    (out / 'trials').mkdir(parents=True)
    stored_run = dict(cell['provenance']['runs'][0], code={'version': '0.1.0+gdeadbee', 'commit': 'deadbee' * 5 + 'dead',
                                                          'clean': True})
    (out / 'trials' / 'translate-proposed-n50.jsonl').write_text(
        json.dumps({'run': stored_run, 'context': cell['context']}) + '\n' + json.dumps(cell['trials'][0]) + '\n')
    resumed = [a if a != str(source) else str(out) for a in args] + ['--cells', 'translate-proposed-n50', '--no-fig10']
    with pytest.raises(SystemExit, match='mix two code versions'):
        reproduce.main(resumed)
    assert not (out / 'cells' / 'translate-proposed-n50.json').exists()


def test_wilson_interval():
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and abs(high - 0.2775) < 1e-4
    low, high = wilson_interval(97, 100)
    assert abs(low - 0.9154) < 1e-4 and abs(high - 0.9897) < 1e-4
