"""What an in-process run (evaluation, diagnosis, soak record) takes from the graph's
configuration: the settings the graph's nodes would run with, read from the same
parameter file (push_bringup's config/graph.yaml form).

The in-process loop has no nodes, so it reads only the parameters that change what
happens in an episode: the planner's `planner.*` (PlannerConfig), the sim's `world.*`
(WorldConfig), and perception's `segmentation.*` (SegmentationParams), `plane_height`
and `max_step_rotation_deg`. Node plumbing (the camera's publish rate, the PPE's
history, timeouts) has no in-process counterpart and is not read.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Optional

from push_common.dataclass_parameters import config_from_values, load_parameter_file, plain_config
from push_perception.observation import Perceiver
from push_perception.segmentation import SegmentationParams
from push_perception.tracking import MAX_STEP_ROTATION
from push_planner.planner import PlannerConfig
from push_sim.world import WorldConfig


@dataclasses.dataclass(frozen=True)
class PerceptionSettings:
    """The perception node's parameters that change its observations."""

    segmentation: SegmentationParams = SegmentationParams()
    # m: height of the object's top face the mask is projected to; None: the world's
    # object thickness (the node's default is the shipped thickness, 2 cm, so the two
    # agree unless a file sets world.object_thickness without plane_height).
    plane_height: Optional[float] = None
    max_step_rotation_deg: float = math.degrees(MAX_STEP_ROTATION)   # deg the tracker resolves per image

    def __post_init__(self):
        if self.plane_height is not None and not 0 < self.plane_height < 1:
            raise ValueError(f'plane_height must be in (0, 1) m, got {self.plane_height}')
        if not 0 < self.max_step_rotation_deg <= 180:
            raise ValueError(f'max_step_rotation_deg must be in (0, 180] degrees, got {self.max_step_rotation_deg}')

    def perceiver(self, camera, object_thickness: float, track: bool = True) -> Perceiver:
        """A Perceiver of `camera` with these settings."""
        plane = object_thickness if self.plane_height is None else self.plane_height
        return Perceiver(camera, plane_z=plane, max_step_rotation=math.radians(self.max_step_rotation_deg),
                         track=track, segmentation=self.segmentation)

    def record(self) -> dict:
        segmentation = plain_config(self.segmentation)
        for extension in ('join_gap_px', 'outline_offset_px'):
            if not segmentation[extension]:
                # An extension records its option only when set: a run without it
                # records what every stored result did (SegmentationParams).
                del segmentation[extension]
        return {'segmentation': segmentation, 'plane_height': self.plane_height,
                'max_step_rotation_deg': self.max_step_rotation_deg}


_PERCEPTION_NODE_PARAMETERS = ('plane_height', 'max_step_rotation_deg')


@dataclasses.dataclass(frozen=True)
class RunConfiguration:
    """The planner's, the world's and perception's settings of one run."""

    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)
    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)
    perception: PerceptionSettings = dataclasses.field(default_factory=PerceptionSettings)

    @classmethod
    def from_parameters(cls, parameters: dict) -> 'RunConfiguration':
        """From {node name: {parameter: value}} (a parameter file's content, or the
        parameters a launcher starts the nodes with); ValueError naming a bad value."""
        def prefixed(node, prefix):
            return {k: v for k, v in parameters.get(node, {}).items() if k.startswith(prefix + '.')}

        def checked(cls_, node, prefix):
            try:
                return config_from_values(cls_, prefixed(node, prefix), prefix)
            except ValueError as error:
                raise ValueError(f'{node}: {error}') from None
        perception = parameters.get('perception', {})
        own = {}
        for name in _PERCEPTION_NODE_PARAMETERS:
            if name in perception:
                value = perception[name]
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f'perception: {name}: expected a number, got {value!r}')
                own[name] = float(value)
        try:
            settings = PerceptionSettings(checked(SegmentationParams, 'perception', 'segmentation'), **own)
        except ValueError as error:
            message = str(error)
            raise ValueError(message if message.startswith('perception:') else f'perception: {message}') from None
        return cls(planner=checked(PlannerConfig, 'planner', 'planner'),
                   world=checked(WorldConfig, 'sim', 'world'), perception=settings)

    @classmethod
    def from_file(cls, path=None) -> 'RunConfiguration':
        """From a graph parameter file (None: every default); ValueError naming the
        file and what is wrong."""
        if path is None:
            return cls()
        try:
            return cls.from_parameters(load_parameter_file(path))
        except ValueError as error:
            message = str(error)
            raise ValueError(message if message.startswith(str(path)) else f'{path}: {message}') from None

    def record(self) -> dict:
        """What a result file records: every value the run used, defaults included."""
        return {'planner': plain_config(self.planner), 'world': plain_config(self.world),
                'perception': self.perception.record()}
