"""How much of each test shape a -2 px erosion leaves for the outline calibration's +2 px
to give back (issue 15; docs/evaluation.md): each shape at the table's centre at 6
orientations, its image eroded by 2 px (the robustness suite's mask shift), segmented with
the 8 px join and the +2 px offset, against the true outline's pixels.

    python docs/diagnosis/outline_calibration_dev/restored_masks.py | grep -v '^argv' > docs/diagnosis/outline_calibration_dev/restored_masks.txt
"""
import numpy as np

from push_learning.dataset.collect import camera_of
from push_learning.evaluation.shifts import SensingShift, image_shifter
from push_perception.crops import polygon_mask
from push_perception.outline_calibration import intersection_over_union
from push_perception.segmentation import SegmentationParams, segment_object
from push_sim.world import PushWorld, WorldConfig

config = WorldConfig()
shift = image_shifter(SensingShift(mask_change_px=-2), config, np.random.default_rng(0))
params = SegmentationParams(join_gap_px=8, outline_offset_px=2)
print('shape    IoU mean (min)   centroid error px, mean   (6 orientations, -2 px erosion undone by +2 px)')
with PushWorld(config) as world:
    for shape in [f'object{i}' for i in range(1, 8)]:
        overlaps, centroid_errors = [], []
        for yaw in np.linspace(0.0, 3.0, 6):
            world.reset(shape, pose=(0.0, 0.0, yaw))
            camera = camera_of(world)
            truth = polygon_mask(world.object_polygon_world(), camera, config.object_thickness)
            found = segment_object(shift(world.render()), params=params)
            if not found.ok:
                overlaps.append(0.0)
                continue
            overlaps.append(intersection_over_union(found.mask, truth))
            centroid_errors.append(np.linalg.norm(np.argwhere(truth).mean(0) - np.argwhere(found.mask).mean(0)))
        print(f'{shape}  {np.mean(overlaps):.3f} ({min(overlaps):.3f})   {np.mean(centroid_errors):.2f}')
