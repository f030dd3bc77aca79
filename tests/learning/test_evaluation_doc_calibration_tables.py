"""docs/evaluation.md's contour-calibration tables are typed prose: each number in them
is checked here against the result files the section names."""
import json
import re
import statistics
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DEV = REPO / 'docs/diagnosis/contour_calibration_dev'
TEST = REPO / 'docs/results/contour_calibration'
SECTION = '### A segmentation that is too loose'


def section_tables():
    """{header row: [row cells, ...]} of the Markdown tables in the section."""
    text = (REPO / 'docs/evaluation.md').read_text()
    start = text.index(SECTION)
    end = text.find('\n### ', start + len(SECTION))
    tables, header = {}, None
    for line in text[start:end if end > 0 else None].splitlines():
        if not line.startswith('|'):
            header = None
            continue
        cells = [cell.strip() for cell in line.strip('|').split('|')]
        if header is None:
            header = ' | '.join(cells)
            tables[header] = []
        elif not set(cells[0]) <= set('- '):
            tables[header].append(cells)
    return tables


def level_of(label):
    """'-2 px' -> -2.0, '0' -> 0.0"""
    return float(label.replace(' px', ''))


def level_file(folder, level):
    return json.loads((folder / 'levels' / f'mask_change={level:g}.json').read_text())


def first_number(cell):
    return float(re.match(r'[+-]?\d+(\.\d+)?', cell).group(0))


def final_offsets(document):
    """Median and quartiles (mm) of the offsets the trials' last pushes were planned with."""
    finals = [trial['contour_offset_mm'][-1] for trial in document['trials'] if trial.get('contour_offset_mm')]
    low, median, high = statistics.quantiles(finals, n=4)
    return median, low, high


def table(starting):
    matches = [rows for header, rows in section_tables().items() if header.startswith(starting)]
    assert len(matches) == 1, f'one table whose header starts {starting!r} in the section'
    return matches[0]


@pytest.mark.parametrize('starting, folders', [
    ('mask | shipped | calibrated both ways | calibrated inward only', [
        DEV / 'shipped_plain', DEV / 'shipped_calibrated_both_ways', DEV / 'shipped_calibrated',
        DEV / 'randomised_plain', DEV / 'randomised_calibrated_both_ways', DEV / 'randomised_calibrated']),
    ('mask | shipped | calibrated | randomised | calibrated', [
        TEST / 'shipped', TEST / 'shipped_calibrated', TEST / 'randomised', TEST / 'randomised_calibrated']),
])
def test_success_rates_are_those_of_the_level_files(starting, folders):
    rows = table(starting)
    assert [level_of(row[0]) for row in rows] == [-2, -1, 0, 1, 2]
    for row in rows:
        for cell, folder in zip(row[1:], folders):
            measured = level_file(folder, level_of(row[0]))['summary']['success_rate']
            assert first_number(cell) == round(measured, 2), (row[0], folder.name, cell, measured)


def test_offsets_learnt_on_the_dev_split_are_those_of_its_trials():
    rows = table('mask | true offset | calibrated offset')
    assert len(rows) == 5
    for row in rows:
        document = level_file(DEV / 'shipped_calibrated_both_ways', level_of(row[0]))
        typed = [float(v) for v in re.findall(r'[+-]\d+\.\d+', row[2])]
        assert typed == [round(v, 2) for v in final_offsets(document)], row


def test_offsets_learnt_on_the_test_split_are_those_of_its_trials():
    rows = [row for row in table('mask | shipped | calibrated | randomised | calibrated') if 'mm' in row[5]]
    assert len(rows) == 2     # the dilated levels; the others never move the contour
    for row in rows:
        document = level_file(TEST / 'shipped_calibrated', level_of(row[0]))
        typed = [float(v) for v in re.findall(r'[+-]\d+\.\d+', row[5])]
        assert typed == [round(v, 2) for v in final_offsets(document)], row


def test_the_readme_paragraph_quotes_the_test_split_files():
    readme = (REPO / 'README.md').read_text()
    paragraph = readme[readme.index('**A loose segmentation, calibrated by touch**'):]
    paragraph = ' '.join(paragraph[:paragraph.index('\n\n')].split())
    rate = {(name, level): round(level_file(TEST / name, level)['summary']['success_rate'], 2)
            for name in ('shipped', 'shipped_calibrated', 'randomised', 'randomised_calibrated')
            for level in (0, 1, 2)}
    quoted = (f"+2 px {rate['shipped', 2]:.2f} → {rate['shipped_calibrated', 2]:.2f} (shipped weights) and "
              f"{rate['randomised', 2]:.2f} → {rate['randomised_calibrated', 2]:.2f} (randomised), "
              f"+1 px {rate['shipped', 1]:.2f} → {rate['shipped_calibrated', 1]:.2f} and "
              f"{rate['randomised', 1]:.2f} → {rate['randomised_calibrated', 1]:.2f}, "
              f"the unshifted level {rate['shipped', 0]:.2f} → {rate['shipped_calibrated', 0]:.2f} and "
              f"{rate['randomised', 0]:.2f} → {rate['randomised_calibrated', 0]:.2f}")
    assert quoted in paragraph
    median = final_offsets(level_file(TEST / 'shipped_calibrated', 2))[0]
    assert f'a median of {median:.1f} mm' in paragraph
