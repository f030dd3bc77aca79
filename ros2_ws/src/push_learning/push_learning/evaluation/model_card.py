"""Write the model card of a weights directory from what its checkpoints record.

Dataset, seeds, the commands that produced the weights (training_log.json written by
train_all), training times, the held-out metrics stored in each checkpoint, and the
evaluation's test-split results (the cell files of push_learning.evaluation.reproduce),
if given. Nothing in it is typed by hand.

    python -m push_learning.evaluation.model_card --weights DIR [--results docs/results]
    python -m push_learning.evaluation.model_card --weights ros2_ws/src/push_planner/weights_randomised \
        --results docs/results/randomised --reference docs/results
"""
import argparse
import dataclasses
import json
import pathlib
import shlex
import sys

import numpy as np

from push_learning.dataset.card import randomisation_lines
from push_learning.dataset.randomisation import PRESETS
from push_learning.evaluation import report, robustness as robustness_suite, robustness_comparison
from push_learning.evaluation.provenance import runnable_today, sha256
from push_planner.models.bundle import default_weights_dir
from push_planner.models.checkpoint import load_checkpoint


def _fde_row(label, block):
    return (f'| {label} | {block["position_mm_mean"]:.2f} | {block["position_mm_median"]:.2f} | '
            f'{block["orientation_deg_mean"]:.2f} | {block["orientation_deg_median"]:.2f} | {block["count"]} |')


def randomisation_preset(ranges):
    """The `collect --randomise` preset whose ranges a dataset records, or None."""
    for name, preset in PRESETS.items():
        if preset.active and json.loads(json.dumps(dataclasses.asdict(preset))) == ranges:
            return name
    return None


def header_lines(randomised, others):
    """Title and introduction: the paper-faithful weights, or weights whose models
    `randomised` were trained on a domain-randomised dataset (an extension, shipped apart
    from them); `others`: the models of these weights that were not."""
    if not randomised:
        return ['# Model card: the shipped CAP, PPE and FDE', '',
                'Models of "A 2-Stage Framework for Learning to Push Unknown Objects" (paper §III), trained by the '
                'commands below on the paper-scale simulated dataset (paper §IV). The mask encoder is a small CNN '
                'trained with CAP (no ImageNet weights can be fetched here; paper: a frozen ImageNet ResNet) and '
                'frozen for PPE.', '']
    kept = (f' {", ".join(name.upper() for name in others)} (with the mask encoder PPE uses) is kept from the '
            'paper-faithful weights, trained on the one-world dataset (see Data).' if others else '')
    return ['# Model card: weights trained on domain-randomised data', '',
            'An extension of the paper, which trains and tests in one simulated world: '
            f'{", ".join(name.upper() for name in randomised)} trained with the same models, hyper-parameters and '
            'commands as the shipped paper-faithful weights (`weights/`), on a dataset collected with domain '
            'randomisation, whose table friction, object mass, pusher speed and image corruptions were drawn per '
            f'sequence (ranges below).{kept} These are separate weights; they do not replace the paper-faithful '
            "ones, which the paper's tables are reproduced with.", '']


def dataset_lines(checkpoints):
    """The Data section's lines: each dataset the checkpoints were trained on, with the
    models trained on it when there is more than one."""
    datasets = {}
    for name, checkpoint in checkpoints.items():
        data = checkpoint['dataset_info']
        datasets.setdefault((data['path'], data.get('dataset_code_version')), []).append(name)
    lines = []
    for names in datasets.values():
        data = checkpoints[names[0]]['dataset_info']
        counts = data.get('counts', {})
        models = '' if len(datasets) == 1 else f'{", ".join(names)}: '
        crop = next((checkpoints[n]['dataset_info']['crop'] for n in names if checkpoints[n]['dataset_info']['crop']),
                    None)
        lines += [f'- {models}dataset `{pathlib.Path(data["path"]).name}`, {counts.get("sequences", "?")} sequences, '
                  f'{counts.get("pushes", "?")} pushes, collection seed {data.get("dataset_seed")}, '
                  f'code {data.get("dataset_code_version")}'
                  + (', domain-randomised' if data.get('randomisation') else ''),
                  f'  - split by whole sequences (seed {data["split_seed"]}): {data["train_sequences"]} train / '
                  f'{data["val_sequences"]} validation sequences ({data["train_pushes"]} / {data["val_pushes"]} '
                  'pushes); the 7 novel shapes are never collected',
                  *([f'  - crops: {crop["width_m"]} m of table around VCOM at {crop["size"]} px'] if crop else [])]
    return lines + ['']


def collect_lines(datasets):
    """One collection command per dataset; where the models were trained on several, each
    names the code that collected it (the same command at another commit collects other data)."""
    if len(datasets) == 1:
        return [collect_command(datasets[0])]
    return [f'{collect_command(data)}   # at {data.get("dataset_code_version")}' for data in datasets]


def untrained_here_lines(checkpoints, log):
    """A comment for each checkpoint that the training log's commands did not make."""
    shipped = default_weights_dir()
    lines = []
    for name, checkpoint in checkpoints.items():
        if log and name not in log:
            same = (shipped / f'{name}.pt').is_file() and \
                sha256(shipped / f'{name}.pt') == checkpoint.get('_sha256')
            source = 'the shipped weights/' + f'{name}.pt' if same else 'a checkpoint from elsewhere'
            lines.append(f'# {name}.pt: not trained by these commands: {source}, trained on '
                         f'`{pathlib.Path(checkpoint["dataset_info"]["path"]).name}` '
                         f'(code {checkpoint["code_version"]})')
    return lines


def collect_command(data):
    """The collection command, as far as the checkpoint records the dataset."""
    counts = data.get('counts', {})
    preset = randomisation_preset(data.get('randomisation'))
    command = (f'python -m push_learning.dataset.collect --out data/{pathlib.Path(data["path"]).name} '
               f'--sequences {counts.get("sequences", 57000)}')
    if data.get('randomisation'):
        command += f' --randomise {preset}' if preset else '   # with the randomisation ranges below'
    return command


def model_card(weights, results=None, reference=None):
    """The card's Markdown. `results`: the weights' results folder (reproduce's cells/,
    and the robustness suite's robustness/ if there is one); `reference`: another
    weights' results folder of the same layout (the paper-faithful docs/results), set
    beside them on the same trials."""
    weights = pathlib.Path(weights)
    checkpoints = {name: {**load_checkpoint(weights / f'{name}.pt'), '_sha256': sha256(weights / f'{name}.pt')}
                   for name in ('cap', 'ppe', 'fde', 'fde_vcom') if (weights / f'{name}.pt').is_file()}
    log = json.loads((weights / 'training_log.json').read_text()) if (weights / 'training_log.json').is_file() else {}
    cap = checkpoints['cap']
    randomised = [name for name, c in checkpoints.items() if c['dataset_info'].get('randomisation')]
    ranges = checkpoints[randomised[0]]['dataset_info']['randomisation'] if randomised else None
    datasets = list({c['dataset_info']['path']: c['dataset_info'] for c in checkpoints.values()}.values())
    # Weights in the push_planner package are copied there from the training run's folder.
    shipped = ([f'# then copied to ros2_ws/src/push_planner/{weights.resolve().name}/']
               if weights.resolve().parent.name == 'push_planner' else [])
    lines = [
        *header_lines(randomised, [name for name in checkpoints if name not in randomised and name != 'fde_vcom']),
        '## Data', '',
        *dataset_lines(checkpoints),
        *(randomisation_lines(ranges) if ranges else []),
        '## Commands', '', '```',
        *collect_lines(datasets),
        *untrained_here_lines(checkpoints, log),
        *[runnable_today(entry['command']) for entry in log.values()],
        *shipped,
        *evaluation_commands(results), '```', '',
        '## Training', '', '| model | epochs | best epoch | steps | time | code version |', '| --- | --- | --- | --- | --- | --- |',
    ]
    for name, checkpoint in checkpoints.items():
        m = checkpoint['metrics']
        lines.append(f'| {name} | {m["epochs_run"]} | {m["best_epoch"]} | {m["steps"]} | '
                     f'{m["seconds"] / 60:.1f} min | {checkpoint["code_version"]} |')
    dirty = [name for name, checkpoint in checkpoints.items() if str(checkpoint['code_version']).endswith('.dirty')]
    if dirty:
        lines += ['', f'**Provenance gap:** {", ".join(dirty)} were trained from a tree with uncommitted changes '
                  '(`.dirty`), so their code cannot be traced to a commit exactly; `train_all` now refuses a dirty '
                  'tree, and the next retraining replaces them.']
    lines += ['', '## Held-out metrics', '',
              f'- CAP validation NLL: {cap["metrics"]["validation"]["nll_normalised"]:.3f} (normalised actions), '
              f'{cap["metrics"]["validation"]["nll_metres"]:.2f} (actions in metres)']
    ppe = checkpoints['ppe']['metrics']['validation']
    lines.append('- PPE PCOM error by interaction index (mm): '
                 + ', '.join(f'{i + 1}: {e:.1f}' for i, e in enumerate(ppe['pcom_mm_by_interaction']))
                 + f' (mean {ppe["pcom_mm_mean"]:.1f})')
    lines += ['', 'FDE pose-change prediction error (paper Fig. 10: 6.29 mm / 3.03 deg with PCOM, '
              '6.30 mm / 3.77 deg with VCOM):', '',
              '| FDE input | position mean (mm) | median | orientation mean (deg) | median | pushes |',
              '| --- | --- | --- | --- | --- | --- |',
              _fde_row('PCOM (fde.pt)', checkpoints['fde']['metrics']['validation']['pcom'])]
    if 'fde_vcom' in checkpoints:
        lines.append(_fde_row('VCOM (fde_vcom.pt)', checkpoints['fde_vcom']['metrics']['validation']['vcom']))
    if results is not None:
        lines += ['', *results_summary(results, heading='##')]
    robustness = pathlib.Path(results) / 'robustness' if results is not None else None
    if robustness is not None and robustness.is_dir():
        hashes = {f'{name}.pt': c['_sha256'] for name, c in checkpoints.items()}
        lines += [*([''] if lines[-1] else []), *robustness_section(robustness, results, reference, hashes)]
    return '\n'.join(lines).rstrip('\n') + '\n'


def robustness_section(robustness, results, reference=None, hashes=None):
    """The robustness suite's table for these weights and, with `reference`, the
    comparison with the reference weights on the same shifted and unshifted trials.
    `hashes`: the card's weights files ({name: SHA-256}), to flag levels run with others."""
    lines = ['## Robustness (an extension: one-factor shifts of the world and the sensing)', '',
             *robustness_suite.readme_lines(robustness_suite.levels_in_order(robustness), hashes)]
    if reference is None or not (pathlib.Path(reference) / 'robustness').is_dir():
        return lines
    cell = 'cells/full-proposed-n50.json'
    unshifted = ((pathlib.Path(reference) / cell, pathlib.Path(results) / cell)
                 if (pathlib.Path(reference) / cell).is_file() and (pathlib.Path(results) / cell).is_file() else None)
    return lines + ['', '### Beside the reference weights, on the same trials', '',
                    *robustness_comparison.comparison_lines(pathlib.Path(reference) / 'robustness', robustness,
                                                            unshifted)]


def evaluation_commands(results):
    """The evaluation commands as recorded in the results folder's runs.json."""
    if results is None or not (pathlib.Path(results) / 'runs.json').is_file():
        return []
    runs = json.loads((pathlib.Path(results) / 'runs.json').read_text())
    return ['# the evaluation (docs/results), as recorded:', *dict.fromkeys(runnable_today(run['command']) for run in runs)]


def results_summary(results, heading='###'):
    """Markdown: the test-split tables (ours / paper) and Fig. 10, from the cell files."""
    cells = report.load_cells(results)
    trial_cells = {k: c for k, c in cells.items() if 'trials' in c}
    lines = []
    for table, title, row_name in (('table1', 'Table I: push to a pose, by N', 'N'),
                                   ('table2', 'Table II: pure rotation', 'configuration'),
                                   ('table3', 'Table III: pure translation', 'configuration')):
        if not any(c['cell']['table'] == table for c in trial_cells.values()):
            continue
        lines += [f'{heading} {title}', '', f'Success rate, ours / paper; {report.trials_phrase(trial_cells, table)}:',
                  '', *report.compact_matrix(trial_cells, table, row_name), '']
    if any(key in trial_cells for key in report.BASELINE_KEYS[1:]):
        baselines = report.comparison_table(trial_cells, 'Baselines on the same trials', 'The proposed model beside '
                                            'uniform contour pushes + FDE, stage 1 alone and test model 3:',
                                            report.BASELINE_KEYS)
        lines += [f'{heading} ' + baselines[0].lstrip('# '), *baselines[1:]]
    if any(key in trial_cells for key in report.ABLATION_KEYS[1:]):
        ablations = report.comparison_table(trial_cells, "Ablations of the planner's choices",
                                            'Each of the two planner choices of issue 10 switched off in turn, on '
                                            'the same trials:', report.ABLATION_KEYS)
        lines += [f'{heading} ' + ablations[0].lstrip('# '), *ablations[1:]]
    lines += report.long_push_section(trial_cells, heading)
    lines += report.refined_pcom_section(trial_cells, heading)
    lines += report.edge_aware_section(trial_cells, heading)
    if 'fig10-fde' in cells:    # a results folder of a few cells may leave Fig. 10 out
        fig10 = report.fig10_section(cells)
        lines += [f'{heading} ' + fig10[0].lstrip('# '), *[line for line in fig10[1:] if not line.startswith('![')]]
    lines += decision_benchmark_section(results, heading)
    return lines


def decision_benchmark_section(results, heading='###'):
    """Markdown from RESULTS/benchmark_decision.json (benchmark_decision --out), if there is
    one, and from each RESULTS/benchmark_decision_*.json beside it (another runtime)."""
    folder = pathlib.Path(results) if results else None
    if folder is None or not (folder / 'benchmark_decision.json').is_file():
        return []
    paths = [folder / 'benchmark_decision.json', *sorted(folder.glob('benchmark_decision_*.json'))]
    lines = [f'{heading} Stage-2 decision time', '']
    for path in paths:
        lines += _decision_benchmark_lines(json.loads(path.read_text()))
    return lines + _decision_repeat_lines(folder / DECISION_RUNS)


#: RESULTS/<this>/*.json: the same benchmark_decision command run again and again, hours
#: apart too, for the spread of one figure on a machine whose speed drifts.
DECISION_RUNS = 'decision_time_runs'


def _without_out(command):
    """A recorded command less its `--out FILE` (each repeated run writes its own file)."""
    words = shlex.split(command)
    if '--out' in words:
        at = words.index('--out')
        del words[at:at + 2]
    return shlex.join(words)


def _decision_repeat_lines(folder):
    runs = [json.loads(path.read_text()) for path in sorted(folder.glob('*.json'))] if folder.is_dir() else []
    if not runs:
        return []
    runs.sort(key=lambda run: run['provenance']['started'])
    target_ms, samples = runs[0]['target_ms'], str(runs[0]['target_samples'])
    commands = sorted({_without_out(runnable_today(run['provenance']['command'])) for run in runs})
    versions = sorted({run['provenance']['code']['version'] for run in runs})
    medians = np.array([run['results'][samples]['median_ms'] for run in runs])
    lines = [f'The same figure again and again (`{DECISION_RUNS}/`, {len(runs)} runs of '
             + ', '.join(f'`{command}`' for command in commands) + ' (`--out` left out), code '
             + ', '.join(f'`{version}`' for version in versions) + f', {runs[0]["provenance"]["started"][:16]} to '
             f'{runs[-1]["provenance"]["started"][:16]} UTC): the median decision at N = {samples} was '
             f'{np.min(medians):.2f}-{np.max(medians):.2f} ms (median of the runs {np.median(medians):.2f} ms), '
             f'within {target_ms:g} ms in {int(np.sum(medians <= target_ms))} of {len(runs)} runs.', '',
             f'| run started (UTC) | load | median ms at N = {samples} | p90 ms | CAP forward + sampling | code |',
             '| --- | --- | --- | --- | --- | --- |']
    for run in runs:
        row = run['results'][samples]
        lines.append(f'| {run["provenance"]["started"][:19].replace("T", " ")} | {run["load_average"]:.1f} | '
                     f'{row["median_ms"]:.2f} | {row["p90_ms"]:.2f} | '
                     f'{row["stages_ms"]["CAP forward + sampling"]:.2f} | `{run["provenance"]["code"]["version"]}` |')
    return lines + ['']


def _decision_benchmark_lines(document):
    stages, machine = document['stages'], document['provenance']['machine']
    runtime = document['configuration']['planner'].get('inference_runtime', 'torch')
    refined = document['configuration']['planner'].get('refine_pcom', False)
    call = ('one stage-2 step with the PCOM refined by FDE (the refinement from '
            f'{document.get("refined_history")} pushes so far, `choose_push`, FDE over the grid for the chosen push)'
            if refined else 'one `choose_push` call')
    lines = [f'`{runnable_today(document["provenance"]["command"])}`: {call}, one core (torch threads '
             f'{machine["torch_threads_per_process"]}), forward passes in `{runtime}`, a rendered and perceived '
             f'{document["shape"]}, median of {document["repeats"]} calls after {document["warmup"]} warm-up, on '
             f'{machine["cpu_model"]} (load {document["load_average"]:.1f}); code '
             f'`{document["provenance"]["code"]["version"]}`. Target <= {document["target_ms"]:g} ms at N = '
             f'{document["target_samples"]}.', '',
             '| N | median ms | p90 ms | ' + ' | '.join(stages) + ' | executable candidates |',
             '| --- | --- | --- | ' + ' | '.join('---' for _ in stages) + ' | --- |']
    for n, row in document['results'].items():
        lines.append(f'| {n} | {row["median_ms"]:.2f} | {row["p90_ms"]:.2f} | '
                     + ' | '.join(f'{row["stages_ms"][stage]:.2f}' for stage in stages)
                     + f' | {row["valid_fraction"]:.2f} |')
    if 'against' in document:
        against = document['against']
        other_runtime = against.get('runtime', runtime)
        beside = ' and '.join(filter(None, [against['weights'] and f'`{against["weights"]}` (`--against`)',
                                            other_runtime != runtime and f'runtime `{other_runtime}` '
                                                                         '(`--against-runtime`)',
                                            refined and 'the same planner without the refinement']))
        lines += ['', f'Beside {beside}, the calls interleaved in the same process: '
                  + '; '.join(f'N = {n}: {row["median_ms"]:.2f} against {row["against_median_ms"]:.2f} ms median, '
                              f'paired difference {row["paired_difference_ms"]:+.2f} ms'
                              + (f', the same push chosen on {row["same_choice_fraction"]:.0%} of the calls'
                                 if 'same_choice_fraction' in row and not refined else '')
                              for n, row in against['results'].items()) + '.']
    return lines + ['']


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--weights', required=True)
    parser.add_argument('--results', default=None, help='a results folder written by reproduce (its cells/), '
                        "with the robustness suite's robustness/ in it if there is one")
    parser.add_argument('--reference', default=None, metavar='RESULTS',
                        help="another weights' results folder of the same layout (e.g. the paper-faithful "
                             'docs/results) to set beside these on the same trials')
    parser.add_argument('--out', default=None, help='default: WEIGHTS/MODEL_CARD.md')
    args = parser.parse_args(argv)
    if args.reference and not args.results:
        parser.error('--reference needs --results')
    out = pathlib.Path(args.out or pathlib.Path(args.weights) / 'MODEL_CARD.md')
    out.write_text(model_card(args.weights, args.results, args.reference))
    print(f'model card: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
