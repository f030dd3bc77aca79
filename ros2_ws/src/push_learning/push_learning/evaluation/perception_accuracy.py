"""How well perception matches the simulator's ground truth (issue acceptance figures).

Over random scenes of all training and novel shapes (random pose; training shapes also
random scale and aspect) it measures
  * the VCOM error of every observation against the true geometric centre,
  * the tracked-yaw error after 10 successive random pushes,
  * contact point and normal of each push computed on the perceived contour, against
    the same computation on the exact (analytic) polygon of the shape.

    python -m push_learning.evaluation.perception_accuracy --scenes 200
"""
import argparse
import math
import sys
import time

import numpy as np
from tqdm import tqdm

from push_perception.contacts import contact_features
from push_learning.dataset.collect import CollectionConfig, perceiver_of, sample_push
from push_sim import scenes, shapes
from push_sim.world import PushWorld, WorldConfig


def scene_errors(world, perceiver, rng, name, pushes, config):
    """Errors of one scene: (vcom errors [m], final yaw error [rad] or None, contact errors)."""
    training = name in shapes.TRAINING_SHAPES
    scale = float(rng.uniform(*config.scale_range)) if training else 1.0
    aspect = float(math.exp(rng.uniform(*np.log(config.aspect_range)))) if training else 1.0
    polygon = shapes.scaled(shapes.get_shape(name), scale, aspect)
    world.reset(name, scale=scale, aspect=aspect, pose=scenes.random_pose(polygon, rng, 0.2),
                pcom_offset=scenes.random_pcom_offset(polygon, rng))
    perceiver.new_episode()
    yaw0 = world.object_pose()[2]
    seen = perceiver.observe(world.render())
    if not seen.ok:
        return [], None, []
    vcom_errors, contact_errors = [], []
    vcom_errors.append(math.dist(seen.features.vcom, world.object_pose()[:2]))
    done = 0
    for _ in range(pushes * 5):
        if done == pushes:
            break
        drawn = sample_push(seen.features.contour, rng, config, world.config.table_size / 2)
        if drawn is None:
            continue
        start, end, perceived = drawn
        true_polygon = world.object_polygon_world()
        truth = contact_features(true_polygon, start[None], end[None])
        try:
            outcome = world.push(start, end)
        except ValueError:
            continue
        if truth.in_contact[0]:
            normal_error = math.acos(float(np.clip(np.dot(perceived.normal[0], truth.normal[0]), -1, 1)))
            # At a true corner the normal turns abruptly; the perceived, pixel-rounded
            # corner cannot reproduce it, so corner contacts are reported apart.
            at_corner = np.min(np.linalg.norm(true_polygon - truth.point[0], axis=1)) < 1e-4
            contact_errors.append((float(np.linalg.norm(perceived.point[0] - truth.point[0])),
                                   normal_error, float(at_corner)))
        if outcome.fell_off:
            return vcom_errors, None, contact_errors
        seen = perceiver.observe(outcome.image)
        if not seen.ok:
            return vcom_errors, None, contact_errors
        vcom_errors.append(math.dist(seen.features.vcom, outcome.pose[:2]))
        done += 1
    yaw_error = None
    if done == pushes:
        true_rotation = world.object_pose()[2] - yaw0
        yaw_error = abs(math.remainder(seen.pose[2] - true_rotation, 2 * math.pi))
    return vcom_errors, yaw_error, contact_errors


def measure(scenes_count=200, pushes=10, seed=0, world_config=None, progress=True):
    world = PushWorld(world_config or WorldConfig())
    perceiver = perceiver_of(world)
    config = CollectionConfig()
    names = sorted(shapes.TRAINING_SHAPES) + sorted(shapes.NOVEL_SHAPES)
    vcom, yaw, contact = [], [], []
    for i in tqdm(range(scenes_count), desc='scenes', disable=not progress, dynamic_ncols=True):
        rng = np.random.default_rng([seed, i])
        v, y, c = scene_errors(world, perceiver, rng, names[i % len(names)], pushes, config)
        vcom += v
        contact += c
        if y is not None:
            yaw.append(y)
    world.close()
    contact = np.array(contact).reshape(-1, 3)
    on_face = contact[:, 2] == 0
    pixel = world.config.view_size / world.config.image_size
    return {
        'scenes': scenes_count, 'pixel_m': pixel, 'observations': len(vcom),
        'vcom_error_m': np.array(vcom), 'yaw_error_rad': np.array(yaw),
        'contact_point_error_m': contact[:, 0], 'normal_error_rad': contact[:, 1],
        'face_normal_error_rad': contact[on_face, 1], 'corner_normal_error_rad': contact[~on_face, 1],
    }


def report(figures):
    def stats(values, scale, unit):
        if len(values) == 0:
            return 'n/a'
        q = np.percentile(np.asarray(values) * scale, [50, 90])
        return f'median {q[0]:.2f} {unit}, p90 {q[1]:.2f} {unit} (n={len(values)})'

    pixel_mm = figures['pixel_m'] * 1e3
    lines = [
        f"perception vs ground truth over {figures['scenes']} scenes (pixel = {pixel_mm:.2f} mm)",
        f"  VCOM error:                      {stats(figures['vcom_error_m'], 1e3, 'mm')}"
        f"  [target: median <= {pixel_mm:.2f} mm]",
        f"  tracked-yaw error after 10 pushes: {stats(figures['yaw_error_rad'], 180 / math.pi, 'deg')}"
        f"  [target: median <= 1.5 deg]",
        f"  contact point error:             {stats(figures['contact_point_error_m'], 1e3, 'mm')}"
        f"  [target: <= 2 mm]",
        f"  contact normal error:            {stats(figures['normal_error_rad'], 180 / math.pi, 'deg')}"
        f"  [target: <= 3 deg]",
        f"    on faces:                      {stats(figures['face_normal_error_rad'], 180 / math.pi, 'deg')}",
        f"    at corners:                    {stats(figures['corner_normal_error_rad'], 180 / math.pi, 'deg')}",
    ]
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenes', type=int, default=200)
    parser.add_argument('--pushes', type=int, default=10)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--image-size', type=int, default=WorldConfig().image_size)
    args = parser.parse_args(argv)
    if args.scenes < 1 or args.pushes < 1:
        parser.error('--scenes and --pushes must be >= 1')
    started = time.monotonic()
    figures = measure(args.scenes, args.pushes, args.seed, WorldConfig(image_size=args.image_size))
    print(report(figures))
    print(f'  ({time.monotonic() - started:.1f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
