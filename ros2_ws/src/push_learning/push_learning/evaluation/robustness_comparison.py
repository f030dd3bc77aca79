"""Two weights under the robustness suite, on the same trials: for example the
paper-faithful weights against weights trained on domain-randomised data.

    python -m push_learning.evaluation.robustness --compare REFERENCE OTHER --out DIR \
        [--unshifted REFERENCE_CELL OTHER_CELL] [--publish]

Level by level: success, stage-2 pushes, and PPE's PCOM error after 1, 2, 4 and 8
pushes of each; which levels lie within the ranges the other weights were trained on
(their checkpoints record the dataset's randomisation), and whether success is at
least GOAL at each of them. `--unshifted` adds Table I (N = 50) on the unshifted test
split from two reproduce cell files, for what the randomisation costs there (at most
MAX_COST). `--publish` writes the README's comparison block instead of DIR/comparison.md.
"""
from __future__ import annotations

import json
import pathlib

from push_learning.evaluation.report import pooled, wilson_interval
from push_learning.evaluation import robustness
from push_learning.evaluation.robustness import FACTORS, level_key, level_order, read_levels

GOAL = 0.95         # success at every level within the ranges trained on (issue 15)
MAX_COST = 0.01     # what the randomisation may cost on the unshifted test split
BEGIN, END = '<!-- robustness-comparison:begin -->', '<!-- robustness-comparison:end -->'


def paired_levels(reference, other):
    """(reference levels, other levels, the keys both ran); ValueError if none, or if a
    level ran different trials in the two."""
    runs = read_levels(reference), read_levels(other)
    common = [key for key in runs[0] if key in runs[1]]
    if not common:
        raise ValueError(f'{reference} and {other} have no level in common')
    for key in common:
        if [(t['shape'], t['trial']) for t in runs[0][key]['trials']] != \
                [(t['shape'], t['trial']) for t in runs[1][key]['trials']]:
            raise ValueError(f'{level_key(FACTORS[key[0]], key[1])}: the two runs ran different trials')
    common.sort(key=lambda key: level_order(*key))
    return runs[0], runs[1], common


def _median(document):
    value = document['summary']['stage2_median']
    return '-' if value is None else f'{value:g}'


def _pcom(document):
    return ', '.join('-' if v is None else f'{v:.1f}' for v in document['summary']['pcom_error_median_mm'].values())


def level_table(reference, other, names):
    """The level-by-level table and the levels within the other weights' training ranges
    whose success is below GOAL."""
    first, second, common = paired_levels(reference, other)
    lines = [f'| factor | level | {names[0]} | {names[1]} | difference (trials) | stage-2 pushes (medians) | '
             f'PPE PCOM error after 1, 2, 4, 8 pushes (median mm): {names[0]} / {names[1]} |',
             '| --- | --- | --- | --- | --- | --- | --- |']
    within, below = 0, []
    for key in common:
        a, b = first[key], second[key]
        factor = FACTORS[key[0]]
        trained = factor.trained_on(key[1], b.get('weights_randomisation'))
        rates = a['summary']['success_rate'], b['summary']['success_rate']
        # In successes: two rates that round alike can differ by a trial.
        gained = sum(t['success'] for t in b['trials']) - sum(t['success'] for t in a['trials'])
        mark = ('*' if a['training'] else '') + ('†' if trained else '')
        lines.append(f"| {a['label']} | {key[1]:g}{mark} | {rates[0]:.2f} | {rates[1]:.2f} | "
                     f"{gained:+d} | {_median(a)} / {_median(b)} | {_pcom(a)} / {_pcom(b)} |")
        if trained:
            within += 1
            if rates[1] < GOAL:
                below.append(f"{a['label']} at {key[1]:g} ({rates[1]:.2f})")
    return lines, within, below


def unshifted_lines(reference_cell, other_cell, names):
    """Table I (N = 50) of both weights on the same unshifted trials, and the cost."""
    cells = [json.loads(pathlib.Path(path).read_text()) for path in (reference_cell, other_cell)]
    if [(t['shape'], t['trial']) for t in cells[0]['trials']] != [(t['shape'], t['trial']) for t in cells[1]['trials']]:
        raise ValueError(f'{reference_cell} and {other_cell} ran different trials')
    if cells[0]['cell']['key'] != cells[1]['cell']['key']:
        raise ValueError(f"{reference_cell} is {cells[0]['cell']['key']}, {other_cell} is {cells[1]['cell']['key']}")
    shapes = list(dict.fromkeys(t['shape'] for t in cells[0]['trials']))
    lines = [f"On the unshifted test split, the same {len(cells[0]['trials'])} trials "
             f"({cells[0]['cell']['label']}) with each weights' reproduce cell:", '',
             f"| weights | {' | '.join(shapes)} | pooled (95 % Wilson) |", '| --- |' + ' --- |' * (len(shapes) + 1)]
    rates = []
    for name, cell in zip(names, cells):
        successes, count = pooled(cell['trials'])
        low, high = wilson_interval(successes, count)
        rates.append(successes / count)
        by_shape = [cell['summary'][shape]['success_rate'] for shape in shapes]
        lines.append(f"| {name} | {' | '.join(f'{r:.2f}' for r in by_shape)} | "
                     f'{successes / count:.3f} ({low:.2f}–{high:.2f}) |')
    cost = rates[0] - rates[1]
    verdict = 'within' if cost <= MAX_COST + 1e-12 else 'over'
    lines += ['', f"Unshifted test split ({cells[0]['cell']['label']}, {len(cells[0]['trials'])} trials, "
                  f'{len(cells[0]["trials"]) // len(shapes)} per shape): the randomisation costs {cost:+.3f} '
                  f'({verdict} the {MAX_COST} allowed).']
    return lines


def run_names(reference, other):
    """What to call the two runs: their weights folders' names, else their own."""
    weights = [pathlib.Path(next(iter(read_levels(folder).values()))['provenance']['weights_dir']).name
               for folder in (reference, other)]
    return weights if weights[0] != weights[1] else [str(reference), str(other)]


def comparison_lines(reference, other, unshifted=None):
    names = run_names(reference, other)
    first = next(iter(read_levels(reference).values()))
    second = next(iter(read_levels(other).values()))
    table, within, below = level_table(reference, other, names)
    trials = first['summary']['trials']
    lines = [f"Table I (N = 50, proposed) on the same {trials} trials at each level, by "
             f"`{first['provenance']['command']}` ({names[0]}: {first['provenance']['weights_dir']}) and "
             f"`{second['provenance']['command']}` ({names[1]}: {second['provenance']['weights_dir']}). "
             "`*`: the paper's training value; `†`: within the ranges the second weights were trained on.", '',
             *table, '',
             f'Within the trained ranges, {within - len(below)} of {within} levels reach {GOAL} with '
             f'{names[1]}' + (': below it, ' + '; '.join(below) if below else '') + '.']
    for order, name, folder in (('first', names[0], reference), ('second', names[1], other)):
        documents = list(read_levels(folder).values())
        lines += robustness.other_weights_lines(documents, robustness.current_weights_hashes(documents[0]),
                                                f"the {order} run's levels ({name})")
    if unshifted:
        lines += ['', *unshifted_lines(*unshifted, names)]
    return lines


def compare(reference, other, out, unshifted=None):
    """OUT/comparison.md."""
    names = run_names(reference, other)
    path = pathlib.Path(out) / 'comparison.md'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('\n'.join([f'# Robustness: {names[1]} against {names[0]}', '',
                               *comparison_lines(reference, other, unshifted)]) + '\n')
    return path


def publish(reference, other, unshifted=None, check=False, readme=None):
    """The README's comparison block (default: the checkout's README.md)."""
    from push_learning.evaluation.publish import find_repo, publish_block
    block = '\n'.join([BEGIN, '<!-- generated by `python -m push_learning.evaluation.robustness --compare ... '
                              '--publish`; do not edit -->', '', *comparison_lines(reference, other, unshifted), '',
                       END])
    return publish_block(readme or find_repo() / 'README.md', block, BEGIN, END, 'robustness comparison', check)
