"""Why trials failed: each failed trial of a cell or robustness level put in one kind.

A success rate says how often, not why; a level that fails 40 of 140 trials because
perception lost the object needs another fix than one whose trials run out of pushes.
The kind comes from what every trial records (push_learning.evaluation.closed_loop):
the ground-truth `success`, the planner's own `planner_success` (it stopped within the
tolerances as it perceived them) and the episode's `message` (push_planner.episode and
the environments' EpisodeAborted texts).

    python -m push_learning.evaluation.failures FILE [FILE ...]

prints, for each cell or level file (docs/results/cells/*.json,
docs/results/**/levels/*.json), its failures by kind and by shape.
"""
from __future__ import annotations

import argparse
import collections
import json
import pathlib
import sys

# (kind, its column label, what it means), in the order tables list them.
FAILURE_KINDS = (
    ('perceived_at_goal', 'stopped at a perceived goal', 'stopped at the goal as perceived, outside it by ground truth'),
    ('out_of_pushes', 'out of pushes', 'not within tolerance after the stage-2 pushes allowed'),
    ('fell_off', 'fell off', 'the object fell off the table'),
    ('perception', 'perception failed', 'perception failed (object split into regions, or at the image border)'),
    ('push_refused', 'push refused', 'the executor refused a push (its start on the object) after every back-off'),
    ('no_push', 'no executable push', 'no sampled push, nor a greedy one, could be executed'),
    ('other', 'other', 'any other ending (cancelled, an error)'),
)
KIND_NAMES = tuple(kind for kind, _, _ in FAILURE_KINDS)
SHORT = {kind: label for kind, label, _ in FAILURE_KINDS}


def ended_in_fall(trial) -> bool:
    """The episode ended because the object fell off the table (the environments' text)."""
    return 'fell off the table' in trial.get('message', '')


def failure_kind(trial) -> str | None:
    """The kind (FAILURE_KINDS) of a failed trial's ending; None for a success."""
    if trial['success']:
        return None
    message = trial.get('message', '')
    if trial.get('planner_success'):
        return 'perceived_at_goal'
    if message.startswith('not within tolerance after'):
        return 'out_of_pushes'
    if ended_in_fall(trial):
        return 'fell_off'
    if message.startswith('aborted') and 'perception' in message:
        return 'perception'
    if message.startswith('aborted: push rejected'):
        return 'push_refused'
    if message.startswith('none of') and 'can be executed' in message:
        return 'no_push'
    return 'other'


def failure_counts(trials) -> dict:
    """{kind: failed trials of that kind}, kinds with none left out, in FAILURE_KINDS order."""
    counts = collections.Counter(failure_kind(trial) for trial in trials)
    return {kind: counts[kind] for kind in KIND_NAMES if counts[kind]}


def failures_by_shape(trials) -> dict:
    """{shape: failed trials}, most first (ties in shape order), shapes without failures left out."""
    counts = collections.Counter(trial['shape'] for trial in trials if not trial['success'])
    return dict(sorted(counts.items(), key=lambda item: (-item[1], item[0])))


def describe(trials, shapes: int = 2) -> str:
    """One line: '11 out of pushes, 9 perception failed, ...; most in object6 (14), object2 (13)'
    (the `shapes` shapes with the most failures); '' without failures."""
    counts = failure_counts(trials)
    if not counts:
        return ''
    kinds = ', '.join(f'{count} {SHORT[kind]}' for kind, count in counts.items())
    worst = ', '.join(f'{shape} ({count})' for shape, count in list(failures_by_shape(trials).items())[:shapes])
    return f'{kinds}; most in {worst}'


def table_lines(rows) -> list:
    """A Markdown table of failures by kind: `rows` are (label, trials) pairs; a row per
    label with failures, a column per kind that occurs, and the shapes failing most."""
    rows = [(label, trials, failure_counts(trials)) for label, trials in rows]
    rows = [row for row in rows if row[2]]
    if not rows:
        return []
    kinds = [kind for kind in KIND_NAMES if any(kind in counts for _, _, counts in rows)]
    lines = ['| | trials | failed | ' + ' | '.join(SHORT[kind] for kind in kinds) + ' | most failures in |',
             '| --- | --- | --- | ' + ' | '.join('---' for _ in kinds) + ' | --- |']
    for label, trials, counts in rows:
        worst = ', '.join(f'{shape} {count}' for shape, count in list(failures_by_shape(trials).items())[:3])
        lines.append(f'| {label} | {len(trials)} | {sum(counts.values())} | '
                     + ' | '.join(str(counts.get(kind, 0)) for kind in kinds) + f' | {worst} |')
    return lines


def legend_lines() -> list:
    return ['Kinds: ' + '; '.join(f'*{label}*: {meaning}' for _, label, meaning in FAILURE_KINDS) + '.']


def read_trials(path) -> tuple[str, list]:
    """(label, trials) of a cell or robustness-level result file."""
    document = json.loads(pathlib.Path(path).read_text())
    trials = document.get('trials') if isinstance(document, dict) else None
    if not isinstance(trials, list) or not all(isinstance(t, dict) and 'success' in t for t in trials):
        raise ValueError(f'{path}: not a cell or level result file (no trials with a success field)')
    if 'cell' in document:
        label = document['cell'] if isinstance(document['cell'], str) else document['cell'].get('key', str(path))
    elif 'factor' in document:
        label = f"{document['factor']}={document['level']:g}"
    else:
        label = pathlib.Path(path).stem
    return label, trials


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('files', nargs='+', help='cell or robustness-level result files (JSON)')
    args = parser.parse_args(argv)
    rows = []
    for path in args.files:
        try:
            rows.append(read_trials(path))
        except (OSError, ValueError) as error:
            parser.error(str(error))
    lines = table_lines(rows)
    print('\n'.join(lines + [''] + legend_lines()) if lines else 'no failed trials')
    return 0


if __name__ == '__main__':
    sys.exit(main())
