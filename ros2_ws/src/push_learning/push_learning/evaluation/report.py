"""The evaluation report: Markdown tables beside the paper's numbers, and the figures.

Reads OUT/cells/*.json (written by reproduce) and writes OUT/REPORT.md and
OUT/fig7_full_steps.png, fig8_rotate_steps.png, fig9_translate_steps.png,
fig10_fde_errors.png. Every number in them comes from those files.

    python -m push_learning.evaluation.report --results docs/results
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import sys

import numpy as np

from push_learning.evaluation import failures, paper_results
from push_learning.evaluation.plan import CELLS, EDGE_AWARE_SAMPLES, LONG_STAGE2_PUSH, QUICK_STAGE1
from push_learning.evaluation.variants import Variant
from push_learning.evaluation.provenance import runnable_today

Z_95 = 1.959964


def wilson_interval(successes, trials, z=Z_95):
    """95 % Wilson score interval of a success rate."""
    if trials == 0:
        return math.nan, math.nan
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def load_cells(results):
    """{key: cell document}, in the plan's order (then any others by name)."""
    cells = {}
    for path in sorted(pathlib.Path(results, 'cells').glob('*.json')):
        document = json.loads(path.read_text())
        cells[document['cell']['key']] = document
    order = {key: k for k, key in enumerate(CELLS)}
    return dict(sorted(cells.items(), key=lambda item: (order.get(item[0], len(order)), item[0])))


def row_key(cell):
    """Table I rows are keyed by N, Tables II/III by configuration."""
    return paper_reference(cell)[1]


def pooled(trials):
    return sum(t['success'] for t in trials), len(trials)


def steps_text(trials, field='stage2_steps'):
    steps = [t[field] for t in trials if t['success']]
    if not steps:
        return '–'
    p10, median, p90 = np.percentile(steps, [10, 50, 90])
    return f'{median:.0f} ({p10:.0f}–{p90:.0f})'


def rate_row(label, trials, paper):
    successes, count = pooled(trials)
    low, high = wilson_interval(successes, count)
    rate = successes / count
    paper_text = '–' if paper is None else f'{paper:.2f}'
    diff = '–' if paper is None else f'{rate - paper:+.2f}'
    stage1 = np.mean([t['stage1_steps'] for t in trials])
    return (f'| {label} | {count} | {rate:.2f} | {low:.2f}–{high:.2f} | {paper_text} | {diff} | '
            f'{steps_text(trials)} | {stage1:.1f} |')


RATE_HEADER = ['| | trials | success | 95 % Wilson | paper | difference | stage-2 pushes of successes, '
               'median (p10–p90) | stage-1 pushes, mean |', '| --- | --- | --- | --- | --- | --- | --- | --- |']


# The paper's table whose rows a cell of each experiment is compared with.
EXPERIMENT_TABLES = {'full': 'table1', 'rotate': 'table2', 'translate': 'table3'}


def paper_reference(cell):
    """(paper table, row key) of the paper's row a cell compares with: its own table's, or
    for a baseline or extension cell the row of its experiment's table with its N or
    configuration (an extension's rate beside the paper's, protocol aside)."""
    table = cell['cell']['table']
    if not table.startswith('table'):
        table = EXPERIMENT_TABLES[cell['cell']['experiment']]
    variant = cell['cell']['variant']
    return table, (variant['num_samples'] if table == 'table1' else variant['configuration'])


def compact_matrix(cells, table, row_name, keys=None, with_experiment=False):
    """Markdown rows: success ours / paper per shape and pooled, one row per cell of `table`
    (or per cell of `keys`, in that order); `with_experiment` names each row's experiment
    too (rows of several experiments)."""
    chosen = ([c for c in cells.values() if c['cell']['table'] == table] if keys is None
              else [cells[key] for key in keys if key in cells])
    shapes = sorted({t['shape'] for c in chosen for t in c['trials']})
    lines = [f'| {row_name} | ' + ' | '.join(shapes) + ' | pooled (95 % Wilson) |',
             '| --- |' + ' --- |' * (len(shapes) + 1)]
    for cell in chosen:
        paper_table, key = paper_reference(cell)
        cols = []
        for shape in shapes:
            rows = [t for t in cell['trials'] if t['shape'] == shape]
            paper = paper_results.paper_rate(paper_table, key, shape)
            cols.append(f'{pooled(rows)[0] / len(rows):.2f} / ' + ('–' if paper is None else f'{paper:.2f}'))
        papers = [paper_results.paper_rate(paper_table, key, s) for s in shapes]
        paper_pool = None if None in papers else float(np.mean(papers))
        s, n = pooled(cell['trials'])
        low, high = wilson_interval(s, n)
        cols.append(f'**{s / n:.2f}** / ' + ('–' if paper_pool is None else f'{paper_pool:.2f}')
                    + f' ({low:.2f}–{high:.2f})')
        label = cell['cell']['label'] + (f' ({cell["cell"]["experiment"]})' if with_experiment else '')
        lines.append(f'| {label} | ' + ' | '.join(cols) + ' |')
    return lines


def long_push_section(cells, heading='##'):
    """The long stage-2 push extension (plan.LONG_STAGE2_PUSH) beside the paper-protocol rows, by object."""
    if not any(key in cells for key in LONG_PUSH_KEYS[1:]):
        return []
    length = f'{LONG_STAGE2_PUSH * 100:g} cm'
    table = comparison_table(cells, f'Extension: {length} stage-2 pushes',
                             'Not the paper\'s protocol, which pushes 2.5 cm and steps the sub-goal 2.5 cm: here '
                             f'both are {length} (`PlannerConfig.push_length` and `subgoal_translation`; FDE, '
                             'trained on 2.5 cm pushes, predicts the longer ones). The success rule and the 20 '
                             'pushes are the paper\'s. Chosen on the dev split (docs/evaluation.md).', LONG_PUSH_KEYS)
    return [f'{heading} ' + table[0].lstrip('# '), *table[1:],
            'By object, ours / the paper\'s row for the experiment (its protocol, 2.5 cm):', '',
            *compact_matrix(cells, None, 'variant', keys=LONG_PUSH_KEYS), '']


def refined_pcom_section(cells, heading='##'):
    """The refined-PCOM extension (PlannerConfig.refine_pcom) beside the proposed rows, by object."""
    if not any(key in cells for key in REFINED_PCOM_KEYS if 'refined' in key):
        return []
    table = comparison_table(cells, 'Extension: PCOM refined by FDE from the pushes so far',
                             'The paper\'s protocol and models; the PCOM both stages plan with is PPE\'s estimate '
                             'refined by FDE: the PCOM inside the outline under which FDE\'s predictions of the '
                             'pushes so far best match what perception saw, PPE\'s estimate as its prior '
                             '(`PlannerConfig.refine_pcom`, push_planner/pcom_refinement.py). Chosen on the dev split '
                             '(docs/evaluation.md); one full-task row also hands over to stage 2 at 6 cm and lengthens '
                             'greedy pushes while the object goes straight (`plan.QUICK_STAGE1`). The decision '
                             'times leave the refinement out (a whole step with it: `benchmark_decision '
                             '--refine-pcom`, "Stage-2 decision time") and were taken hours apart from the '
                             'proposed rows\', on a machine whose speed drifts.', REFINED_PCOM_KEYS)
    return [f'{heading} ' + table[0].lstrip('# '), *table[1:],
            'By object, ours / the paper\'s row for the experiment:', '',
            *compact_matrix(cells, None, 'variant (experiment)', keys=REFINED_PCOM_KEYS, with_experiment=True), '']


def edge_aware_section(cells, heading='##'):
    """The planner near the table edge (Variant.edge_aware) beside the proposed rows, by object."""
    if not any(key in cells for key in EDGE_AWARE_KEYS if key.endswith('-edge')):
        return []
    table = comparison_table(cells, 'Extension: the planner near the table edge',
                             'The paper\'s protocol and models, two planner options for targets and starts near '
                             'the table edge, where most full-task failures fall off it: stage 2\'s sub-goals aim at '
                             'the target moved in (by at most 3 cm) until an object turning there keeps its PCOM '
                             '2 cm inside the table and its outline on it (`PlannerConfig.stage2_edge_clearance`; '
                             'stop and success are judged against the target itself), and stage 1 keeps to 2 cm '
                             'pushes while the outline is within 2 cm of the edge (`stage1_short_push_band`). '
                             'Chosen on the dev split (docs/diagnosis/edge_aim_dev).', EDGE_AWARE_KEYS)
    return [f'{heading} ' + table[0].lstrip('# '), *table[1:],
            'By object, ours / the paper\'s row for the experiment:', '',
            *compact_matrix(cells, None, 'variant', keys=EDGE_AWARE_KEYS), '']


def trials_phrase(cells, table):
    chosen = [c for c in cells.values() if c['cell']['table'] == table]
    context = chosen[0]['context']
    return (f'{context["trials"]} trials per shape and row (paper: 100), split `{context["split"]}` '
            f'(seed {context["seed"]}), each cell {len(chosen[0]["trials"])} trials')


def paper_table(cells, table, title, row_name):
    """A compact matrix (ours / paper) and a detailed table per row key and shape."""
    chosen = [c for c in cells.values() if c['cell']['table'] == table]
    if not chosen:
        return [f'## {title}', '', '(not run yet)', '']
    shapes = sorted({t['shape'] for c in chosen for t in c['trials']})
    lines = [f'## {title}', '', f'Success rate, ours / paper; {trials_phrase(cells, table)}:', '',
             *compact_matrix(cells, table, row_name)]
    lines += ['', 'In detail (the paper\'s pooled rate is the mean of its seven 100-trial rates):', '', *RATE_HEADER]
    for cell in chosen:
        key = row_key(cell)
        papers = [paper_results.paper_rate(table, key, s) for s in shapes]
        for shape in shapes:
            rows = [t for t in cell['trials'] if t['shape'] == shape]
            lines.append(rate_row(f'{cell["cell"]["label"]}: {shape}', rows, paper_results.paper_rate(table, key, shape)))
        lines.append(rate_row(f'**{cell["cell"]["label"]}: pooled**', cell['trials'],
                              None if None in papers else float(np.mean(papers))))
    return lines + ['']


def decision_ms(trials):
    values = [v for t in trials for v in t['timing']['stage2_decision_ms']]
    if not values:
        return '–'
    return f'{np.median(values):.2f} / {np.percentile(values, 90):.2f}'


def comparison_table(cells, title, intro, keys):
    lines = [f'## {title}', '', intro, '',
             '| variant | experiment | trials | success | 95 % Wilson | stage-2 pushes of successes, median (p10–p90) '
             '| final orientation error, median (deg) | stage-2 decision ms per step, median / p90 '
             '| executable candidates (mean share) | greedy fallbacks per trial | stage-1 pushes, mean |',
             '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for key in keys:
        if key not in cells:
            lines.append(f'| `{key}` | | | (not run yet) | | | | | | | |')
            continue
        cell = cells[key]
        trials = cell['trials']
        s, n = pooled(trials)
        low, high = wilson_interval(s, n)
        valid = [t['valid_fraction_mean'] for t in trials if t['valid_fraction_mean'] is not None]
        lines.append(f'| {cell["cell"]["label"]} | {cell["cell"]["experiment"]} | {n} | {s / n:.2f} | '
                     f'{low:.2f}–{high:.2f} | {steps_text(trials)} | '
                     f'{np.median([t["orientation_error_deg"] for t in trials]):.1f} | {decision_ms(trials)} | '
                     f'{(f"{np.mean(valid):.2f}" if valid else "–")} | '
                     f'{np.mean([t["stage2_fallbacks"] for t in trials]):.2f} | '
                     f'{np.mean([t["stage1_steps"] for t in trials]):.1f} |')
    return lines + ['']


def failures_section(cells):
    """How each cell's failed trials ended (push_learning.evaluation.failures)."""
    table = failures.table_lines([(key, cell['trials']) for key, cell in cells.items()])
    if not table:
        return []
    return ['## Why trials failed', '', 'Every failed trial of each cell, by how it ended '
            '(`python -m push_learning.evaluation.failures cells/CELL.json`):', '', *table, '',
            *failures.legend_lines(), '']


def fig10_section(cells):
    cell = cells.get('fig10-fde')
    lines = ['## Fig. 10: FDE on a held-out set', '']
    if cell is None:
        return lines + ['(not run yet)', '']
    context = cell['context']
    lines += [f'{context["stored_sequences"]} sequences ({context["pushes"]} pushes) collected afresh with seed '
              f'{context["heldout_seed"]} (the training data used seed 0; the training shapes, the paper\'s §IV '
              'distribution). Mean (median) error of the predicted pose change:', '',
              '| FDE input | position, mm | orientation, deg | paper: position, mm | paper: orientation, deg |',
              '| --- | --- | --- | --- | --- |']
    for row in cell['series']:
        paper = paper_results.FIG10.get(row['pcom_input'] if row['weights'] != 'fde.pt' or
                                        row['pcom_input'] == 'pcom' else None)
        lines.append(f'| {row["label"]} | {row["position_mm"]["mean"]:.2f} ({row["position_mm"]["median"]:.2f}) | '
                     f'{row["orientation_deg"]["mean"]:.2f} ({row["orientation_deg"]["median"]:.2f}) | '
                     + (f'{paper["position_mm"]:.2f} | {paper["orientation_deg"]:.2f} |' if paper else '– | – |'))
    return lines + ['', '![Fig. 10](fig10_fde_errors.png)', '']


def provenance_section(cells, results):
    lines = ['## How these numbers were made', '']
    runs = {}
    for cell in cells.values():
        for run in cell['provenance']['runs']:
            runs.setdefault((run['command'], run['started']), run)
    # Each weights file's hashes, with the cells each ran in: cells that do not use a model
    # (uniform proposals use no CAP) need not be rerun when that model is replaced.
    weights = {}
    for key, cell in cells.items():
        for name, digest in cell['context']['weights_sha256'].items():
            weights.setdefault(name, {}).setdefault(digest, []).append(key)
    commits = sorted({(r['code']['commit'], r['code']['clean']) for r in runs.values()}, key=str)
    machines = sorted({(r['machine']['cpu_model'], r['machine']['cores'], r['machine']['processes'],
                        r['machine']['torch_threads_per_process']) for r in runs.values()})
    lines += [f'- code: ' + ', '.join(f'`{c}` ({"clean tree" if clean else "DIRTY tree"})' for c, clean in commits)]
    lines += ['- weights (SHA-256): ' + ', '.join(
        f'`{name}` ' + ('; '.join(f'{digest[:16]}… ({len(keys)} cells: {", ".join(keys)})'
                                  for digest, keys in digests.items()) if len(digests) > 1
                        else f'{next(iter(digests))[:16]}…')
        for name, digests in sorted(weights.items()))]
    lines += [f'- machine: {m[0]}, {m[1]} cores, {m[2]} worker processes of {m[3]} torch thread(s)' for m in machines]
    runs_file = pathlib.Path(results) / 'runs.json'
    if runs_file.is_file():
        for entry in json.loads(runs_file.read_text()):
            lines.append(f'- run `{runnable_today(entry["command"])}`: started {entry["started"]}, {entry["elapsed_s"] / 60:.1f} min'
                         f' wall, {entry["trials_run"]} trials run')
    verifications = pathlib.Path(results) / 'verifications.json'
    if verifications.is_file():
        for entry in json.loads(verifications.read_text()):
            for cell in entry['cells']:
                backend = ' on Ray workers' if '--backend ray' in entry['command'] else ''
                lines.append(f'- rerun `{cell["cell"]}` at `{entry["code"]["commit"][:12]}` ({entry["started"]}{backend}): '
                             f'{cell["identical_trials"]}/{cell["trials"]} trials identical field by field, summary '
                             f'{"identical" if cell["summary_identical"] else "DIFFERENT"}')
    lines += ['', 'Each cell file in `cells/` holds its trials (per-trial JSON), its configuration and its '
              'provenance; rerun one with `python -m push_learning.evaluation.reproduce --split SPLIT --trials T '
              '--cells KEY --out THIS_FOLDER --verify`, which compares every trial field by field (bit for bit on '
              'the CPU model that made the cell: another takes other paths, docs/evaluation.md).', '',
              '| cell | trials | worker time, min | run(s): code, CPU, start |', '| --- | --- | --- | --- |']
    for key, cell in cells.items():
        if 'trials' in cell:
            started = ', '.join(f'`{run["code"]["commit"][:7]}`, {run["machine"]["cpu_model"]}, {run["started"]}'
                                for run in cell['provenance']['runs'])
            lines.append(f'| `{key}` | {len(cell["trials"])} | {cell["provenance"]["worker_seconds"] / 60:.1f} | '
                         f'{started} |')
    return lines + ['']


def box_figure(cells, table, path, title, group_label):
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    chosen = [c for c in cells.values() if c['cell']['table'] == table]
    if not chosen:
        return None
    shapes = sorted({t['shape'] for c in chosen for t in c['trials']})
    width = 0.8 / len(chosen)
    figure, axes = plt.subplots(figsize=(max(8, 1.4 * len(shapes) * max(1, len(chosen) / 4)), 4.2))
    colours = plt.get_cmap('viridis')(np.linspace(0, 0.9, len(chosen)))
    for k, cell in enumerate(chosen):
        data = [[t['stage2_steps'] for t in cell['trials'] if t['shape'] == s and t['success']] or [np.nan]
                for s in shapes]
        positions = np.arange(len(shapes)) + (k - (len(chosen) - 1) / 2) * width
        parts = axes.boxplot(data, positions=positions, widths=width * 0.85, whis=(10, 90), showfliers=False,
                             patch_artist=True, manage_ticks=False)
        for box in parts['boxes']:
            box.set_facecolor(colours[k])
        axes.plot([], [], 's', color=colours[k], label=str(row_key(cell)))
    axes.set_xticks(np.arange(len(shapes)), shapes)
    axes.set_ylabel('stage-2 pushes of successful trials')
    axes.set_title(title + ' (whiskers: 10th and 90th percentiles)')
    axes.legend(title=group_label, fontsize=8, ncol=min(len(chosen), 8), loc='upper center',
                bbox_to_anchor=(0.5, -0.1), frameon=False)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def fig10_figure(cells, path):
    cell = cells.get('fig10-fde')
    if cell is None:
        return None
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for axis, field, unit in ((axes[0], 'position_mm', 'position error, mm'),
                              (axes[1], 'orientation_deg', 'orientation error, deg')):
        stats = []
        for row in cell['series']:
            q = row[field]['percentiles']
            stats.append({'med': q[50], 'q1': q[25], 'q3': q[75], 'whislo': q[10], 'whishi': q[90],
                          'mean': row[field]['mean'], 'label': f"{row['pcom_input'].upper()} into {row['weights']}"})
        axis.bxp(stats, showmeans=True, showfliers=False)
        for k, row in enumerate(cell['series']):
            paper = paper_results.FIG10.get(row['pcom_input']) if row['weights'] != 'fde.pt' or \
                row['pcom_input'] == 'pcom' else None
            if paper:
                axis.plot(k + 1, paper[field], 'rx', markersize=9, label='paper mean' if k == 0 else None)
        axis.set_ylabel(unit)
        axis.tick_params(axis='x', labelsize=7)
    axes[0].legend(fontsize=8)
    figure.suptitle('FDE error on the held-out set (box 25–75 %, whiskers 10–90 %, triangle: mean)')
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


BASELINE_KEYS = ('full-proposed-n50', 'full-uniform-fde-n50', 'full-uniform-fde-n200', 'full-uniform-fde-n1000',
                 'full-stage1-only', 'rotate-no_fde-n50', 'translate-no_fde-n50')
EXTENSION_KEYS = ('full-proposed-n50', 'full-proposed-n50-means')
LONG_PUSH_KEYS = ('translate-proposed-n50', f'translate-{Variant(stage2_push_length=LONG_STAGE2_PUSH).key}')
REFINED = Variant(refined_pcom=True).key
REFINED_PCOM_KEYS = ('full-proposed-n50', f'full-{REFINED}',
                     *(key for n in (50, 10, 3)
                       for key in ((f'full-proposed-n{n}',) if n != 50 else ())
                       + (f'full-{dataclasses.replace(QUICK_STAGE1, num_samples=n).key}',)),
                     'rotate-proposed-n50', f'rotate-{REFINED}', 'translate-proposed-n50', f'translate-{REFINED}')
EDGE_AWARE_KEYS = tuple(key for n in EDGE_AWARE_SAMPLES
                        for key in (f'full-proposed-n{n}', f'full-{Variant(num_samples=n, edge_aware=True).key}'))
ABLATION_KEYS = ('full-proposed-n50', 'full-proposed-n50-asdrawn', 'full-proposed-n50-short-stage1',
                 'translate-proposed-n50', 'translate-proposed-n50-asdrawn')


def render(results):
    cells = load_cells(results)
    trial_cells = {k: c for k, c in cells.items() if 'trials' in c}
    any_cell = next(iter(trial_cells.values()), None)
    split = any_cell['context']['split'] if any_cell else '?'
    lines = ['# Evaluation report', '',
             f'Generated by `python -m push_learning.evaluation.report` from the cell files in `cells/`. Split: '
             f'**{split}** (docs/evaluation.md). Success is judged by ground truth: within 5 cm and 10° after at '
             'most 20 stage-2 pushes (paper §IV). N is exactly N candidates from CAP.', '']
    lines += paper_table(trial_cells, 'table1', 'Table I: push to a pose (experiment 1)', 'N')
    lines += ['![Fig. 7](fig7_full_steps.png)', '']
    lines += paper_table(trial_cells, 'table2', 'Table II: pure rotation', 'configuration')
    lines += ['![Fig. 8](fig8_rotate_steps.png)', '']
    lines += paper_table(trial_cells, 'table3', 'Table III: pure translation', 'configuration')
    lines += ['![Fig. 9](fig9_translate_steps.png)', '']
    lines += comparison_table(trial_cells, 'Baselines, same trials',
                              'Does CAP need fewer samples than uniform sampling (the paper\'s claim)? Uniform '
                              'pushes around the perceived contour (the collector\'s distribution) scored by FDE, '
                              'stage 1 alone, and CAP without FDE (test model 3). Decision times are per stage-2 '
                              'step, one torch thread per worker process.', BASELINE_KEYS)
    lines += comparison_table(trial_cells, 'Extension: CAP\'s component means added to the N samples',
                              'Not the paper\'s N: each step scores N + 8 candidates.', EXTENSION_KEYS)
    lines += long_push_section(trial_cells)
    lines += refined_pcom_section(trial_cells)
    lines += edge_aware_section(trial_cells)
    lines += comparison_table(trial_cells, 'Ablations of the planner\'s changes (issue 10), same trials',
                              'The proposed rows move each CAP sample along its own line to start 4 mm of '
                              'pusher travel before the perceived contour (`PlannerConfig.candidate_gap`) and let '
                              'stage 1 push up to 5 cm while the target is far (`stage1_max_travel`); here each '
                              'is switched off in turn. Both were chosen on the dev split (docs/evaluation.md).',
                              ABLATION_KEYS)
    lines += failures_section(trial_cells)
    lines += fig10_section(cells)
    lines += provenance_section(trial_cells, results)
    return '\n'.join(lines) + '\n', cells


def write_report(results):
    results = pathlib.Path(results)
    text, cells = render(results)
    box_figure(cells, 'table1', results / 'fig7_full_steps.png', 'Fig. 7: push to a pose, by N', 'N')
    box_figure(cells, 'table2', results / 'fig8_rotate_steps.png', 'Fig. 8: pure rotation', 'configuration')
    box_figure(cells, 'table3', results / 'fig9_translate_steps.png', 'Fig. 9: pure translation', 'configuration')
    fig10_figure(cells, results / 'fig10_fde_errors.png')
    path = results / 'REPORT.md'
    path.write_text(text)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--results', required=True, help='folder written by reproduce')
    args = parser.parse_args(argv)
    print(f'report: {write_report(args.results)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
