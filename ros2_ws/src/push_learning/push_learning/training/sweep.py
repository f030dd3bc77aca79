"""A training sweep: one model trained at each learning rate x seed, each run a job on
a backend (a local process pool, or Ray workers on a cluster), each writing its own
self-describing checkpoint and metrics; a summary table at the end.

    python -m push_learning.training.sweep --model fde --data data/paper --out sweeps/fde \\
        --lr 1e-4 3e-4 1e-3 --seeds 0 1 2 [--backend ray --address HOST:PORT]

Runs land in OUT/<model>-lr<lr>-seed<seed>/ (<model>.pt and metrics.json); a rerun
skips the runs whose metrics.json is there, so an interrupted sweep resumes. Data and
OUT are paths every worker reads and writes (shared storage on a cluster).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import time

from push_learning.dataset.format import METADATA_FILE
from push_learning.evaluation.provenance import code, command_line, machine, now
from push_learning.parallel import add_backend_arguments, backend_from_args
from push_learning.training.loop import TrainConfig

MODULE = 'push_learning.training.sweep'
# Each model's paper optimiser settings (its trainer's CLI defaults).
MODEL_DEFAULTS = {'cap': dict(batch_size=64, lr=1e-3), 'fde': dict(batch_size=200, lr=1e-4),
                  'ppe': dict(batch_size=64, lr=1e-3)}
# The held-out figure each model's run is ranked by, from its checkpoint's metrics.
SUMMARY_METRIC = {'cap': ('validation', 'nll_metres'), 'fde': ('validation', 'pcom', 'position_mm_mean'),
                  'ppe': ('validation', 'pcom_mm_last')}


@dataclasses.dataclass(frozen=True)
class SweepRun:
    """One training of the sweep."""

    model: str
    data: str
    out: str            # the run's folder
    config: TrainConfig
    val_fraction: float
    cap: str | None     # PPE's CAP checkpoint (its encoder)

    @property
    def name(self) -> str:
        return pathlib.Path(self.out).name


def run_name(model, lr, seed) -> str:
    return f'{model}-lr{lr:g}-seed{seed}'


def _no_setup():
    """The sweep's workers need no state: each run loads its own data."""


def train_run(run: SweepRun) -> dict:
    """Train one run, write OUT/metrics.json; returns its summary row."""
    import torch
    from push_planner.models.checkpoint import load_model
    torch.set_num_threads(run.config.threads)
    folder = pathlib.Path(run.out)
    folder.mkdir(parents=True, exist_ok=True)
    checkpoint = folder / f'{run.model}.pt'
    if run.model == 'cap':
        from push_learning.training.train_cap import train_cap
        result = train_cap(run.data, checkpoint, run.config, val_fraction=run.val_fraction)
    elif run.model == 'fde':
        from push_learning.training.train_fde import train_fde
        result = train_fde(run.data, checkpoint, run.config, val_fraction=run.val_fraction)
    else:
        from push_learning.training.train_ppe import train_ppe
        result = train_ppe(run.data, run.cap, checkpoint, run.config, val_fraction=run.val_fraction)
    metrics = load_model(checkpoint)[2]['metrics']
    value = metrics
    for key in SUMMARY_METRIC[run.model]:
        value = value.get(key, {}) if isinstance(value, dict) else None
    row = {'run': run.name, 'lr': run.config.lr, 'seed': run.config.seed, 'best_val_loss': result.best_val_loss,
           'best_epoch': result.best_epoch, 'epochs_run': result.epochs_run, 'seconds': round(result.seconds, 1),
           '.'.join(SUMMARY_METRIC[run.model]): value if isinstance(value, (int, float)) else None,
           'checkpoint': str(checkpoint)}
    (folder / 'metrics.json').write_text(json.dumps({'summary': row, 'metrics': metrics,
                                                     'train_config': dataclasses.asdict(run.config)}, indent=1))
    return row


def format_summary(rows, model) -> str:
    metric = '.'.join(SUMMARY_METRIC[model])
    lines = [f'{"run":<28} {"lr":>8} {"seed":>4} {"val loss":>10} {"best ep":>7} {metric:>30} {"s":>7}']
    for row in sorted(rows, key=lambda r: r['best_val_loss']):
        figure = '-' if row[metric] is None else f'{row[metric]:.4f}'
        lines.append(f'{row["run"]:<28} {row["lr"]:>8g} {row["seed"]:>4} {row["best_val_loss"]:>10.4f} '
                     f'{row["best_epoch"]:>7} {figure:>30} {row["seconds"]:>7.1f}')
    return '\n'.join(lines)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--model', choices=sorted(MODEL_DEFAULTS), required=True)
    parser.add_argument('--data', required=True, help='dataset directory (collect output)')
    parser.add_argument('--out', required=True, help='the sweep folder (created or resumed)')
    parser.add_argument('--lr', type=float, nargs='+', default=None, help="learning rates (default: the model's)")
    parser.add_argument('--seeds', type=int, nargs='+', default=[0])
    parser.add_argument('--cap', default=None, help='CAP checkpoint whose encoder PPE uses (--model ppe)')
    parser.add_argument('--epochs', type=int, default=100)
    parser.add_argument('--patience', type=int, default=10)
    parser.add_argument('--max-steps', type=int, default=None, help='optimiser steps per run at most')
    parser.add_argument('--batch-size', type=int, default=None, help="default: the model's")
    parser.add_argument('--val-fraction', type=float, default=0.1)
    parser.add_argument('--processes', type=int, default=None, help='runs at once (default: all cores)')
    add_backend_arguments(parser)
    args = parser.parse_args(argv)
    if not (pathlib.Path(args.data) / METADATA_FILE).is_file():
        parser.error(f'--data: {args.data} is not a dataset (no {METADATA_FILE})')
    if args.model == 'ppe' and not (args.cap and pathlib.Path(args.cap).is_file()):
        parser.error('--model ppe needs --cap, an existing CAP checkpoint')
    defaults = MODEL_DEFAULTS[args.model]
    try:
        configs = [TrainConfig(epochs=args.epochs, batch_size=args.batch_size or defaults['batch_size'], lr=lr,
                               patience=args.patience, max_steps=args.max_steps, seed=seed, progress=False)
                   for lr in (args.lr or [defaults['lr']]) for seed in args.seeds]
    except ValueError as error:
        parser.error(str(error))
    out = pathlib.Path(args.out)
    runs = [SweepRun(args.model, str(pathlib.Path(args.data).resolve()),
                     str((out / run_name(args.model, c.lr, c.seed)).resolve()), c, args.val_fraction,
                     str(pathlib.Path(args.cap).resolve()) if args.cap else None) for c in configs]
    done = {}
    for run in runs:
        stored = pathlib.Path(run.out) / 'metrics.json'
        if stored.is_file():
            done[run.name] = json.loads(stored.read_text())['summary']
    todo = [run for run in runs if run.name not in done]
    started, started_at = time.monotonic(), now()
    with backend_from_args(parser, args) as backend:
        print(f'[sweep] {len(runs)} {args.model} runs ({len(done)} done) on {backend.workers} {backend.name} '
              f'workers -> {out}', flush=True)
        for row in backend.imap(train_run, todo, _no_setup):
            done[row['run']] = row
            print(f'[sweep] {row["run"]}: best val loss {row["best_val_loss"]:.4f} (epoch {row["best_epoch"]}, '
                  f'{row["seconds"]:.0f} s)', flush=True)
        backend_record = backend.record()
    rows = [done[run.name] for run in runs]
    print(format_summary(rows, args.model))
    out.mkdir(parents=True, exist_ok=True)
    (out / 'summary.json').write_text(json.dumps(
        {'provenance': {'command': command_line(MODULE, argv), 'started': started_at, 'code': code(),
                        'machine': machine(backend_record['workers']), 'backend': backend_record},
         'model': args.model, 'data': runs[0].data, 'elapsed_s': round(time.monotonic() - started, 1),
         'runs': rows}, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
