"""Timing of `contact_features` and of the pose tracker: `python -m push_perception.benchmark`.

Prints the median wall time (ms) over repeats for N = 50 and N = 500 candidate pushes
against a 64-vertex polygon (a contour as perception delivers it), and of one
`PoseTracker.update` (registering a mask against the episode's reference, most of
perception's time per frame) at the simulator's 184 px camera, on one core.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from .camera import overhead_camera
from .contacts import contact_features
from .crops import polygon_mask
from .tracking import PoseTracker

#: An L-shaped 9 x 6 cm object, as the novel shapes' sizes go (a concave outline).
L_SHAPE = np.array([[-0.045, -0.03], [0.045, -0.03], [0.045, 0.0], [0.0, 0.0], [0.0, 0.03], [-0.045, 0.03]])


def _random_pushes(rng: np.random.Generator, count: int, length: float = 0.025):
    """Pushes that start on a ring around the object and head roughly at it."""
    angle = rng.uniform(0, 2 * np.pi, count)
    starts = 0.06 * np.column_stack([np.cos(angle), np.sin(angle)])
    heading = angle + np.pi + rng.uniform(-0.6, 0.6, count)
    ends = starts + length * np.column_stack([np.cos(heading), np.sin(heading)])
    return starts, ends


def time_contacts(count: int, vertices: int = 64, repeats: int = 50, seed: int = 0) -> float:
    """Median milliseconds of one contact_features call for `count` pushes."""
    rng = np.random.default_rng(seed)
    angles = np.linspace(0, 2 * np.pi, vertices, endpoint=False)
    polygon = np.column_stack([0.04 * np.cos(angles), 0.025 * np.sin(angles)])
    starts, ends = _random_pushes(rng, count)
    contact_features(polygon, starts, ends)  # warm-up
    times = []
    for _ in range(repeats):
        begin = time.perf_counter()
        contact_features(polygon, starts, ends)
        times.append(time.perf_counter() - begin)
    return 1000.0 * float(np.median(times))


def time_tracking(image_size: int = 184, repeats: int = 50, seed: int = 0) -> float:
    """Median milliseconds of one PoseTracker.update: the L shape moved by up to 2 cm
    and turned by up to 40 degrees from its reference, on an overhead camera spanning
    the 0.6 m table with `image_size` pixels."""
    rng = np.random.default_rng(seed)
    camera = overhead_camera(image_size, view_width_m=0.6)
    tracker = PoseTracker(camera)
    tracker.reset(polygon_mask(L_SHAPE, camera))
    masks = []
    for _ in range(repeats):
        angle = np.deg2rad(rng.uniform(-40.0, 40.0))
        c, s = np.cos(angle), np.sin(angle)
        masks.append(polygon_mask(L_SHAPE @ np.array([[c, -s], [s, c]]).T + rng.uniform(-0.02, 0.02, 2), camera))
    tracker.update(masks[0])  # warm-up
    times = []
    for mask in masks:
        begin = time.perf_counter()
        tracker.update(mask)
        times.append(time.perf_counter() - begin)
    return 1000.0 * float(np.median(times))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=64, help="polygon vertices (default 64)")
    parser.add_argument("--repeats", type=int, default=50, help="timed calls per N (default 50)")
    args = parser.parse_args(argv)
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    print(f"contact_features, polygon of {args.vertices} vertices, median of {args.repeats} (OMP_NUM_THREADS={threads})")
    for count in (50, 500):
        print(f"N={count:4d}: {time_contacts(count, args.vertices, args.repeats):.3f} ms")
    print(f"PoseTracker.update, 184 px overhead camera, a 9 x 6 cm L shape, median of {args.repeats}: "
          f"{time_tracking(184, args.repeats):.3f} ms")


if __name__ == "__main__":
    main()
