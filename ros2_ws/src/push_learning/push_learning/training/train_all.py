"""Train the shipped models in order: CAP (and its mask encoder), then PPE on CAP's frozen
encoder, then FDE, plus the FDE with VCOM in place of PCOM for the paper's Fig. 10
comparison. Paper hyper-parameters unless overridden.

    python -m push_learning.training.train_all --data data/paper --out ros2_ws/src/push_planner/weights
"""
import argparse
import json
import pathlib
import sys
import time

from push_planner.models.checkpoint import load_checkpoint
from push_learning.training import train_cap, train_fde, train_ppe
from push_planner.version import git_state


MODELS = ('cap', 'ppe', 'fde', 'fde_vcom')     # in training order: PPE uses CAP's frozen encoder


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--data', required=True, help='dataset directory (push_learning.dataset.collect)')
    parser.add_argument('--out', required=True, help='directory for cap.pt, ppe.pt, fde.pt, fde_vcom.pt')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--threads', type=int, default=2)
    parser.add_argument('--cap-epochs', type=int, default=6)
    parser.add_argument('--ppe-epochs', type=int, default=40)
    parser.add_argument('--fde-epochs', type=int, default=60)
    parser.add_argument('--fde-vcom-epochs', type=int, default=None,
                        help='epochs of the VCOM-input FDE (Fig. 10 comparison only; default: --fde-epochs)')
    parser.add_argument('--models', nargs='+', choices=MODELS, default=list(MODELS),
                        help='train only these (PPE needs cap.pt in --out, trained here or before); two runs '
                             'with disjoint --models can share --out, e.g. FDE beside CAP on a spare core')
    parser.add_argument('--patience', type=int, default=5)
    parser.add_argument('--cap-encoder-channels', type=int, nargs='+', default=None, metavar='C',
                        help="CAP's small mask encoder's conv widths (train_cap --encoder-channels; PPE "
                             "reuses that encoder); default: the shipped architecture's")
    parser.add_argument('--no-progress', action='store_true')
    parser.add_argument('--force', action='store_true',
                        help='retrain models whose checkpoint exists (default: keep them, so an interrupted '
                             'run resumes with the next model)')
    parser.add_argument('--allow-dirty', action='store_true',
                        help='train although tracked files have uncommitted changes (the checkpoints then say '
                             '".dirty" and cannot be traced to a commit; never for weights that ship)')
    args = parser.parse_args(argv)
    state = git_state()
    if state is not None and not state['clean'] and not args.allow_dirty:
        parser.error('the source tree has uncommitted changes: commit them first, so that each checkpoint names '
                     'the code that trained it (or pass --allow-dirty for a throwaway run)')
    out = pathlib.Path(args.out)
    if 'ppe' in args.models and 'cap' not in args.models and not (out / 'cap.pt').is_file():
        parser.error(f'--models ppe without cap: PPE trains on the frozen encoder of {out / "cap.pt"}, '
                     'which does not exist (add cap to --models)')
    out.mkdir(parents=True, exist_ok=True)
    common = ['--data', args.data, '--seed', str(args.seed), '--threads', str(args.threads),
              '--patience', str(args.patience)] + (['--no-progress'] if args.no_progress else [])
    runs = [
        ('cap', train_cap.main, ['--out', str(out / 'cap.pt'), '--epochs', str(args.cap_epochs)]
         + (['--encoder-channels', *map(str, args.cap_encoder_channels)] if args.cap_encoder_channels else [])),
        ('ppe', train_ppe.main, ['--out', str(out / 'ppe.pt'), '--cap', str(out / 'cap.pt'),
                                 '--epochs', str(args.ppe_epochs)]),
        ('fde', train_fde.main, ['--out', str(out / 'fde.pt'), '--epochs', str(args.fde_epochs)]),
        ('fde_vcom', train_fde.main, ['--out', str(out / 'fde_vcom.pt'),
                                      '--epochs', str(args.fde_vcom_epochs or args.fde_epochs),
                                      '--pcom-source', 'vcom']),
    ]
    log_path = out / 'training_log.json'
    for name, train, extra in runs:
        if name not in args.models:
            continue
        command = f'python -m push_learning.training.train_{name.split("_")[0]} ' + ' '.join(common + extra)
        # A checkpoint is complete once its final held-out metrics are in; a run stopped
        # mid-training leaves only the best epoch so far, which is trained again.
        path = out / f'{name}.pt'
        metrics = load_checkpoint(path)['metrics'] if path.is_file() else {}
        if not args.force and 'validation' in metrics:
            print(f'[train_all] {name}: {path} is complete, kept (--force retrains)')
            # Trained by an interrupted run, or by another: its checkpoint knows how long it took.
            record_in_log(log_path, name, {'command': command, 'seconds': metrics['seconds'],
                                           'result': {k: v for k, v in metrics.items() if k != 'validation'}},
                          replace=False)
            continue
        started = time.monotonic()
        print(f'[train_all] {name}: {" ".join(extra)}', flush=True)
        result = train(common + extra)
        record_in_log(log_path, name, {'command': command, 'seconds': time.monotonic() - started,
                                       'result': result.as_metrics()})     # after each model: resumable
    print(f'[train_all] done: {out}')
    return 0


def record_in_log(log_path, name, entry, replace=True):
    """Write one model's entry into training_log.json, read afresh, so that runs with
    disjoint --models sharing a folder keep each other's entries (in training order)."""
    log = json.loads(log_path.read_text()) if log_path.is_file() else {}
    if name in log and not replace:
        return
    log[name] = entry
    ordered = {model: log[model] for model in MODELS if model in log}
    temporary = log_path.with_suffix('.json.tmp')
    temporary.write_text(json.dumps(ordered, indent=2))
    temporary.replace(log_path)


if __name__ == '__main__':
    sys.exit(main())
