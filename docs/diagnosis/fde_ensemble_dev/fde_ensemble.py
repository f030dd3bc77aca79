"""`reproduce` or `benchmark_decision` with the stage-2 choice scored by several FDEs at
once (a diagnosis, not a planner option): each candidate's score is the mean, over the FDEs, of the squared
scaled error the planner computes with one (push_planner.planner.TwoStagePlanner.
choose_push), so a push the FDEs disagree on scores worse than its mean prediction alone
would. The first FDE is the one in --weights (its inputs and its off-table check are the
planner's as usual); each --member adds one.

    python docs/diagnosis/fde_ensemble_dev/fde_ensemble.py --member FDE.pt [--member ...] \
        -- --split dev --trials 100 --cells rotate-proposed-n50 --no-fig10 --processes 1 \
        --weights DIR --out OUT
    python docs/diagnosis/fde_ensemble_dev/fde_ensemble.py --tool benchmark_decision \
        --member FDE.pt -- --weights DIR --samples 50 --out OUT.json

It patches the planner module in this process, so a reproduce run must be in one process
(--processes 1: workers from a forkserver would not see the patch), a benchmark cannot
compare --against another planner (the patch would score that one with the ensemble too),
and the PCOM-averaged score must be off (the patch uses its hypotheses as the FDEs). The
run's record names this script's command and each member's path and sha256.
"""
import argparse
import importlib
import pathlib
import shlex
import sys

import numpy as np

import push_planner.planner as planner
from push_learning.evaluation.provenance import sha256
from push_planner.models.checkpoint import load_model

SCRIPT = 'docs/diagnosis/fde_ensemble_dev/fde_ensemble.py'
TOOLS = ('reproduce', 'benchmark_decision')


def install(members):
    """Make the planner score with its own FDE and `members` [(model, normalizer)]: the
    PCOM 'hypotheses' become one copy of the estimate per FDE, and FDE's prediction of the
    k-th copy's rows is the k-th FDE's."""
    count = 1 + len(members)
    predict = planner.fde_predict

    def hypotheses(pcom_rel, radius, _count):
        if radius is not None:
            raise SystemExit('fde_ensemble: the PCOM-averaged score (score_pcom_radius) must be off')
        return np.repeat(np.asarray(pcom_rel, dtype=float).reshape(1, 2), count, axis=0)

    def ensemble_predict(model, normalizer, **values):
        rows = len(values['action_rel']) // count
        return np.concatenate([
            predict(fde, norm, **{name: None if v is None else v[k * rows:(k + 1) * rows] for name, v in values.items()})
            for k, (fde, norm) in enumerate([(model, normalizer)] + members)])

    planner.pcom_hypotheses, planner.fde_predict = hypotheses, ensemble_predict


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--tool', choices=TOOLS, default='reproduce', help='what to run (push_learning.evaluation.TOOL)')
    parser.add_argument('--member', action='append', required=True, help='another FDE checkpoint (repeatable)')
    parser.add_argument('tool_args', nargs=argparse.REMAINDER, help="-- then the tool's arguments")
    args = parser.parse_args(argv)
    rest = args.tool_args[1:] if args.tool_args[:1] == ['--'] else args.tool_args
    if args.tool == 'reproduce':
        processes = rest[rest.index('--processes') + 1] if '--processes' in rest else None
        if processes != '1':
            parser.error('pass --processes 1 to reproduce (the patch does not reach worker processes)')
    elif '--against' in rest:
        parser.error('benchmark_decision --against cannot be used (the patch would change that planner too)')
    members = []
    for path in args.member:
        if not pathlib.Path(path).is_file():
            parser.error(f'{path}: no such FDE checkpoint')
        model, normalizer, info = load_model(path)
        if info['model_kind'] != 'fde':
            parser.error(f'{path}: holds a {info["model_kind"]} model, not an FDE')
        members.append((model, normalizer))
    install(members)
    tool = importlib.import_module(f'push_learning.evaluation.{args.tool}')
    record_run = tool.run_record

    def run_record(*record_args, **record_kwargs):
        record = record_run(*record_args, **record_kwargs)
        record['command'] = shlex.join(['python', SCRIPT, *argv])
        record['fde_ensemble_members'] = [{'path': path, 'sha256': sha256(path)} for path in args.member]
        return record

    tool.run_record = run_record
    return tool.main(rest)


if __name__ == '__main__':
    sys.exit(main())
