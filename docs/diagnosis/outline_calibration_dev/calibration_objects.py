"""What the outline calibration measures depends on the calibration object under blur,
not under a mask shift (issue 15; docs/evaluation.md): the offset and its overlap (IoU)
for the shipped 6 cm square and two objects with 2 cm parts (the dev thin-part H, and a
cross), at each image-blur and mask level of the robustness suite, as
`robustness --calibrate-outline` measures them (calibrated_outline_offset, seed 0, the
square's pose). No trial is run: this is the calibration alone.

    python docs/diagnosis/outline_calibration_dev/calibration_objects.py | grep -v '^argv' > docs/diagnosis/outline_calibration_dev/calibration_objects.txt
"""
import json
import pathlib

import numpy as np
from shapely.geometry import Polygon

from push_learning.evaluation.outline_calibration import CALIBRATION_SQUARE, calibrated_outline_offset
from push_learning.evaluation.shifts import SensingShift
from push_sim.world import WorldConfig

THIN_PARTS = pathlib.Path(__file__).resolve().parents[1] / 'segmentation_join' / 'thin_parts.json'


def centred(points_cm):
    points = np.asarray(points_cm, dtype=float) / 100.0
    return points - np.array(Polygon(points).centroid.coords[0])


objects = {'square 6 cm (shipped)': CALIBRATION_SQUARE,
           'thin_h (2 cm parts)': centred(json.loads(THIN_PARTS.read_text())['shapes']['thin_h']),
           'cross (2 cm arms)': centred([[2, 0], [4, 0], [4, 2], [6, 2], [6, 4], [4, 4], [4, 6], [2, 6], [2, 4],
                                         [0, 4], [0, 2], [2, 2]])}
levels = ([(f'blur {sigma:g} px', SensingShift(blur_sigma_px=sigma)) for sigma in (0.5, 1, 2)]
          + [(f'mask {change:+d} px', SensingShift(mask_change_px=change)) for change in (-2, -1, 1, 2)]
          + [('unshifted', SensingShift())])
print('offset px (IoU at it) the calibration picks; rows: level, columns: calibration object')
print(f'{"level":<14}' + ''.join(f'{name:>26}' for name in objects))
for label, shift in levels:
    cells = []
    for polygon in objects.values():
        calibration = calibrated_outline_offset(WorldConfig(), shift, polygon=polygon)
        cells.append(f'{calibration.offset_px:+d} ({calibration.overlap[calibration.offset_px]:.2f})')
    print(f'{label:<14}' + ''.join(f'{cell:>26}' for cell in cells))
