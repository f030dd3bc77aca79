"""The pushing world in-process, as an episode Environment (evaluation, tests).

Drives push_sim's world and push_perception's Perceiver directly, and steps the PPE
locally, exactly as the graph's sim, perception and ppe nodes do over DDS.
"""
from __future__ import annotations

import numpy as np

from push_perception.contacts import contact_features
from push_learning.dataset.collect import perceiver_of
from push_learning.evaluation.shifts import SensingShift, image_shifter
from push_planner.episode import EpisodeAborted, Environment, ObjectFellOff, PushRejected
from push_planner.pcom_estimator import PcomEstimator


class WorldEnvironment(Environment):

    def __init__(self, world, bundle, perception=None, shift=None):
        """`perception`: a push_learning.run_configuration.PerceptionSettings (default:
        the perception node's defaults); `shift`: a SensingShift between the world and
        what perception receives and believes (default: none, the paper's setting)."""
        self.world = world
        self.shift = shift or SensingShift()
        self.perceiver = perceiver_of(world, settings=perception, shift=self.shift)
        self._seen = image_shifter(self.shift, world.config, np.random.default_rng(0))
        self.estimator = PcomEstimator(bundle.ppe, self.perceiver.camera, bundle.crop_config)
        self._observation = None
        self._contact_travel = None      # of the last executed push (PushResult.contact_travel)

    def start(self, seed=0):
        """Observe the freshly reset scene; call after world.reset. `seed`: of the image
        noise of a shift (the episode's, so a shifted trial is reproducible)."""
        self.perceiver.new_episode()
        self._seen = image_shifter(self.shift, self.world.config, np.random.default_rng([seed, 1]))
        self._observation = self.perceiver.observe(self._seen(self.world.render()))
        if not self._observation.ok:
            raise EpisodeAborted(f'perception: {self._observation.message}')
        self.estimator.reset(self._observation.features.vcom)
        return self._observation

    def observation(self):
        return self._observation

    def execute(self, start, end):
        before = self._observation
        contact = contact_features(before.features.contour, np.asarray(start)[None], np.asarray(end)[None])
        try:
            outcome = self.world.push(start, end)
        except ValueError as error:
            raise PushRejected(f'push rejected: {error}') from error
        self._contact_travel = outcome.contact_travel
        if outcome.fell_off:
            raise ObjectFellOff('the object fell off the table')
        after = self.perceiver.observe(self._seen(outcome.image))
        if not after.ok:
            raise EpisodeAborted(f'perception after the push: {after.message}')
        self.estimator.update(before.mask, after.mask, before.features.vcom, after.features.vcom,
                              contact.point[0], contact.normal[0], np.concatenate([start, end]),
                              in_contact=bool(contact.in_contact[0]))
        self._observation = after
        return after

    def contact_travel(self):
        return self._contact_travel

    def estimated_pcom(self):
        return self.estimator.estimate

    def true_pcom(self):
        return np.asarray(self.world.pcom_world())
