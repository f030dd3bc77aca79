"""The robustness suite: Table I's protocol (N = 50, the proposed model, the paper's
success rule) under one-factor shifts of the world or of the sensing, each at a few
levels including the training value, on the same trials at every level.

    python -m push_learning.evaluation.robustness --split test --trials 100 --out runs/robustness
    python -m push_learning.evaluation.robustness --factors table_friction image_noise --trials 20 --out DIR
    python -m push_learning.evaluation.robustness --compare runs/robustness runs/robustness_dr --out runs/compare
    (the comparison: push_learning.evaluation.robustness_comparison)

Each (factor, level) is one result file OUT/levels/<factor>=<level>.json, written when
its trials are done (a rerun skips those there, so an interrupted run resumes); at the
end OUT/robustness.md has a table of every level and OUT/<factor>.png a plot of success
and stage-2 pushes against the level. Physics factors change the simulated world the
weights never saw (push_sim's WorldConfig; perception keeps the training object height);
sensing factors change what perception receives or believes
(push_learning.evaluation.shifts). Each factor's levels include its training value
(`training`), which repeats the unshifted evaluation.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import pathlib
import statistics
import sys
import time

import numpy as np
from tqdm import tqdm

from push_common.dataclass_parameters import plain_config
from push_learning.evaluation import closed_loop, failures
from push_learning.evaluation.outline_calibration import calibrated_outline_offset
from push_learning.evaluation.provenance import run_record, weights_hashes
from push_learning.evaluation.shifts import SensingShift, shifted_trial
from push_learning.evaluation.trials import ALL_SHIPPED, SPLITS, check_seed, split_with_shape_set
from push_learning.evaluation.variants import Variant, parse_overrides
from push_learning.parallel import add_backend_arguments, backend_from_args
from push_learning.run_configuration import PerceptionSettings, RunConfiguration
from push_planner.models.bundle import default_weights_dir
from push_planner.models.checkpoint import load_checkpoint
from push_sim.world import WorldConfig

MODULE = 'push_learning.evaluation.robustness'
EXPERIMENT = 'full'     # Table I


@dataclasses.dataclass(frozen=True)
class Factor:
    """One shift: where it acts (`world`: a WorldConfig field; `sensing`: a SensingShift
    field), its levels, and the training value among them."""

    name: str
    label: str
    acts_on: str            # 'world' or 'sensing'
    field: str
    levels: tuple
    training: float
    relative: bool = False  # world levels are multiples of the training value
    # The collector's Randomisation field that draws this factor (None: not randomised).
    randomised_as: str | None = None

    def trained_on(self, level, ranges) -> bool:
        """Whether `level` lies within the ranges a randomised dataset drew this factor
        from (`ranges`: its Randomisation record; None: one world, the training value)."""
        if not ranges or self.randomised_as is None:
            return level == self.training
        low, high = ranges[self.randomised_as]
        # A *_scale range multiplies the world's value: an absolute level is first made a multiple.
        value = level / self.training if self.randomised_as.endswith('_scale') and not self.relative else level
        return low - 1e-9 <= value <= high + 1e-9

    def configure(self, level, base=None):
        """(RunConfiguration, SensingShift) of one level, shifted from `base` (a
        RunConfiguration; default: the shipped one). Relative world levels multiply the
        training world's value, not the base's."""
        base = base or RunConfiguration()
        world, shift = base.world, SensingShift()
        if self.acts_on == 'world':
            value = level * getattr(WorldConfig(), self.field) if self.relative else level
            world = dataclasses.replace(world, **{self.field: value})
            world.validate()
        else:
            shift = dataclasses.replace(shift, **{self.field: level})
        # Perception keeps assuming the training object's height, as on a robot that was
        # not told the object changed.
        perception = dataclasses.replace(base.perception, plane_height=WorldConfig().object_thickness)
        return dataclasses.replace(base, world=world, perception=perception), shift


FACTORS = {f.name: f for f in (
    Factor('table_friction', 'table friction (x training 0.5)', 'world', 'table_friction',
           (0.5, 0.75, 1.0, 1.5, 2.0), 1.0, relative=True, randomised_as='table_friction_scale'),
    Factor('object_mass', 'object mass and inertia (x training 0.1 kg)', 'world', 'object_mass',
           (0.5, 1.0, 2.0, 4.0), 1.0, relative=True, randomised_as='mass_scale'),
    Factor('push_speed', 'pusher speed [m/s]', 'world', 'push_speed', (0.025, 0.05, 0.1, 0.2), 0.05,
           randomised_as='push_speed_scale'),
    Factor('object_height', 'object height [m] (perception assumes 0.02)', 'world', 'object_thickness',
           (0.01, 0.02, 0.03, 0.04), 0.02),
    Factor('camera_offset', 'camera model off its pose along x [mm]', 'sensing', 'camera_offset_mm',
           (0.0, 2.0, 5.0, 10.0), 0.0),
    Factor('camera_yaw', 'camera model turned about the vertical [deg]', 'sensing', 'camera_yaw_deg',
           (0.0, 0.2, 0.5, 1.0), 0.0),
    Factor('focal_error', 'focal length error of the camera model', 'sensing', 'focal_error',
           (0.0, 0.005, 0.01, 0.02), 0.0),
    Factor('image_noise', 'Gaussian image noise [0..255]', 'sensing', 'noise_std', (0.0, 5.0, 10.0, 20.0), 0.0,
           randomised_as='noise_std'),
    Factor('image_blur', 'Gaussian image blur [px]', 'sensing', 'blur_sigma_px', (0.0, 0.5, 1.0, 2.0), 0.0,
           randomised_as='blur_sigma_px'),
    Factor('mask_change', 'object region dilated (+) or eroded (-) [px]', 'sensing', 'mask_change_px',
           (-2, -1, 0, 1, 2), 0, randomised_as='mask_change_px'),
    Factor('pcom_spread', 'PCOM offset from VCOM (x as training drew it; kept 6 mm inside)', 'sensing',
           'pcom_scale', (1.0, 1.25, 1.5, 2.0), 1.0),
)}


def level_key(factor, level) -> str:
    return f'{factor.name}={level:g}'


INTERACTIONS = (1, 2, 4, 8)     # PPE's error is reported after these many pushes


def _run_tracking_pcom(job):
    """closed_loop's job, and PPE's PCOM error [mm] after each push of the episode."""
    _, trial, goal, config = job
    worker = closed_loop._worker
    environment = worker['environment']
    errors = []

    def on_step(_record):
        errors.append(1e3 * float(np.linalg.norm(np.subtract(environment.estimated_pcom(),
                                                             environment.true_pcom()))))
    result = closed_loop.run_trial(worker['world'], environment, closed_loop._planner_for(config), trial, goal,
                                   on_step=on_step)
    return {**result, 'pcom_error_mm': [round(e, 3) for e in errors]}


def summarise_level(results) -> dict:
    """Success rate, stage-2 pushes of successful trials, stage-1 pushes, and PPE's
    median PCOM error after 1, 2, 4 and 8 pushes (over the trials that made that many)."""
    successes = [r for r in results if r['success']]
    pcom = {}
    for k in INTERACTIONS:
        after = [r['pcom_error_mm'][k - 1] for r in results if len(r['pcom_error_mm']) >= k]
        pcom[str(k)] = statistics.median(after) if after else None
    return {'trials': len(results), 'success_rate': len(successes) / len(results),
            'stage2_median': statistics.median(r['stage2_steps'] for r in successes) if successes else None,
            'stage1_mean': statistics.fmean(r['stage1_steps'] for r in results),
            'pcom_error_median_mm': pcom}


def with_calibrated_outline(configuration, shift):
    """(configuration with perception's outline offset measured under `shift`,
    OutlineCalibration): what a robot would calibrate on a known object before its
    trials (push_learning.evaluation.outline_calibration)."""
    segmentation = configuration.perception.segmentation
    calibration = calibrated_outline_offset(configuration.world, shift, segmentation)
    perception = dataclasses.replace(configuration.perception, segmentation=dataclasses.replace(
        segmentation, outline_offset_px=calibration.offset_px))
    return dataclasses.replace(configuration, perception=perception), calibration


def run_level(out, factor, level, trials, goal, planner_config, weights, backend, run, progress=True,
              base=None, shape_set=None, calibrate_outline=False):
    """Run (or read back) one level's trials, in `base` (a RunConfiguration; default:
    the shipped) shifted to the level, on the objects of `shape_set` (a ShapeSet;
    default: the shipped ones), perception's outline offset first calibrated under the
    level's shift when `calibrate_outline`; returns its result document."""
    path = pathlib.Path(out) / 'levels' / f'{level_key(factor, level)}.json'
    if path.is_file():
        return json.loads(path.read_text())
    configuration, shift = factor.configure(level, base)
    calibration = None
    if calibrate_outline:
        configuration, calibration = with_calibrated_outline(configuration, shift)
    shapes = shape_set or ALL_SHIPPED
    jobs = [(None, shifted_trial(trial, shift, shapes.polygon(trial.shape)), goal, planner_config)
            for trial in trials]
    started = time.monotonic()
    results = list(tqdm(backend.imap(_run_tracking_pcom, jobs, closed_loop._init, (weights, configuration, shift)),
                        total=len(jobs), desc=level_key(factor, level), disable=not progress, dynamic_ncols=True))
    document = {'factor': factor.name, 'label': factor.label, 'level': level, 'training': level == factor.training,
                'weights_randomisation': weights_randomisation(weights),
                'provenance': {**run, 'seconds': round(time.monotonic() - started, 1)},
                'configuration': {**configuration.record(), 'shift': dataclasses.asdict(shift),
                                  'planner': plain_config(planner_config),
                                  **({'shape_set': shape_set.record()} if shape_set is not None else {}),
                                  **({'outline_calibration': calibration.record()} if calibration else {})},
                'summary': summarise_level(results), 'trials': results}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=1) + '\n')
    return document


@functools.lru_cache(maxsize=None)      # once per weights folder, not once per level
def weights_randomisation(weights):
    """The randomisation ranges of the dataset the weights' models were trained on (each
    checkpoint records its dataset's; some models may keep the paper-faithful ones), or
    None: all of them trained in the paper's one world."""
    folder = pathlib.Path(weights) if weights else default_weights_dir()
    for name in ('ppe', 'fde', 'cap'):
        ranges = load_checkpoint(folder / f'{name}.pt')['dataset_info'].get('randomisation')
        if ranges:
            return ranges
    return None


def by_factor(documents) -> dict:
    """{factor name: its level documents, in the given order}."""
    grouped = {}
    for document in documents:
        grouped.setdefault(document['factor'], []).append(document)
    return grouped


def report(out, documents, split, trials_per_shape):
    """OUT/robustness.md (a table of every level) and OUT/<factor>.png."""
    out = pathlib.Path(out)
    lines = ['# Robustness: Table I (N = 50, proposed) under one-factor shifts', '',
             f'{split} split, {trials_per_shape} trials per shape, the same trials at every level. '
             '`*`: the training value.', '',
             '| factor | level | success | stage-2 pushes (median, successes) | stage-1 pushes (mean) | '
             'PPE PCOM error after 1, 2, 4, 8 pushes (median mm) |',
             '| --- | --- | --- | --- | --- | --- |']
    for name, levels in by_factor(documents).items():
        for document in levels:
            summary = document['summary']
            median = '-' if summary['stage2_median'] is None else f"{summary['stage2_median']:g}"
            pcom = ', '.join('-' if v is None else f'{v:.1f}' for v in summary['pcom_error_median_mm'].values())
            lines.append(f"| {document['label']} | {document['level']:g}{'*' if document['training'] else ''} | "
                         f"{summary['success_rate']:.2f} | {median} | {summary['stage1_mean']:.1f} | {pcom} |")
        plot_factor(out / f'{name}.png', levels)
    why = failures.table_lines([(f"{d['label']}: {d['level']:g}{'*' if d['training'] else ''}", d['trials'])
                                for d in documents])
    if why:
        lines += ['', '## Why trials failed', '', *why, '', *failures.legend_lines()]
    (out / 'robustness.md').write_text('\n'.join(lines) + '\n')
    return out / 'robustness.md'


def report_from_levels(out):
    """`report` of the level files already in OUT, with the split and the trials per
    shape they were run with (their provenance's command line)."""
    documents = levels_in_order(out)
    argv = documents[0]['provenance']['argv']
    split = argv[argv.index('--split') + 1] if '--split' in argv else 'dev'
    shapes = {trial['shape'] for trial in documents[0]['trials']}
    return report(out, documents, split, documents[0]['summary']['trials'] // len(shapes))


def plot_factor(path, levels):
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    x = [d['level'] for d in levels]
    figure, success_axes = plt.subplots(figsize=(5.5, 3.6))
    success_axes.plot(x, [d['summary']['success_rate'] for d in levels], 'o-', color='tab:blue')
    success_axes.set_ylim(0, 1.02)
    success_axes.set_ylabel('success rate', color='tab:blue')
    success_axes.set_xlabel(levels[0]['label'])
    pushes_axes = success_axes.twinx()
    pushes_axes.plot(x, [d['summary']['stage2_median'] or float('nan') for d in levels], 's--', color='tab:orange')
    pushes_axes.set_ylabel('stage-2 pushes (median)', color='tab:orange')
    for d in levels:
        if d['training']:
            success_axes.axvline(d['level'], color='grey', linewidth=0.8, linestyle=':')
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


BEGIN, END = '<!-- robustness:begin -->', '<!-- robustness:end -->'
WEAK = 0.9      # a level below this success rate is named in the README


def other_weights_lines(documents, hashes, subject='these levels') -> list:
    """A warning when levels ran with weights files other than `hashes` ({file: SHA-256},
    the weights the text speaks of): a model replaced since, whose figures these are."""
    stale = {}
    for document in documents:
        for name, digest in document['provenance']['weights_sha256'].items():
            if name in hashes and digest != hashes[name]:
                stale.setdefault(name, set()).add(digest)
    if not stale:
        return []
    return ['', f'**Measured with other weights:** {subject} ran with '
            + ', '.join(f'`{name}` {" / ".join(sorted(d[:16] + "…" for d in digests))}'
                        for name, digests in sorted(stale.items()))
            + ', not today\'s ' + ', '.join(f'`{name}` {hashes[name][:16]}…' for name in sorted(stale))
            + '; the suite has not been rerun since that model was replaced.']


def current_weights_hashes(document) -> dict:
    """{file: SHA-256} of the weights a level's run names as they are today: its --weights
    folder (as given, from the checkout's root), or the shipped weights."""
    argv = document['provenance']['argv']
    return weights_hashes(argv[argv.index('--weights') + 1] if '--weights' in argv else None)


def readme_lines(documents, current_hashes=None) -> list:
    """The README's block: success per level of each factor, and the levels below WEAK;
    with `current_hashes` (the weights the block speaks of), a warning where the levels ran
    with other files."""
    first = documents[0]
    trials = first['summary']['trials']
    shapes = sorted({t['shape'] for t in first['trials']})
    weights = ('weights ' + first['provenance']['weights_dir'] if '--weights' in first['provenance']['argv']
               else 'the shipped weights')
    commits = ' and '.join(dict.fromkeys(d['provenance']['code']['commit'][:7] for d in documents))
    lines = [f"Measured by `{first['provenance']['command']}` at {commits} (each level's file names its own): "
             f"Table I (N = 50, proposed), {trials} trials per level ({len(shapes)} shapes: "
             f"{trials // len(shapes)} per shape; the paper runs 100), {weights}. `*`: the training value.", '',
             '| factor | success at each level | stage-2 pushes (median) |', '| --- | --- | --- |']
    weak = []
    for levels in by_factor(documents).values():
        cells = [f"{d['level']:g}{'*' if d['training'] else ''}: {d['summary']['success_rate']:.2f}" for d in levels]
        pushes = [f"{d['summary']['stage2_median']:g}" if d['summary']['stage2_median'] is not None else '-'
                  for d in levels]
        lines.append(f"| {levels[0]['label']} | {', '.join(cells)} | {', '.join(pushes)} |")
        weak += [f"- {d['label']} at {d['level']:g} ({d['summary']['success_rate']:.2f}): "
                 f"{failures.describe(d['trials'])}" for d in levels if d['summary']['success_rate'] < WEAK]
    if weak:
        lines += ['', f'Below {WEAK} with these weights, with how their trials failed (`python -m '
                      'push_learning.evaluation.failures FILE`, the level\'s file; the shapes failing most last):',
                  '', *weak]
    else:
        lines += ['', f'Below {WEAK} with these weights: none.']
    return lines + (other_weights_lines(documents, current_hashes) if current_hashes else [])


def publish(folder, readme, check=False):
    from push_learning.evaluation.publish import publish_block
    documents = levels_in_order(folder)
    block = '\n'.join([BEGIN, f'<!-- generated by `python -m {MODULE} --publish ...` from docs/results/robustness; '
                              'do not edit -->', '', *readme_lines(documents, current_weights_hashes(documents[0])), '',
                        END])
    return publish_block(readme, block, BEGIN, END, 'robustness results', check)


def level_order(factor_name, level):
    """Sort key of a (factor, level): factor by factor in FACTORS' order, then by level."""
    names = list(FACTORS)
    return (names.index(factor_name) if factor_name in FACTORS else len(names), level)


def levels_in_order(folder) -> list:
    """A results folder's level documents, factor by factor in FACTORS' order."""
    return sorted(read_levels(folder).values(), key=lambda d: level_order(d['factor'], d['level']))


def read_levels(folder) -> dict:
    """{(factor, level): result document} of a robustness results folder."""
    documents = [json.loads(path.read_text()) for path in sorted((pathlib.Path(folder) / 'levels').glob('*.json'))]
    if not documents:
        raise ValueError(f'{folder}: no level results (levels/*.json)')
    return {(d['factor'], d['level']): d for d in documents}


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--factors', nargs='+', choices=sorted(FACTORS), default=list(FACTORS))
    parser.add_argument('--split', choices=sorted(SPLITS), default='dev',
                        help='dev: look here while developing; test: report (docs/evaluation.md)')
    parser.add_argument('--trials', type=int, default=20, help='trials per shape (paper: 100)')
    parser.add_argument('--levels', nargs='+', type=float, default=None,
                        help="only these levels of each factor (each must be one of the factor's levels)")
    parser.add_argument('--shape-set', default=None, metavar='SET',
                        help="the objects: a shipped set (train, novel, dev) or a JSON file of polygons "
                             "(push_sim.shape_sets; dev split only; default: the split's)")
    parser.add_argument('--shapes', nargs='+', default=None, help="a subset of the split's shapes")
    parser.add_argument('--weights', default=None, help='default: shipped')
    parser.add_argument('--processes', type=int, default=None, help='workers (default: all cores)')
    parser.add_argument('--config', default=None, metavar='FILE', help=closed_loop.CONFIG_HELP)
    parser.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                        help='PlannerConfig overrides (after --config)')
    parser.add_argument('--calibrate-outline', action='store_true',
                        help="before each level's trials, measure perception's outline offset on a known square "
                             'imaged under the level\'s shift and run with it (an extension; '
                             'push_perception.outline_calibration)')
    add_backend_arguments(parser)
    parser.add_argument('--out', required=True, help='results folder (created or resumed)')
    parser.add_argument('--compare', nargs=2, metavar=('REFERENCE', 'OTHER'), default=None,
                        help='run nothing: compare two results folders level by level into OUT/comparison.md')
    parser.add_argument('--unshifted', nargs=2, metavar=('REFERENCE_CELL', 'OTHER_CELL'), default=None,
                        help="with --compare: the two weights' reproduce cell files of Table I (N = 50) on the "
                             'unshifted test split, for what randomisation costs there')
    parser.add_argument('--publish', action='store_true',
                        help="run nothing: write the README's robustness block from OUT's results (with "
                             '--compare: the comparison block)')
    parser.add_argument('--check', action='store_true', help='with --publish: exit 1 if the README is out of date')
    parser.add_argument('--report', action='store_true',
                        help="run nothing: rewrite OUT/robustness.md and OUT/<factor>.png from OUT's level files")
    args = parser.parse_args(argv)
    if args.unshifted and not args.compare:
        parser.error('--unshifted goes with --compare')
    if args.report:
        try:
            print(f'report: {report_from_levels(args.out)}')
        except ValueError as error:
            parser.error(f'--report: {error}')
        return 0
    if args.publish and not args.compare:
        from push_learning.evaluation.publish import find_repo
        return publish(args.out, find_repo() / 'README.md', args.check)
    if args.compare:
        from push_learning.evaluation import robustness_comparison
        try:
            if args.publish:
                return robustness_comparison.publish(*args.compare, args.unshifted, args.check)
            print(f'comparison: {robustness_comparison.compare(*args.compare, args.out, args.unshifted)}')
        except ValueError as error:
            parser.error(f'--compare: {error}')
        return 0
    try:
        split = split_with_shape_set(args.split, args.shape_set)
    except ValueError as error:
        parser.error(f'--shape-set: {error}')
    check_seed(split.name, split.seed)
    unknown = set(args.shapes or []) - set(split.shapes)
    if unknown:
        parser.error(f'--shapes: {sorted(unknown)} are not in the {split.name} split ({list(split.shapes)})')
    if args.trials < 1:
        parser.error('--trials must be >= 1')
    try:
        base = RunConfiguration.from_file(args.config)
        planner_config = dataclasses.replace(Variant().planner_config(base.planner), **parse_overrides(args.set))
        planner_config.validate()
    except (ValueError, TypeError) as error:
        parser.error(f'--config/--set: {error}')
    for name in args.factors:
        unknown_levels = set(args.levels or []) - set(FACTORS[name].levels)
        if unknown_levels:
            parser.error(f'--levels: {sorted(unknown_levels)} are not levels of {name} ({list(FACTORS[name].levels)})')
    trials = closed_loop.trials_for(EXPERIMENT, split.name, args.trials, args.shapes, shape_set=args.shape_set)
    shape_set = split.shape_set if args.shape_set else None
    goal = Variant().goal(closed_loop.EXPERIMENTS[EXPERIMENT])
    documents = []
    with backend_from_args(parser, args) as backend:
        run = run_record(MODULE, argv, backend.workers, args.weights, backend.record())
        for name in args.factors:
            factor = FACTORS[name]
            for level in factor.levels if args.levels is None else [v for v in factor.levels if v in args.levels]:
                document = run_level(args.out, factor, level, trials, goal, planner_config, args.weights, backend, run,
                                     base=base, shape_set=shape_set, calibrate_outline=args.calibrate_outline)
                summary = document['summary']
                calibration = document['configuration'].get('outline_calibration')
                print(f"{level_key(factor, level)}: success {summary['success_rate']:.2f}, stage-2 median "
                      f"{summary['stage2_median']}"
                      + (f", outline offset {calibration['offset_px']:+d} px" if calibration else ''), flush=True)
                documents.append(document)
    print(f'report: {report(args.out, documents, split.name, args.trials)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
