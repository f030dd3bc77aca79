"""Cells of the same trials side by side, paired trial by trial with a reference.

A planner change tried on the dev split runs the same trials as the reference (the same
split, seed and trials per shape), so each trial either ends the same or is won or lost
by the change; the won / lost counts say more than two success rates 1-2 points apart.

    python -m push_learning.evaluation.paired REFERENCE.json OTHER.json [OTHER.json ...] \\
        [--labels NAME NAME ...]

Each argument is a cell file (reproduce's cells/*.json); the reference is the first
row. Prints a Markdown table: success, stage-1 pushes (mean over all trials), stage-2
pushes of the successes (median), the failures by kind (push_learning.evaluation.failures)
and the trials won and lost against the reference.
"""
from __future__ import annotations

import argparse
import statistics
import sys

from push_learning.evaluation import failures


def by_trial(trials) -> dict:
    return {(trial['shape'], trial['trial']): trial for trial in trials}


def won_lost(reference, other) -> tuple[int, int]:
    """(trials `other` succeeds in and `reference` fails, the reverse): both {key: trial}."""
    if reference.keys() != other.keys():
        raise ValueError('the cells do not hold the same trials (split, seed, trials per shape or shapes differ)')
    won = sum(other[key]['success'] and not reference[key]['success'] for key in reference)
    lost = sum(reference[key]['success'] and not other[key]['success'] for key in reference)
    return won, lost


def table_lines(rows) -> list:
    """`rows`: (label, trials) pairs, the reference first."""
    runs = [(label, by_trial(trials), failures.failure_counts(trials)) for label, trials in rows]
    reference = runs[0][1]
    kinds = [kind for kind in failures.KIND_NAMES if any(kind in counts for _, _, counts in runs)]
    lines = ['| run | success | stage-1 pushes, mean | stage-2 pushes of successes, median | '
             + ''.join(f'{failures.SHORT[kind]} | ' for kind in kinds) + 'against the first: won / lost |',
             '| --- | --- | --- | --- | ' + '--- | ' * len(kinds) + '--- |']
    for label, run, counts in runs:
        trials = list(run.values())
        wins = [trial for trial in trials if trial['success']]
        won, lost = won_lost(reference, run)
        median = f"{statistics.median(t['stage2_steps'] for t in wins):g}" if wins else '-'
        lines.append(f'| {label} | {len(wins)}/{len(trials)} = {len(wins) / len(trials):.3f} | '
                     f"{statistics.fmean(t['stage1_steps'] for t in trials):.2f} | {median} | "
                     + ''.join(f'{counts.get(kind, 0)} | ' for kind in kinds) + f'{won} / {lost} |')
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('cells', nargs='+', help='cell files of the same trials; the first is the reference')
    parser.add_argument('--labels', nargs='+', default=None, help="each cell's row label (default: its file)")
    args = parser.parse_args(argv)
    if len(args.cells) < 2:
        parser.error('give a reference cell and at least one other')
    if args.labels is not None and len(args.labels) != len(args.cells):
        parser.error(f'--labels: {len(args.labels)} labels for {len(args.cells)} cells')
    rows = []
    for index, path in enumerate(args.cells):
        try:
            label, trials = failures.read_trials(path)
        except (OSError, ValueError) as error:
            parser.error(str(error))
        rows.append((args.labels[index] if args.labels else f'{label} ({path})', trials))
    try:
        print('\n'.join(table_lines(rows)))
    except ValueError as error:
        parser.error(str(error))
    return 0


if __name__ == '__main__':
    sys.exit(main())
