"""The edge-aware extension (Variant.edge_aware, plan's cells, the report's section): its
planner settings, names, and the rows the report writes from cells of it."""
from __future__ import annotations

import dataclasses
import json
import pathlib

from push_learning.evaluation import plan, report
from push_learning.evaluation.variants import EDGE_AWARE, Variant
from push_planner.planner import PlannerConfig

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_the_variant_sets_both_edge_options_and_nothing_else():
    base = PlannerConfig()
    config = Variant(edge_aware=True).planner_config(base)
    assert {name: getattr(config, name) for name in EDGE_AWARE} == EDGE_AWARE
    assert dataclasses.replace(config, **{name: getattr(base, name) for name in EDGE_AWARE}) == \
        Variant().planner_config(base)
    # Off in the paper's planner, which every other cell runs.
    assert base.stage2_edge_clearance is None and base.stage1_short_push_band is None


def test_its_cells_are_named_and_labelled_as_an_extension_of_the_full_task():
    variant = Variant(num_samples=10, edge_aware=True)
    assert variant.key == 'proposed-n10-edge'
    assert 'table edge' in variant.label and variant.as_dict()['edge_aware'] is True
    assert 'edge_aware' not in Variant().as_dict()          # stored cells of other variants unchanged
    edge_cells = [cell for cell in plan.all_cells() if cell.variant.edge_aware]
    assert [(c.table, c.experiment, c.variant.num_samples) for c in edge_cells] == \
        [('extensions', 'full', n) for n in plan.EDGE_AWARE_SAMPLES]
    assert set(report.EDGE_AWARE_KEYS) == {f'full-proposed-n{n}{suffix}' for n in plan.EDGE_AWARE_SAMPLES
                                           for suffix in ('', '-edge')}


def test_the_report_section_appears_only_with_edge_cells_and_rows_them_beside_the_proposed():
    """From the dev cells of docs/diagnosis/edge_aim_dev (N = 10: 690 and 693 of 700)."""
    def load(path):
        return json.loads((REPO / path).read_text())
    proposed = load('docs/diagnosis/stage1_refined_dev/table1_dev/proposed/cells/full-proposed-n10.json')
    edge = load('docs/diagnosis/edge_aim_dev/edge_few/cells/full-proposed-n10-edge.json')
    assert report.edge_aware_section({'full-proposed-n10': proposed}) == []
    lines = report.edge_aware_section({'full-proposed-n10': proposed, 'full-proposed-n10-edge': edge})
    assert lines[0] == '## Extension: the planner near the table edge'
    label = Variant(num_samples=10, edge_aware=True).label
    assert edge['cell']['label'] == label
    rows = [line for line in lines if line.startswith(f'| {label}')]
    assert len(rows) == 2                       # the comparison row and the by-object row
    assert '| 700 | 0.99 |' in rows[0] and '**0.99**' in rows[1]
    assert any(line.startswith('| proposed, N = 10 | full | 700 | 0.99 |') for line in lines)
