"""PPE's PCOM error on a dataset's held-out sequences, split by the length of their first push.

Stage 1's greedy pushes are up to 10 cm long, the paper's training pushes 2.5 cm; this
measures what a PPE makes of each (a dataset collected with `collect --long-pushes` has
both). The held-out sequences are those `train_ppe` validates on (the same fraction and
seed), so a PPE trained on `--data` is measured on sequences it never saw.

    python -m push_learning.evaluation.ppe_accuracy --data DIR --ppe shipped.pt long.pt --out FILE.json
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np
import torch

from push_common.protocol import PUSH_LENGTH
from push_learning.evaluation.provenance import code, now, sha256
from push_learning.metrics import ppe_error_by_step
from push_learning.training.data import load_split_transitions
from push_planner.models.checkpoint import load_model

SHOWN_INTERACTIONS = (1, 2, 3, 5, 8)


def first_push_lengths(transitions) -> dict:
    """{sequence id: length (m) of its first push} (the action is relative to the VCOM)."""
    first = transitions.step == 0
    action = transitions.action_rel[first]
    return dict(zip(transitions.sequence[first].tolist(), np.hypot(*(action[:, 2:] - action[:, :2]).T).tolist()))


def groups_of(transitions, long_over: float) -> dict:
    """{group name: row indices}: every held-out sequence, those whose first push is the
    paper's 2.5 cm, and those whose first push is longer than `long_over` (m)."""
    lengths = first_push_lengths(transitions)
    first_length = np.array([lengths[s] for s in transitions.sequence.tolist()])
    return {'all': np.arange(len(transitions)),
            'first push 2.5 cm': np.flatnonzero(np.isclose(first_length, PUSH_LENGTH, atol=1e-4)),
            f'first push over {long_over * 100:g} cm': np.flatnonzero(first_length > long_over)}


@torch.no_grad()
def measure(data, checkpoints, long_over=0.03, val_fraction=0.1, seed=0) -> dict:
    """Each checkpoint's PCOM error (mm) by interaction on each group of held-out sequences."""
    _, val, dataset_info = load_split_transitions(data, val_fraction, seed)
    groups = groups_of(val, long_over)
    results = {}
    for path in checkpoints:
        model, normalizer, checkpoint = load_model(path)
        if getattr(model, 'kind', None) != 'ppe':
            raise ValueError(f'{path}: a {model.kind!r} checkpoint, expected a PPE')
        crop, expected = checkpoint.get('dataset_info', {}).get('crop'), dataset_info['crop']
        if crop is not None and crop != expected:
            raise ValueError(f'{path}: trained on crops {crop}, the dataset gives {expected}')
        results[str(path)] = {name: ppe_error_by_step(model, normalizer, val.subset(rows))
                              for name, rows in groups.items() if len(rows)}
    sequences = {name: int(len(np.unique(val.sequence[rows]))) for name, rows in groups.items()}
    return {'sequences': sequences, 'results': results}


def table(measured: dict) -> str:
    columns = ' | '.join(f'after push {i}' for i in SHOWN_INTERACTIONS)
    lines = [f'| PPE | held-out sequences | {columns} | mean |', '| --- ' * (3 + len(SHOWN_INTERACTIONS)) + '|']
    for path, by_group in measured['results'].items():
        for group, metrics in by_group.items():
            errors = metrics['pcom_mm_by_interaction']
            cells = ' | '.join(f'{errors[i - 1]:.1f}' if i <= len(errors) else '–' for i in SHOWN_INTERACTIONS)
            lines.append(f'| {path} | {group} '
                         f'({measured["sequences"][group]}) | {cells} | {metrics["pcom_mm_mean"]:.1f} |')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--data', required=True, help='a dataset directory (collect --out)')
    parser.add_argument('--ppe', nargs='+', required=True, help='PPE checkpoints to measure')
    parser.add_argument('--long-over', type=float, default=0.03, help='m: a first push longer than this is long')
    parser.add_argument('--val-fraction', type=float, default=0.1, help="as train_ppe's")
    parser.add_argument('--seed', type=int, default=0, help="as train_ppe's")
    parser.add_argument('--out', default=None, help='write the figures and their provenance as JSON here')
    args = parser.parse_args(argv)
    for path in args.ppe:
        if not pathlib.Path(path).is_file():
            parser.error(f'--ppe {path}: no such file')
    measured = measure(args.data, args.ppe, args.long_over, args.val_fraction, args.seed)
    print(table(measured))
    if args.out:
        record = {'command': 'python -m push_learning.evaluation.ppe_accuracy ' + ' '.join(argv or sys.argv[1:]),
                  'started': now(), 'code': code(), 'data': str(pathlib.Path(args.data).resolve()),
                  'ppe_sha256': {path: sha256(path) for path in args.ppe}, **measured}
        pathlib.Path(args.out).write_text(json.dumps(record, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
