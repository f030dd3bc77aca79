"""Typed prose numbers of the ONNX Runtime, segmentation-join, tracker-window and refined-PCOM notes
(README.md, docs/evaluation.md), each checked against the result files they name."""
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = (REPO / 'README.md').read_text()
EVALUATION = ' '.join((REPO / 'docs/evaluation.md').read_text().split())    # prose reflowed


def trials(path):
    return {(t['shape'], t['trial']): t['success'] for t in json.loads((REPO / path).read_text())['trials']}


def successes(path):
    return sum(trials(path).values())


def rate(path):
    return f'{successes(path) / len(trials(path)):.2f}'


def won_lost(first, second):
    a, b = trials(first), trials(second)
    assert a.keys() == b.keys()
    return sum(b[k] and not a[k] for k in a), sum(a[k] and not b[k] for k in a)


ORT_DEV, ORT_TEST = 'docs/diagnosis/onnxruntime_dev', 'docs/results/onnxruntime'


ORT_PAIRS = [
    (f'{ORT_DEV}/torch/full-proposed-n50.json', f'{ORT_DEV}/onnxruntime/full-proposed-n50.json',
     'full task {a} -> {b} of 700 ({w} won, {l} lost)'),
    (f'{ORT_DEV}/torch/rotate-proposed-n50.json', f'{ORT_DEV}/onnxruntime/rotate-proposed-n50.json',
     'rotation {a} -> {b} ({w} / {l})'),
    (f'{ORT_DEV}/torch/translate-proposed-n50.json', f'{ORT_DEV}/onnxruntime/translate-proposed-n50.json',
     'translation {a} -> {b} ({w} / {l})'),
    ('docs/results/cells/full-proposed-n50.json', f'{ORT_TEST}/cells/full-proposed-n50.json',
     'Table I N = 50 {a} -> {b} ({w} / {l})'),
    ('docs/results/cells/rotate-proposed-n50.json', f'{ORT_TEST}/cells/rotate-proposed-n50.json',
     'rotation {a} -> {b} ({w} / {l})'),
    ('docs/results/cells/translate-proposed-n50.json', f'{ORT_TEST}/cells/translate-proposed-n50.json',
     'translation {a} -> {b} ({w} / {l})'),
]


JOIN_DEV, JOIN_TEST = 'docs/diagnosis/segmentation_join', 'docs/results/segmentation_join'
M2 = 'levels/mask_change=-2.json'


def test_join_dev_choice_numbers_are_the_level_files():
    plain, join8 = f'{JOIN_DEV}/plain/{M2}', f'{JOIN_DEV}/join8/{M2}'
    assert (f'at -2 px {rate(plain)} without, {rate(f"{JOIN_DEV}/join2/{M2}")} with 2 px'
            in EVALUATION)
    assert f'{rate(f"{JOIN_DEV}/join5/{M2}")} with 5 px, {rate(join8)} with 8 px' in EVALUATION
    assert won_lost(plain, join8) == (11, 0) and '(11 trials won, none lost;' in EVALUATION
    assert successes(f'{JOIN_DEV}/dev_shapes_plain/{M2}') == successes(f'{JOIN_DEV}/dev_shapes_join8/{M2}') == 124


@pytest.mark.parametrize('weights, readme_words', [
    ('randomised', 'from {a} to {b} (randomised weights, calibrated)'),
    ('shipped', 'from {a} to {b} (shipped)'),
])
def test_join_test_split_numbers_are_the_level_files(weights, readme_words):
    before = f'docs/results/contour_calibration/{weights}_calibrated/{M2}'
    after = f'{JOIN_TEST}/{weights}_calibrated/{M2}'
    won, lost = won_lost(before, after)
    assert readme_words.format(a=rate(before), b=rate(after)) in ' '.join(README.split())
    assert f'{weights} weights {rate(before)} -> {rate(after)} ({won}' in EVALUATION
    assert (f'{won} won, {lost} lost' if weights == 'randomised' else f'({won} / {lost})') in EVALUATION


def test_tracker_window_numbers_are_the_level_files():
    def at(level, window):
        return rate(f'docs/diagnosis/tracker_window_dev/{window}/levels/mask_change={level}.json')
    assert (f'-2 px {at(-2, "window90")} -> {at(-2, "window60")}, the unshifted level '
            f'{at(0, "window90")} -> {at(0, "window60")}') in ' '.join(README.split())


REFINED_DEV, REFINED = 'docs/diagnosis/pcom_refinement_dev/cells', '-proposed-n50-refined-pcom.json'
PPE_DEV = 'docs/diagnosis/onnxruntime_dev/torch'


REFINED_PAIRS = [
    (f'{PPE_DEV}/full-proposed-n50.json', f'{REFINED_DEV}/full{REFINED}', 'full pose {a} -> {b} of 700 ({w} won, {l} lost)'),
    (f'{PPE_DEV}/rotate-proposed-n50.json', f'{REFINED_DEV}/rotate{REFINED}', 'rotation {a} -> {b} ({w} / {l})'),
    (f'{PPE_DEV}/translate-proposed-n50.json', f'{REFINED_DEV}/translate{REFINED}', 'translation {a} -> {b} ({w} / {l})'),
    ('docs/results/cells/full-proposed-n50.json', f'docs/results/cells/full{REFINED}',
     'full pose {a} -> {b} of 700 ({w} won, {l} lost)'),
    ('docs/results/cells/rotate-proposed-n50.json', f'docs/results/cells/rotate{REFINED}',
     'rotation {a} -> {b} ({w} / {l}'),
    ('docs/results/cells/translate-proposed-n50.json', f'docs/results/cells/translate{REFINED}',
     'translation {a} -> {b} ({w} / {l}'),
]
QUICK_FEW_SAMPLE_PAIRS = [
    (f'docs/results/cells/full-proposed-n{n}.json',
     f'docs/results/cells/full-proposed-n{n}-refined-pcom-handover60mm-straight5deg.json', words)
    for n, words in ((10, 'N = 10 {b} of 700 against {a} ({w} won, {l} lost)'),
                     (3, 'N = 3 {b} against {a} ({w} won, {l} lost;'))]


@pytest.mark.parametrize('first, second, words', ORT_PAIRS + REFINED_PAIRS + QUICK_FEW_SAMPLE_PAIRS)
def test_paired_closed_loop_numbers_are_the_cells(first, second, words):
    """ONNX Runtime against torch, the refined PCOM and the quicker stage 1 against PPE alone:
    successes {a} -> {b} and trials won / lost, as the prose types them."""
    won, lost = won_lost(first, second)
    assert words.format(a=successes(first), b=successes(second), w=won, l=lost) in EVALUATION


def test_refined_pcom_stage1_pushes_are_the_cells():
    def stage1(path):
        rows = json.loads((REPO / path).read_text())['trials']
        return f"{sum(t['stage1_steps'] for t in rows) / len(rows):.2f}"
    dev = f'{stage1(f"{PPE_DEV}/full-proposed-n50.json")} -> {stage1(f"{REFINED_DEV}/full{REFINED}")} greedy pushes'
    test = (f'{stage1("docs/results/cells/full-proposed-n50.json")} -> '
            f'{stage1(f"docs/results/cells/full{REFINED}")} greedy pushes')
    assert dev in EVALUATION and test in EVALUATION


def test_pcom_averaged_score_numbers_are_the_cells():
    paper = f'{PPE_DEV}/translate-proposed-n50.json'
    runs = 'docs/diagnosis/score_pcom_radius_dev'
    r6, r12 = (f'{runs}/radius_{r}/cells/translate-proposed-n50.json' for r in ('0.006', '0.012'))
    words = (f'{successes(paper)} of 700 with the paper\'s score, {successes(r6)} with a 6 mm circle '
             f'({won_lost(paper, r6)[0]} won, {won_lost(paper, r6)[1]} lost), {successes(r12)} with 12 mm '
             f'({won_lost(paper, r12)[0]} / {won_lost(paper, r12)[1]})')
    assert words in EVALUATION


QUICK = 'full-proposed-n50-refined-pcom-handover60mm-straight5deg.json'


def test_quick_stage1_numbers_are_the_cells():
    def rows(path):
        return json.loads((REPO / path).read_text())['trials']

    def mean(path, field):
        values = rows(path)
        return f"{sum(t[field] for t in values) / len(values):.2f}"

    def total(path):
        values = rows(path)
        return f"{sum(t['stage1_steps'] + t['stage2_steps'] for t in values) / len(values):.2f}"
    proposed, quick = 'docs/results/cells/full-proposed-n50.json', f'docs/results/cells/{QUICK}'
    won, lost = won_lost(proposed, quick)
    assert (f'{successes(quick)} of 700 against the proposed row\'s {successes(proposed)} ({won} won, {lost} lost) '
            f'with {mean(quick, "stage1_steps")} greedy pushes a trial against {mean(proposed, "stage1_steps")}'
            in EVALUATION)
    assert f'stage-2 pushes {mean(proposed, "stage2_steps")} -> {mean(quick, "stage2_steps")} a trial' in EVALUATION
    dev_ppe, dev_quick = f'{PPE_DEV}/full-proposed-n50.json', f'docs/diagnosis/stage1_refined_dev/cells/{QUICK}'
    assert (f'only from {total(proposed)} to {total(quick)} (dev: {total(dev_ppe)} -> {total(dev_quick)})'
            in EVALUATION)
    explore = 'docs/diagnosis/stage1_refined_dev/explore'
    for name, words in (('s1_stage1_switch_distance', 'a 6 cm hand-over {s} of 700 with {p} greedy pushes'),
                        ('c_sw8', '8 cm {s} with {p}'), ('s1_stage1_max_travel', 'greedy pushes {s} with {p}'),
                        ('c_sw6_st5', '{s} with {p} (lengthened while straight)'),
                        ('c_sw6_t6', '{s} with {p} (6 cm pushes)')):
        cell = f'{explore}/{name}/full-proposed-n50.json'
        assert words.format(s=successes(cell), p=mean(cell, 'stage1_steps')) in EVALUATION, name



OUTLINE_DEV, OUTLINE_TEST = 'docs/diagnosis/outline_calibration_dev', 'docs/results/outline_calibration'
MASK_LEVELS = {-2: '-2 px', -1: '-1 px', 0: '0', 1: '+1 px', 2: '+2 px'}


def outline_row(level, first_pair, second_pair):
    """A row of the outline-calibration tables: each pair's rate without and with the
    calibration, the -2 px level with its trials won and lost."""
    cells = []
    for index, (without, with_) in enumerate((first_pair, second_pair)):
        a, b = (f'{folder}/levels/mask_change={level}.json' for folder in (without, with_))
        note = ''
        if level == -2:
            won, lost = won_lost(a, b)
            note = f' ({won} won, {lost} lost)' if index == 0 else f' ({won} / {lost})'
        elif level == 0 and trials(a) == trials(b) and 'dev_shapes' in a:
            note = ' (the same trials: offset 0)'
        cells += [rate(a), rate(b) + note]
    return f'| {MASK_LEVELS[level]} | ' + ' | '.join(cells) + ' |'


@pytest.mark.parametrize('level', sorted(MASK_LEVELS))
def test_outline_calibration_tables_are_the_level_files(level):
    text = (REPO / 'docs/evaluation.md').read_text()
    dev = [(f'{OUTLINE_DEV}/{s}_randomised', f'{OUTLINE_DEV}/{s}_randomised_calibrated') for s in ('thin_parts', 'dev_shapes')]
    test = [(f'{OUTLINE_TEST}/{w}', f'{OUTLINE_TEST}/{w}_calibrated') for w in ('randomised', 'shipped')]
    assert outline_row(level, *dev) in text
    assert outline_row(level, *test) in text
    for folder in (*dev[0], *dev[1], *test[0], *test[1]):
        calibration = json.loads((REPO / f'{folder}/levels/mask_change={level}.json').read_text())[
            'configuration'].get('outline_calibration')
        assert (calibration['offset_px'] == -level) if folder.endswith('_calibrated') else calibration is None


def test_outline_calibration_blur_and_suite_numbers_are_the_level_files():
    blur = [f'{OUTLINE_TEST}/{w}/levels/image_blur=2.json' for w in ('randomised', 'randomised_calibrated')]
    won, lost = won_lost(*blur)
    assert f'{rate(blur[0])} -> {rate(blur[1])} ({won} won, {lost} lost;' in EVALUATION
    assert f'blur 2 px ({rate(blur[0])} → {rate(blur[1])}:' in ' '.join(README.split())
    suite = REPO / OUTLINE_TEST / 'randomised_calibrated' / 'levels'
    from push_learning.evaluation.robustness import FACTORS
    ranges = json.loads(next(suite.glob('*.json')).read_text())['weights_randomisation']
    trained = [json.loads(p.read_text()) for p in suite.glob('*.json')]
    trained = [d for d in trained if FACTORS[d['factor']].trained_on(d['level'], ranges)]
    reaching = sum(d['summary']['success_rate'] >= 0.95 for d in trained)
    assert f'{reaching} of the {len(trained)} trained-range levels reach 0.95' in EVALUATION
    assert f'0.95 at {reaching} of the {len(trained)} trained-range levels' in ' '.join(README.split())


def test_outline_calibration_thin_part_blur_numbers_are_the_level_files_and_the_probe():
    folders = [f'{OUTLINE_DEV}/thin_parts_randomised{c}/levels' for c in ('', '_calibrated')]
    one, two = ([f'{f}/image_blur={level}.json' for f in folders] for level in (1, 2))
    assert f'blur 1 px {rate(one[0])} both ways' in EVALUATION and rate(one[0]) == rate(one[1])
    won, lost = won_lost(*two)
    assert won == 0
    assert f"blur 2 px {rate(two[0])} -> {rate(two[1])} with the square's -1 px ({lost} trial lost of " \
           f'{len(trials(two[0]))})' in EVALUATION
    offsets = [json.loads((REPO / f).read_text())['configuration']['outline_calibration']['offset_px']
               for f in (one[1], two[1])]
    assert offsets == [0, -1]
    probe = (REPO / OUTLINE_DEV / 'calibration_objects.txt').read_text().splitlines()
    rows = {line[:14].strip(): line[14:].split() for line in probe[2:]}
    assert rows['blur 2 px'] == ['-1', '(0.89)', '+0', '(0.80)', '+0', '(0.80)']
    for level, offset in (('-2', '+2'), ('-1', '+1'), ('+1', '-1'), ('+2', '-2')):
        assert rows[f'mask {level} px'][::2] == [offset] * 3, level


CONSTANTS_DEV = REPO / 'docs/diagnosis/constants_dev'


def test_constants_dev_tables_are_the_cells_and_the_prose_their_counts():
    """docs/diagnosis/constants_dev/README.md's tables are `paired`'s output on its cells,
    and docs/evaluation.md's sentence about them quotes those cells."""
    from push_learning.evaluation import failures, paired
    text = (CONSTANTS_DEV / 'README.md').read_text()
    blocks = [block for block in text.split('\n\n') if block.startswith('| run |')]
    assert len(blocks) == 3
    labels = {'default': 'base', 'stop orientation 0.75°': 'stop_orientation_0.75deg',
              'stop orientation 3°': 'stop_orientation_3deg', 'stop position 2.5 mm': 'stop_position_2.5mm',
              'stop position 10 mm': 'stop_position_10mm', 'start clearance 2 mm': 'start_clearance_2mm',
              'start clearance 4 mm': 'start_clearance_4mm', 'stage-1 edge margin 1 cm': 'stage1_edge_margin_1cm',
              'stage-1 edge margin 4 cm': 'stage1_edge_margin_4cm', 'candidate gap 3.5 mm': 'candidate_gap_3.5mm',
              'candidate gap 5 mm': 'candidate_gap_5mm', 'score translation scale 2.5 cm': 'score_scale_2.5cm',
              'score translation scale 10 cm': 'score_scale_10cm'}
    for block, cell in zip(blocks, ('full', 'rotate', 'translate')):
        rows = [line.split(' | ')[0].lstrip('| ') for line in block.splitlines()[2:]]
        cells = [(label, failures.read_trials(CONSTANTS_DEV / labels[label] / 'cells' / f'{cell}-proposed-n50.json')[1])
                 for label in rows]
        assert block.strip() == '\n'.join(paired.table_lines(cells)), cell

    def count(folder, cell):
        return successes(f'docs/diagnosis/constants_dev/{folder}/cells/{cell}-proposed-n50.json')
    assert (f"(2 mm: {count('start_clearance_2mm', 'translate')} of 700, 3 mm: {count('base', 'translate')}, "
            f"4 mm: {count('start_clearance_4mm', 'translate')})") in EVALUATION
    assert count('base', 'full') - count('stage1_edge_margin_4cm', 'full') == 12
    assert f"(1 and 2 cm: {count('base', 'full')})" in EVALUATION
    assert count('stage1_edge_margin_1cm', 'full') == count('base', 'full')
    assert (f"({count('base', 'translate')} and {count('candidate_gap_3.5mm', 'translate')} of 700; "
            f"5 mm: {count('candidate_gap_5mm', 'translate')})") in EVALUATION
    assert (f"(translation {count('base', 'translate')} and {count('score_scale_2.5cm', 'translate')}; "
            f"10 cm: {count('score_scale_10cm', 'translate')})") in EVALUATION
    stops = [f'stop_{kind}' for kind in ('orientation_0.75deg', 'orientation_3deg', 'position_2.5mm', 'position_10mm')]
    for cell in ('full', 'rotate', 'translate'):
        for folder in stops:
            if (CONSTANTS_DEV / folder / 'cells' / f'{cell}-proposed-n50.json').exists():
                assert abs(count(folder, cell) - count('base', cell)) <= 3, (folder, cell)


STAGE1_DEV = REPO / 'docs/diagnosis/stage1_refined_dev'


def test_stage1_few_sample_tables_are_the_cells():
    """stage1_refined_dev/README.md's N = 3 and N = 10 tables are `paired`'s output on its
    cells, and docs/evaluation.md quotes them."""
    from push_learning.evaluation import failures, paired
    text = (STAGE1_DEV / 'README.md').read_text()
    folders = {'proposed (PPE alone)': 'table1_dev/proposed',
               'refined, 6 cm greedy pushes lengthened while straight': 'explore/s1_travel6_straight5',
               'refined, hand-over at 6 cm, lengthened while straight (QUICK_STAGE1)': 'table1_dev/c_sw6_st5'}
    for n in (3, 10):
        block = text.split(f'(full-proposed-n{n}):\n\n')[1].split('\n\n')[0]
        cells = [(label, failures.read_trials(STAGE1_DEV / folder / 'cells' / f'full-proposed-n{n}.json')[1])
                 for label, folder in folders.items()]
        assert block.strip() == '\n'.join(paired.table_lines(cells)), n
    count = {(folder, n): successes(f'docs/diagnosis/stage1_refined_dev/{folder}/cells/full-proposed-n{n}.json')
             for folder in folders.values() for n in (3, 10)}
    assert (f"N = 3 {count['table1_dev/c_sw6_st5', 3]} of 700 against {count['table1_dev/proposed', 3]}"
            in EVALUATION)
    assert f"N = 10 {count['table1_dev/c_sw6_st5', 10]} against {count['table1_dev/proposed', 10]}" in EVALUATION


def test_stop_margin_numbers_are_the_level_files():
    """The orientation stop margin's dev choice and its test-split suite (docs/evaluation.md, README)."""
    dev, test = 'docs/diagnosis/stop_margin_under_erosion_dev', 'docs/results/outline_calibration'
    default, margin = f'{dev}/dev_shapes_default/{M2}', f'{dev}/dev_shapes_margin3deg/{M2}'
    won, lost = won_lost(default, margin)
    assert f'dev shapes -2 px {successes(default)} -> {successes(margin)} of 140 ({won} won, {lost} lost)' in EVALUATION
    for shapes in ('dev_shapes', 'thin_parts'):
        for level in ('mask_change=0', 'image_blur=2', *(['mask_change=-2'] if shapes == 'thin_parts' else [])):
            assert trials(f'{dev}/{shapes}_default/levels/{level}.json') == trials(
                f'{dev}/{shapes}_margin3deg/levels/{level}.json'), (shapes, level)
    without, with_ = f'{test}/randomised_calibrated/levels', f'{test}/randomised_calibrated_margin3deg/levels'
    pairs = {path.name: won_lost(REPO / without / path.name, path) for path in (REPO / with_).glob('*.json')}
    assert len(pairs) == 26 and sum(lost for _, lost in pairs.values()) == 0
    assert f'{sum(won for won, _ in pairs.values())} trials won and none lost' in EVALUATION
    m2, blur = 'mask_change=-2.json', 'image_blur=2.json'
    assert (f'-2 px {rate(f"{without}/{m2}")} -> {rate(f"{with_}/{m2}")} ({pairs[m2][0]} won, 0 lost), blur 2 px '
            f'{rate(f"{without}/{blur}")} -> {rate(f"{with_}/{blur}")} ({pairs[blur][0]} / 0)') in EVALUATION
    reaching = sum(successes(f'{with_}/{name}') / len(trials(f'{with_}/{name}')) >= 0.95 for name in pairs)
    assert f'{reaching} of the 26 reach 0.95' in EVALUATION
    assert (f'-2 px {rate(f"{without}/{m2}")} → {rate(f"{with_}/{m2}")}, blur 2 px {rate(f"{without}/{blur}")} → '
            f'{rate(f"{with_}/{blur}")}, no trial lost at any of the 26 trained-range\nlevels, {reaching} of which') in README


def test_stop_margin_reason_and_decision_repeats_are_the_files():
    """Two typed claims of docs/evaluation.md: the near-miss stops the margin was chosen for
    (the dev default -2 px level), and the decision-time repeats (docs/results/decision_time_runs)."""
    level = json.loads((REPO / f'docs/diagnosis/stop_margin_under_erosion_dev/dev_shapes_default/{M2}').read_text())
    stopped = sorted(t['orientation_error_deg'] for t in level['trials'] if t['planner_success'] and not t['success'])
    near = [angle for angle in stopped if angle < 90]
    assert len(stopped) == 5 and len(near) == 3
    assert f'three of those five by {near[0]:.1f}-{near[-1]:.1f} deg' in EVALUATION
    runs = [json.loads(path.read_text()) for path in (REPO / 'docs/results/decision_time_runs').glob('*.json')]
    medians = {run['provenance']['started']: run['results']['50']['median_ms'] for run in runs}
    evening = [ms for started, ms in medians.items() if started >= '2026-12-24T17']
    earlier = sorted(ms for started, ms in medians.items() if started < '2026-12-24T17')
    assert len(evening) == 20 and len(earlier) == 2
    assert (f'{min(evening):.2f}-{max(evening):.2f} ms in those twenty, '
            f'{sum(ms <= 2.0 for ms in medians.values())} of the {len(medians)} runs within 2 ms') in EVALUATION
    assert f'{earlier[0]:.2f} and {earlier[1]:.2f} ms' in EVALUATION
