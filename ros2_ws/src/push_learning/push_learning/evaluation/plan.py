"""The evaluation's plan: its cells (one experiment x one planning variant), in order.

* Table I / Fig. 7: experiment `full`, the proposed model at N = 3, 10, 50, ..., 500;
* Tables II and III / Figs. 8 and 9: `rotate` and `translate`, the proposed model and
  test models 1-3 at N = 50;
* baselines on `full`: uniform pushes around the perceived contour + FDE at N = 50, 200,
  1000 (Push-Net-style sampling), and stage 1 alone continued to the end;
* extension rows: the proposed model with CAP's component means added to N = 50; and
  with 3.5 cm stage-2 pushes and sub-goal steps instead of the paper's 2.5 cm (a change
  of the paper's protocol, so never in its tables); and with PPE's PCOM refined by FDE
  from the pushes so far (full pose, rotation, translation), and with it a quicker stage 1
  (hand-over at 6 cm, pushes lengthened while the object goes straight); and the planner
  near the table edge (stage 2's aim moved in, stage 1's pushes short there);
* ablations of issue 10's planner changes on the same trials: CAP's samples as drawn
  (not moved along their lines to the contact), and 2 cm greedy pushes in stage 1.
"""
from __future__ import annotations

import dataclasses

from push_learning.evaluation.variants import Variant
from push_planner.planner import Configuration, Proposal, Stage2

TABLE1_SAMPLES = (3, 10, 50, 100, 200, 300, 400, 500)     # paper Table I's columns
PAPER_TRIALS = 100                                          # per shape and cell (paper §IV)
UNIFORM_SAMPLES = (50, 200, 1000)
# m: the extension's stage-2 push and sub-goal step, chosen on the dev split in translation
# (docs/diagnosis/stage2_push_length: 2.5 cm 0.927, 3.5 cm 0.981, 4.5 cm 0.949).
LONG_STAGE2_PUSH = 0.035
# Fewer greedy pushes (issue 10's goal of < 6 a trial, an extension: the paper does not
# count stage 1): with the refined PCOM, stage 1 hands over 6 cm from the target and
# lengthens its pushes while the object turns < 5 deg. Chosen on the dev split
# (docs/diagnosis/stage1_refined_dev: 694 of 700 with 5.78 greedy pushes a trial, against
# 692 with 8.36 for the shipped planner).
QUICK_STAGE1 = Variant(refined_pcom=True, stage1_handover=0.06, stage1_straight_turn_deg=5.0)
# The planner near the table edge (variants.EDGE_AWARE), at Table I's N it was chosen at.
EDGE_AWARE_SAMPLES = (50, 10, 3)


@dataclasses.dataclass(frozen=True)
class Cell:
    table: str          # 'table1', 'table2', 'table3', 'baselines', 'extensions'
    experiment: str     # closed_loop.EXPERIMENTS
    variant: Variant

    @property
    def key(self):
        return f'{self.experiment}-{self.variant.key}'


def all_cells():
    """Every cell of the evaluation, in the order they run (the paper's tables first)."""
    cells = [Cell('table1', 'full', Variant(num_samples=n)) for n in TABLE1_SAMPLES]
    for table, experiment in (('table2', 'rotate'), ('table3', 'translate')):
        cells += [Cell(table, experiment, Variant(configuration=c)) for c in Configuration]
    cells += [Cell('baselines', 'full', Variant(num_samples=n, proposal=Proposal.UNIFORM)) for n in UNIFORM_SAMPLES]
    cells.append(Cell('baselines', 'full', Variant(stage2=Stage2.GREEDY)))
    cells.append(Cell('extensions', 'full', Variant(component_means=True)))
    cells.append(Cell('extensions', 'translate', Variant(stage2_push_length=LONG_STAGE2_PUSH)))
    cells += [Cell('extensions', experiment, Variant(refined_pcom=True)) for experiment in ('full', 'rotate', 'translate')]
    # (also at the few-sample N of Table I, where stage 2, doing more of the work, has the least to choose from)
    cells += [Cell('extensions', 'full', dataclasses.replace(QUICK_STAGE1, num_samples=n)) for n in (50, 10, 3)]
    # (the edge only matters where stage 1 runs and targets lie anywhere: the full task)
    cells += [Cell('extensions', 'full', Variant(num_samples=n, edge_aware=True)) for n in EDGE_AWARE_SAMPLES]
    cells += [Cell('ablations', 'full', Variant(snapped_candidates=False)),
              Cell('ablations', 'full', Variant(long_stage1=False)),
              Cell('ablations', 'translate', Variant(snapped_candidates=False))]
    return cells


CELLS = {cell.key: cell for cell in all_cells()}
