"""The paper's whole evaluation in one command: Tables I-III, Figs. 7-10, the baselines.

    python -m push_learning.evaluation.reproduce --split test --out docs/results
    python -m push_learning.evaluation.reproduce --quick --split dev --out /tmp/quick
    python -m push_learning.evaluation.reproduce --split test --out docs/results --verify --cells full-proposed-n50

Cells (one experiment x one planning variant, on the same trials):

* Table I / Fig. 7: experiment `full`, the proposed model at N = 3, 10, 50, ..., 500;
* Tables II and III / Figs. 8 and 9: `rotate` and `translate`, the proposed model and
  test models 1-3 at N = 50;
* baselines on `full`: uniform pushes around the perceived contour + FDE at N = 50, 200,
  1000 (Push-Net-style sampling), and stage 1 alone continued to the end;
* an extension row: the proposed model with CAP's component means added to N = 50;
* Fig. 10: FDE's error with PCOM and with VCOM on a freshly collected held-out set.

Each trial's result is appended to OUT/trials/CELL.jsonl as it finishes (a killed run
resumes there); a finished cell becomes OUT/cells/CELL.json, which carries its
provenance (command, seeds, split, code version, weights hashes, configuration,
machine, times). Then OUT/REPORT.md and the figures are written from the cell files.
`--verify` reruns the named cells in a scratch folder and compares every trial with the
stored one, field by field (everything but the 'timing' block).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import shutil
import sys
import tempfile
import time

from tqdm import tqdm

from push_learning.evaluation import closed_loop, fde_accuracy, report
from push_common.dataclass_parameters import plain_config
from push_learning.evaluation.provenance import cpu_kind, now, run_record
from push_learning.evaluation.trials import SPLITS, TEST_SEEDS, check_seed
from push_learning.evaluation.plan import CELLS, PAPER_TRIALS
from push_learning.parallel import add_backend_arguments, backend_from_args
from push_learning.run_configuration import RunConfiguration

MODULE = 'push_learning.evaluation.reproduce'
QUICK = {'trials': 1, 'shapes': 2, 'heldout_sequences': 12}


# ------------------------------------------------------------------ cell files
def trial_id(result):
    return result['shape'], result['trial']


def deterministic(result):
    """A trial's result less its timings: equal in every run of the same trial."""
    return {k: v for k, v in result.items() if k != 'timing'}


class CellStore:
    """OUT/trials/KEY.jsonl while a cell runs, OUT/cells/KEY.json once it is complete."""

    def __init__(self, out, cell, context):
        self.cell, self.context = cell, context
        self.partial = pathlib.Path(out) / 'trials' / f'{cell.key}.jsonl'
        self.final = pathlib.Path(out) / 'cells' / f'{cell.key}.json'
        self.results, self.runs = {}, []

    def open(self, run):
        """Load what is stored; refuse to mix trials of another split, seed or code."""
        if self.final.is_file():
            stored = json.loads(self.final.read_text())
            self._check(stored['context'], self.final)
            self.results = {trial_id(r): r for r in stored['trials']}
            self.runs = stored['provenance']['runs']
            return self
        if self.partial.is_file():
            lines = self.partial.read_text().splitlines()
            records = []
            for line in lines:
                try:
                    records.append(json.loads(line))
                except json.JSONDecodeError:
                    break           # a line cut by a kill: that trial runs again
            for record in records:
                if 'run' in record:
                    self._check(record['context'], self.partial)
                    self._check_code(record['run'], run)
                    self.runs.append(record['run'])
                else:
                    self.results[trial_id(record)] = record
            self.partial.write_text(''.join(json.dumps(r) + '\n' for r in records))
        self.partial.parent.mkdir(parents=True, exist_ok=True)
        self._append({'run': run, 'context': self.context})
        self.runs.append(run)
        return self

    def _check(self, stored, path):
        mismatch = {k: (stored.get(k), v) for k, v in self.context.items() if stored.get(k) != v}
        if mismatch:
            raise SystemExit(f'{path} holds results of another run ({", ".join(f"{k}: {a!r} here, {b!r} asked" for k, (a, b) in mismatch.items())}); '
                             f'use another --out, or --restart to discard them')

    def _check_code(self, stored_run, run):
        """Trials of a partly run cell are resumed only by the same code: a cell whose
        trials two versions of the planner ran would say neither's result."""
        stored, now_code = stored_run.get('code', {}), run.get('code', {})
        if (stored.get('commit'), stored.get('clean')) != (now_code.get('commit'), now_code.get('clean')):
            raise SystemExit(f'{self.partial} holds trials run by other code ({stored.get("version")}, this run: '
                             f'{now_code.get("version")}): resuming would mix two code versions in one cell; '
                             'use another --out, or --restart to discard them')

    def _append(self, record):
        with open(self.partial, 'a') as handle:
            handle.write(json.dumps(record) + '\n')

    def add(self, result):
        self.results[trial_id(result)] = result
        self._append(result)

    def finish(self, wanted, planner_config, configuration):
        """Write the cell file once every wanted trial is there."""
        if self.final.is_file() or any(key not in self.results for key in wanted):
            return False
        trials = [self.results[key] for key in wanted]
        document = {
            'cell': {'key': self.cell.key, 'table': self.cell.table, 'experiment': self.cell.experiment,
                     'variant': self.cell.variant.as_dict(), 'label': self.cell.variant.label},
            'context': self.context,
            'provenance': {'runs': self.runs, 'finished': now(),
                           'worker_seconds': round(sum(t['timing']['episode_s'] for t in trials), 1),
                           'reproduce_command': (f'python -m {MODULE} --split {self.context["split"]} '
                                                 f'--trials {self.context["trials"]} --cells {self.cell.key}'
                                                 + (f' --shapes {" ".join(self.context["shapes"])}'
                                                    if self.context['shapes'] != list(SPLITS[self.context['split']].shapes)
                                                    else '')
                                                 + ' --out DIR   (or --verify against this folder)')},
            'configuration': {'goal': {k: (v.name.lower() if hasattr(v, 'name') else v)
                                       for k, v in dataclasses.asdict(self.cell.variant.goal(
                                           closed_loop.EXPERIMENTS[self.cell.experiment])).items()},
                              'planner': plain_config(planner_config),
                              'world': plain_config(configuration.world),
                              'perception': configuration.perception.record()},
            'summary': closed_loop.summarise(trials),
            'trials': trials,
        }
        self.final.parent.mkdir(parents=True, exist_ok=True)
        self.final.write_text(dump_cell(document))
        self.partial.unlink(missing_ok=True)
        return True


def dump_cell(document):
    """A cell file's text: indented JSON, one line per trial (readable, and a rerun diffs by trial)."""
    head = {k: v for k, v in document.items() if k != 'trials'}
    text = json.dumps(head, indent=1)
    if 'trials' not in document:
        return text + '\n'
    trials = ',\n'.join('  ' + json.dumps(trial) for trial in document['trials'])
    return text[:-2] + ',\n "trials": [\n' + trials + '\n ]\n}\n'


# ------------------------------------------------------------------ running
def run_cells(out, cells, split, trials, shapes, processes, weights, argv, progress=True, run=None,
              configuration=None, backend=None):
    """Run every missing trial of `cells`; returns (cell keys completed, trials run, the run record).
    `run`: the run record, when taken before this call (see main's --restart); `configuration`:
    a RunConfiguration, whose planner's the cells' variants change (default: the shipped)."""
    configuration = configuration or RunConfiguration()
    run = run or run_record(MODULE, argv, processes, weights)
    context = {'split': split, 'seed': SPLITS[split].seed, 'trials': trials, 'shapes': list(shapes),
               'weights_sha256': run['weights_sha256']}
    stores, jobs, wanted = {}, [], {}
    for cell in cells:
        store = stores[cell.key] = CellStore(out, cell, context).open(run)
        goal = cell.variant.goal(closed_loop.EXPERIMENTS[cell.experiment])
        config = cell.variant.planner_config(configuration.planner)
        cell_trials = closed_loop.trials_for(cell.experiment, split, trials, shapes)
        wanted[cell.key] = ([(t.shape, t.index) for t in cell_trials], config)
        jobs += [(cell.key, t, goal, config) for t in cell_trials if (t.shape, t.index) not in store.results]
    total = sum(len(w) for w, _ in wanted.values())
    done = []
    for key, (ids, config) in wanted.items():       # complete cells whose trials were all stored
        if stores[key].finish(ids, config, configuration):
            done.append(key)
    bar = tqdm(total=total, initial=total - len(jobs), unit='trial', desc='evaluation', disable=not progress,
               dynamic_ncols=True)
    for key, result in closed_loop.run_jobs(jobs, processes, weights, configuration, backend):
        stores[key].add(result)
        ids, config = wanted[key]
        if stores[key].finish(ids, config, configuration):
            done.append(key)
            bar.write(f'cell {key}: {sum(r["success"] for r in stores[key].results.values())}/{len(ids)} successes')
        bar.update(1)
    bar.close()
    return done, len(jobs), run


def verify(out, cells, split, trials, shapes, processes, weights, argv, configuration=None, backend=None):
    """Rerun `cells` in a scratch folder; compare each trial with OUT's, field by field."""
    failures, outcomes = 0, []
    with tempfile.TemporaryDirectory() as scratch:
        run = run_record(MODULE, argv, processes, weights, backend.record() if backend else None)
        _, _, run = run_cells(scratch, cells, split, trials, shapes, processes, weights, argv, run=run,
                              configuration=configuration, backend=backend)
        for cell in cells:
            stored = json.loads((pathlib.Path(out) / 'cells' / f'{cell.key}.json').read_text())
            rerun = json.loads((pathlib.Path(scratch) / 'cells' / f'{cell.key}.json').read_text())
            pairs = list(zip(stored['trials'], rerun['trials']))
            same = sum(deterministic(a) == deterministic(b) for a, b in pairs)
            ok = same == len(pairs) == len(stored['trials']) and stored['summary'] == rerun['summary']
            failures += not ok
            # Trials are bit-identical on one CPU kind only: another one's floating-point
            # paths (torch's kernels, the physics) send the same trial down another path.
            # So a difference on another kind is explained, and a match says so plainly.
            stored_on = sorted({cpu_kind(r['machine']) for r in stored['provenance']['runs']})
            rerun_on = cpu_kind(run['machine'])
            machines = ''
            if stored_on != [rerun_on]:
                machines = (f' (stored on {"; ".join(stored_on)}, rerun on {rerun_on}'
                            + ('' if ok else ': trials are identical only on the same CPU kind') + ')')
            print(f'verify {cell.key}: {same}/{len(stored["trials"])} trials identical, summary '
                  f'{"identical" if stored["summary"] == rerun["summary"] else "DIFFERS"}{machines}')
            outcomes.append({'cell': cell.key, 'trials': len(stored['trials']), 'identical_trials': same,
                             'summary_identical': stored['summary'] == rerun['summary'],
                             'stored_by': [r['code']['commit'] for r in stored['provenance']['runs']],
                             'stored_on': stored_on})
    # Each verification is recorded beside the results it checked.
    log = pathlib.Path(out) / 'verifications.json'
    entries = json.loads(log.read_text()) if log.is_file() else []
    entries.append({'command': run['command'], 'started': run['started'], 'code': run['code'],
                    'machine': run['machine'], **({'backend': run['backend']} if 'backend' in run else {}),
                    'cells': outcomes})
    log.write_text(json.dumps(entries, indent=1) + '\n')
    return failures


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--out', required=True, help='results folder (created or resumed)')
    parser.add_argument('--split', choices=sorted(SPLITS), required=True,
                        help=f'dev: tune here; test: the novel shapes with seed {TEST_SEEDS.start}, report only')
    parser.add_argument('--trials', type=int, default=PAPER_TRIALS, help='trials per shape and cell (paper: 100)')
    parser.add_argument('--cells', nargs='+', default=None, choices=sorted(CELLS), metavar='CELL',
                        help=f'run only these cells (default: all): {", ".join(CELLS)}')
    parser.add_argument('--no-fig10', action='store_true', help='skip the FDE held-out evaluation (Fig. 10)')
    parser.add_argument('--heldout-sequences', type=int, default=fde_accuracy.HELDOUT_SEQUENCES,
                        help='sequences collected for Fig. 10')
    parser.add_argument('--shapes', nargs='+', default=None, help="a subset of the split's shapes")
    parser.add_argument('--quick', action='store_true',
                        help=f'{QUICK["trials"]} trial on {QUICK["shapes"]} shapes per cell, '
                             f'{QUICK["heldout_sequences"]} held-out sequences: checks the pipeline, not the method')
    parser.add_argument('--processes', type=int, default=None, help='workers (default: all cores)')
    add_backend_arguments(parser)
    parser.add_argument('--weights', default=None, help='directory with cap.pt, fde.pt, ppe.pt, fde_vcom.pt '
                                                        '(default: shipped)')
    parser.add_argument('--config', default=None, metavar='FILE',
                        help=closed_loop.CONFIG_HELP + ' in every cell')
    parser.add_argument('--restart', action='store_true', help='discard the results stored in --out first')
    parser.add_argument('--verify', action='store_true',
                        help='rerun --cells and compare with the stored results, trial by trial')
    args = parser.parse_args(argv)
    try:
        configuration = RunConfiguration.from_file(args.config)
    except ValueError as error:
        parser.error(f'--config: {error}')
    split = SPLITS[args.split]
    check_seed(split.name, split.seed)
    shapes = args.shapes or list(split.shapes)
    trials = args.trials
    heldout = args.heldout_sequences
    if args.quick:
        shapes, trials, heldout = shapes[:QUICK['shapes']], QUICK['trials'], QUICK['heldout_sequences']
    unknown = set(shapes) - set(split.shapes)
    if unknown:
        parser.error(f'--shapes: {sorted(unknown)} are not in the {split.name} split ({list(split.shapes)})')
    if trials < 1 or heldout < 1:
        parser.error('--trials and --heldout-sequences must be >= 1')
    cells = [CELLS[key] for key in (args.cells or CELLS)]
    if args.verify and not args.cells:
        parser.error('--verify needs --cells (rerunning everything is the same as a new run)')
    with backend_from_args(parser, args) as backend:
        return reproduce(args, argv, backend, cells, split, shapes, trials, heldout, configuration)


def reproduce(args, argv, backend, cells, split, shapes, trials, heldout, configuration):
    """main's run, once its arguments are checked: run (or --verify) the cells on `backend`."""
    processes = backend.workers
    out = pathlib.Path(args.out)
    if args.verify:
        return 1 if verify(out, cells, split.name, trials, shapes, processes, args.weights, argv,
                           configuration, backend) else 0
    # The provenance (code commit, clean tree) is taken before --restart deletes the
    # stored results: deleting committed result files would mark the tree dirty.
    run = run_record(MODULE, argv, processes, args.weights, backend.record())
    if args.restart:
        for folder in ('trials', 'cells'):
            for path in (out / folder).glob('*.json*'):
                path.unlink()
        # The run log and the reruns' checks describe the discarded results, and the
        # held-out set was collected by the code of that run (the collector refuses to
        # resume a dataset of another code version).
        for path in (out / 'runs.json', out / 'verifications.json'):
            path.unlink(missing_ok=True)
        shutil.rmtree(out / 'heldout_data', ignore_errors=True)
    started = time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    # Work files stay out of git: partial cells and the collected held-out data.
    (out / '.gitignore').write_text('trials/\nheldout_data/\n')
    print(f'[reproduce] {len(cells)} cells x {len(shapes)} shapes x {trials} trials on the {split.name} split '
          f'({split.description}), {processes} {backend.name} workers -> {out}')
    _, ran, run = run_cells(out, cells, split.name, trials, shapes, processes, args.weights, argv, run=run,
                            configuration=configuration, backend=backend)
    if not args.no_fig10 and not args.cells:
        fde_accuracy.run(out, heldout, processes, args.weights, argv, record=run, backend=backend)
    runs_file = out / 'runs.json'
    runs = json.loads(runs_file.read_text()) if runs_file.is_file() else []
    runs.append({'command': run['command'], 'started': run['started'], 'code': run['code'],
                 'machine': run['machine'], 'backend': backend.record(), 'trials_run': ran,
                 'fig10': not args.no_fig10 and not args.cells,
                 'elapsed_s': round(time.monotonic() - started, 1)})
    runs_file.write_text(json.dumps(runs, indent=1) + '\n')
    written = report.write_report(out)
    elapsed = time.monotonic() - started
    print(f'[reproduce] report: {written}')
    print(f'[reproduce] total time {elapsed / 60:.1f} min ({elapsed:.0f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
