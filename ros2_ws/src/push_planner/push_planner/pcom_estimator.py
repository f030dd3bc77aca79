"""Online PCOM estimation with the PPE (library, no rclpy): one LSTM step per push.

Used by the PPE node and by the in-process planner, so both produce the same /pcom.
Before the first push of an episode the estimate is the VCOM (nothing is known yet).
"""
from __future__ import annotations

import time

import numpy as np
import torch

from push_perception.camera import overhead_camera
from push_perception.crops import polygon_mask

from push_planner.model_crops import crop_fn_for_camera
from push_planner.models.inputs import as_tensor, crops_tensor, ppe_lowdim


#: A camera to warm models up on before the real one is known (the PPE and planner
#: nodes do so at start): the models' input sizes do not depend on the camera.
WARM_UP_CAMERA = overhead_camera(128)


class PcomEstimator:
    """Keeps the PPE's LSTM state over one episode."""

    def __init__(self, ppe, camera, crop_config):
        """`ppe`: a LoadedModel of kind ppe; `camera`: push_perception CameraModel."""
        self.model, self.normalizer = ppe.model, ppe.normalizer
        self.crop = crop_fn_for_camera(camera, crop_config)
        self.state = None
        self.estimate = None
        self.pushes = 0

    def warm_up(self):
        """One LSTM step on a synthetic 6 cm square pushed 1 cm, so that an episode's
        first push does not pay for torch's first calls; the state is left unset (call
        reset before the episode). Returns the seconds it took."""
        started = time.perf_counter()
        square = np.array([[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]])
        camera, plane_z = self.crop.camera, self.crop.plane_z
        before, after = polygon_mask(square, camera, plane_z), polygon_mask(square + [0.01, 0.0], camera, plane_z)
        self.reset((0.0, 0.0))
        self.update(before, after, (0.0, 0.0), (0.01, 0.0), (-0.03, 0.0), (-1.0, 0.0), (-0.05, 0.0, -0.02, 0.0))
        self.state, self.estimate, self.pushes = None, None, 0
        return time.perf_counter() - started

    def reset(self, vcom):
        """New episode: forget the LSTM state; the estimate starts at the VCOM."""
        self.state = self.model.init_state(1)
        self.estimate = np.asarray(vcom, dtype=float).copy()
        self.pushes = 0
        return self.estimate

    @torch.no_grad()
    def update(self, mask_before, mask_after, vcom_before, vcom_after, contact_point, normal, action,
               in_contact=True):
        """Step the LSTM with one executed push; returns PCOM (table x, y) after it.

        A push whose contact features say it missed enters with the contact at the VCOM
        and a zero normal (all training pushes touch, so this is the neutral input).
        """
        if self.state is None:
            raise RuntimeError('PcomEstimator.update before reset(vcom)')
        vcom_before = np.asarray(vcom_before, dtype=float)
        vcom_after = np.asarray(vcom_after, dtype=float)
        if not in_contact:
            contact_point, normal = vcom_before, np.zeros(2)
        crops = torch.as_tensor(self.crop(mask_before, mask_after, vcom_before)[None])
        lowdim = ppe_lowdim(
            self.normalizer,
            dvcom=(vcom_after - vcom_before)[None],
            contact_rel=(np.asarray(contact_point, dtype=float) - vcom_before)[None],
            normal=np.asarray(normal, dtype=float)[None],
            action_rel=(np.asarray(action, dtype=float) - np.tile(vcom_before, 2))[None])
        step_input = self.model.make_step_input(crops_tensor(crops), lowdim)
        output, self.state = self.model.step(step_input, self.state)
        pcom_rel = self.normalizer.denormalize('pcom_rel', output).numpy()[0]
        self.estimate = vcom_after + pcom_rel
        self.pushes += 1
        return self.estimate
