"""The evaluation's method side: a way of planning, run on the same trials as every other.

A Variant is the paper's test-model configuration and sample count N, plus the
switches of the baselines and extensions (where stage 2's candidates come from, what
plans in stage 2, whether CAP's component means join the N samples). Its `key` names
its rows and result files.
"""
from __future__ import annotations

import dataclasses
import json
import math

from push_planner.episode import Goal, Mode
from push_planner.planner import Configuration, PlannerConfig, Proposal, Stage2


# The planner near the table edge (Variant.edge_aware): stage 2 aims at the target moved
# in (by at most 3 cm) until a turning object keeps its PCOM 2 cm inside the table and its
# outline on it, and stage 1 keeps to short pushes while the outline is within 2 cm of the
# edge. Chosen on the dev split (docs/diagnosis/edge_aim_dev).
EDGE_AWARE = dict(stage2_edge_clearance=0.02, stage2_edge_max_shift=0.03, stage1_short_push_band=0.02)


@dataclasses.dataclass(frozen=True)
class Variant:
    configuration: Configuration = Configuration.PROPOSED
    num_samples: int = 50
    proposal: Proposal = Proposal.CAP
    stage2: Stage2 = Stage2.CAP_FDE
    component_means: bool = False
    # Issue 10's planner changes, each switchable for the ablation rows: CAP's samples
    # moved along their lines to a fixed gap before contact (PlannerConfig.candidate_gap),
    # and long greedy pushes in stage 1 (PlannerConfig.stage1_max_travel).
    snapped_candidates: bool = True
    long_stage1: bool = True
    # An extension of the paper's protocol, never in its tables' rows: stage 2's pushes and
    # the sub-goal's translation step both this long (m); None keeps the paper's 2.5 cm.
    stage2_push_length: float | None = None
    # An extension of the method: PPE's PCOM refined by FDE from the pushes so far
    # (PlannerConfig.refine_pcom); the paper's protocol unchanged.
    refined_pcom: bool = False
    # Extensions of stage 1 (which the paper does not count): hand over to stage 2 this
    # close to the target (m; PlannerConfig.stage1_switch_distance), and lengthen greedy
    # pushes while the object turns less than this (deg; stage1_straight_turn_deg). None
    # keeps the shipped planner's.
    stage1_handover: float | None = None
    stage1_straight_turn_deg: float | None = None
    # An extension of the planner near the table edge (plan.EDGE_AWARE: stage 2's aim moved
    # in from the edge, stage 1's pushes short there); the paper's protocol unchanged.
    edge_aware: bool = False

    @property
    def key(self):
        """e.g. 'proposed-n50', 'known_pcom-n50', 'uniform-fde-n1000', 'stage1-only', 'proposed-n50-means'."""
        if self.stage2 == Stage2.GREEDY:
            return 'stage1-only'
        if self.proposal == Proposal.UNIFORM:
            return f'uniform-{"fde" if self.configuration != Configuration.NO_FDE else "random"}-n{self.num_samples}'
        return (f'{self.configuration.name.lower()}-n{self.num_samples}'
                + ('-means' if self.component_means else '') + self.ablation_suffix)

    @property
    def ablation_suffix(self):
        return (('' if self.snapped_candidates else '-asdrawn') + ('' if self.long_stage1 else '-short-stage1')
                + ('' if self.stage2_push_length is None else f'-push{round(self.stage2_push_length * 1000)}mm')
                + ('-refined-pcom' if self.refined_pcom else '')
                + ('' if self.stage1_handover is None else f'-handover{round(self.stage1_handover * 1000)}mm')
                + ('' if self.stage1_straight_turn_deg is None else f'-straight{self.stage1_straight_turn_deg:g}deg')
                + ('-edge' if self.edge_aware else ''))

    @property
    def label(self):
        """A row label for the report."""
        if self.stage2 == Stage2.GREEDY:
            return 'stage 1 alone, continued to the end (greedy through PCOM)'
        if self.proposal == Proposal.UNIFORM:
            return f'uniform pushes around the contour + FDE, N = {self.num_samples}'
        names = {Configuration.PROPOSED: 'proposed', Configuration.KNOWN_PCOM: 'test model 1 (known PCOM)',
                 Configuration.PCOM_IS_VCOM: 'test model 2 (PCOM = VCOM)',
                 Configuration.NO_FDE: 'test model 3 (no FDE)'}
        return (f'{names[self.configuration]}, N = {self.num_samples}'
                + (' + the 8 component means' if self.component_means else '')
                + ('' if self.snapped_candidates else ', CAP samples as drawn (not moved to the contact)')
                + ('' if self.long_stage1 else ', 2 cm greedy pushes in stage 1')
                + ('' if self.stage2_push_length is None else
                   f', {self.stage2_push_length * 100:g} cm stage-2 pushes and sub-goal steps (paper: 2.5 cm)')
                + (', PCOM refined by FDE from the pushes so far' if self.refined_pcom else '')
                + ('' if self.stage1_handover is None else
                   f', stage 1 handing over {self.stage1_handover * 100:g} cm from the target')
                + ('' if self.stage1_straight_turn_deg is None else
                   f', greedy pushes lengthened while the object turns < {self.stage1_straight_turn_deg:g} deg')
                + (', aim moved in from the table edge, short stage-1 pushes near it' if self.edge_aware else ''))

    def planner_config(self, base: PlannerConfig = PlannerConfig()) -> PlannerConfig:
        config = dataclasses.replace(base, include_component_means=self.component_means,
                                     proposal=self.proposal, stage2=self.stage2,
                                     candidate_gap=base.candidate_gap if self.snapped_candidates else None,
                                     stage1_max_travel=base.stage1_max_travel if self.long_stage1 else None)
        if self.refined_pcom:
            config = dataclasses.replace(config, refine_pcom=True)
        if self.stage1_handover is not None:
            config = dataclasses.replace(config, stage1_switch_distance=self.stage1_handover)
        if self.stage1_straight_turn_deg is not None:
            config = dataclasses.replace(config, stage1_straight_turn_deg=self.stage1_straight_turn_deg)
        if self.edge_aware:
            config = dataclasses.replace(config, **EDGE_AWARE)
        if self.stage2_push_length is not None:
            config = dataclasses.replace(config, push_length=self.stage2_push_length,
                                         subgoal_translation=self.stage2_push_length)
        return config

    def goal(self, mode: Mode) -> Goal:
        """The paper's goal for the experiment: 180 degrees (none in translation), 5 cm / 10 deg, 20 pushes."""
        return Goal(mode=mode, target_rotation=0.0 if mode == Mode.TRANSLATE else math.pi,
                    num_samples=self.num_samples, configuration=self.configuration)

    def as_dict(self):
        return {'key': self.key, 'configuration': self.configuration.name.lower(), 'num_samples': self.num_samples,
                'proposal': self.proposal.value, 'stage2': self.stage2.value,
                'component_means': self.component_means, 'snapped_candidates': self.snapped_candidates,
                'long_stage1': self.long_stage1,
                # only where set: the cell files written before the option existed stay as they are
                **({} if self.stage2_push_length is None else {'stage2_push_length': self.stage2_push_length}),
                **({'refined_pcom': True} if self.refined_pcom else {}),
                **({} if self.stage1_handover is None else {'stage1_handover': self.stage1_handover}),
                **({} if self.stage1_straight_turn_deg is None
                   else {'stage1_straight_turn_deg': self.stage1_straight_turn_deg}),
                **({'edge_aware': True} if self.edge_aware else {})}


def parse_overrides(pairs):
    """['name=value', ...] -> PlannerConfig keyword arguments (values as JSON, or strings)."""
    fields = {f.name for f in dataclasses.fields(PlannerConfig)}
    overrides = {}
    for pair in pairs or []:
        name, _, text = pair.partition('=')
        if name not in fields or not text:
            raise ValueError(f'--set {pair!r}: expected NAME=VALUE with NAME one of {sorted(fields)}')
        try:
            overrides[name] = json.loads(text)
        except json.JSONDecodeError:
            overrides[name] = text
    return overrides
