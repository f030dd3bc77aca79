"""The before-and-after tables of docs/results/experiments/status_array_cost.md and
ppe_beside_tracker.md are typed prose: each of their numbers is checked here against
the probe's result file the section names."""
import json
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DOCS = ['status_array_cost.md', 'ppe_beside_tracker.md']
SECTION = '## Before and after, in turns'


def section(doc):
    text = (REPO / 'docs/results/experiments' / doc).read_text()
    start = text.index(SECTION)
    end = text.find('\n## ', start + len(SECTION))
    return text[start:end if end > 0 else None]


def table_rows(text):
    rows = [[cell.strip() for cell in line.strip('|').split('|')]
            for line in text.splitlines() if line.startswith('|')]
    return rows[0], rows[2:]


@pytest.mark.parametrize('doc', DOCS)
def test_the_before_and_after_table_is_the_probe_result_it_names(doc):
    text = section(doc)
    named = re.findall(r'--out\s+(docs/results/experiments/\S+\.json)', text)
    assert len(named) == 1, 'the section names the result file of its probe command'
    result = json.loads((REPO / named[0]).read_text())
    runs = {(run['label'], run['round']): run for run in result['runs']}
    header, rows = table_rows(text)
    assert header[:2] == ['code', 'round']
    assert len(rows) == len(runs)
    for row in rows:
        run = runs[(row[0], int(row[1]))]
        cpu = run['cpu_ms_per_push']
        expected = [run['latency_ms']['p50'], run['latency_ms']['p90'], cpu['sim'], cpu['perception'], cpu['ppe'],
                    cpu['planner'], sum(cpu.values())]
        assert [float(cell) for cell in row[2:]] == [round(value, 1) for value in expected], row


def test_the_summary_sentence_is_the_means_of_the_rounds():
    text = section('status_array_cost.md')
    result = json.loads((REPO / re.search(r'--out\s+(\S+\.json)', text).group(1)).read_text())
    by_label = {}
    for run in result['runs']:
        by_label.setdefault(run['label'], []).append(run)

    def mean(label, value, rounded=True):
        runs = by_label[label]
        exact = sum(value(run) for run in runs) / len(runs)
        return round(exact, 1) if rounded else exact

    before, after = result['runs'][0]['label'], result['runs'][1]['label']
    total = lambda run: sum(run['cpu_ms_per_push'].values())                    # noqa: E731
    planner = lambda run: run['cpu_ms_per_push']['planner']                     # noqa: E731
    p50 = lambda run: run['latency_ms']['p50']                                  # noqa: E731
    said = re.sub(r'\s+', ' ', text)
    assert f'({mean(before, total)} to {mean(after, total)} ms, means of the rounds;' in said
    assert f'the planner {mean(before, planner)} to {mean(after, planner)})' in said
    assert f'a p50 {round(mean(before, p50, False) - mean(after, p50, False), 1)} ms lower' in said
    assert f'({mean(before, p50)} to {mean(after, p50)} ms)' in said


def test_the_ppe_beside_tracker_means_are_the_rounds():
    text = section('ppe_beside_tracker.md')
    result = json.loads((REPO / re.search(r'--out\s+(\S+\.json)', text).group(1)).read_text())
    means = {}
    for label in ('84daa08', '09481ff'):
        runs = [run for run in result['runs'] if run['label'] == label]
        means[label] = {q: round(sum(run['latency_ms'][q] for run in runs) / len(runs), 1) for q in ('p50', 'p90')}
    said = re.sub(r'\s+', ' ', text)
    assert (f"p50 {means['09481ff']['p50']} against {means['84daa08']['p50']} ms, "
            f"p90 {means['09481ff']['p90']} against {means['84daa08']['p90']} ms") in said
