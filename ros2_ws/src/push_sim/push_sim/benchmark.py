"""Throughput of the pushing world: ``python -m push_sim.benchmark``.

Measures a typical data-collection push (2.5 cm, starting 1 cm before the object so it
touches it, including the settle loop and the render), for one process and for a
multiprocessing pool, plus physics-only and render-only times per push.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time
from typing import List, Tuple

import numpy as np
from shapely.geometry import LineString, Point, Polygon
from tqdm import tqdm

from .shapes import TRAINING_SHAPES
from .world import PushWorld, WorldConfig

from push_common.protocol import PUSH_LENGTH
APPROACH = 0.01       # m of free travel before the pusher meets the object


def _typical_pushes(world: PushWorld, n: int, seed: int) -> List[Tuple[float, float]]:
    """Run ``n`` pushes; returns (physics seconds, render seconds) per push.

    Each push goes towards the object's VCOM from a random direction, starting
    APPROACH before its outline; the object is respawned at the table centre whenever
    it has drifted towards an edge, and the respawn is not timed.
    """
    rng = np.random.default_rng(seed)
    names = sorted(TRAINING_SHAPES)
    times = []
    for i in range(n):
        if i % 8 == 0:
            world.reset(names[(i // 8) % len(names)], pose=(0.0, 0.0, rng.uniform(-np.pi, np.pi)))
        start, direction = _aimed_start(world, rng)
        t0 = time.perf_counter()
        result = world.push(start, start + direction * PUSH_LENGTH)
        t1 = time.perf_counter()
        world.render()
        t2 = time.perf_counter()
        # push() renders once itself: physics = push time minus one render.
        times.append((t1 - t0 - (t2 - t1), t2 - t1))
        assert result.touched, "benchmark push missed the object"
    return times


def _aimed_start(world: PushWorld, rng: np.random.Generator):
    """A push start APPROACH before the outline, aimed at the VCOM from a random
    direction (resampled in the rare case the pusher would overlap the object)."""
    vcom = np.array(world.object_pose()[:2])
    outline = Polygon(world.object_polygon_world())
    while True:
        angle = rng.uniform(-np.pi, np.pi)
        direction = np.array([np.cos(angle), np.sin(angle)])
        ray = LineString([vcom, vcom - 0.3 * direction])
        # Farthest crossing of the ray with the outline = where the pusher enters.
        entry = max(np.linalg.norm(np.asarray(pt) - vcom)
                    for pt in _points(ray.intersection(outline.exterior)))
        start = vcom - direction * (entry + world.config.pusher_radius + APPROACH)
        if outline.distance(Point(start)) > world.config.pusher_radius:
            return start, direction


def _points(geometry):
    """Coordinates of every vertex of a shapely geometry (point, multipoint, lines)."""
    if hasattr(geometry, "geoms"):
        return [c for g in geometry.geoms for c in _points(g)]
    return list(geometry.coords)


def _worker(args) -> int:
    n, image_size, seed = args
    with PushWorld(WorldConfig(image_size=image_size)) as world:
        _typical_pushes(world, n, seed)
    return n


def measure(pushes: int = 2000, processes: int = os.cpu_count(), image_size: int = WorldConfig().image_size,
            progress: bool = True) -> dict:
    """Per-push physics and render times (ms, mean), pushes/s in one process, and
    pushes/s of a pool of ``processes`` (its start-up included)."""
    with PushWorld(WorldConfig(image_size=image_size)) as world:
        _typical_pushes(world, 20, seed=1)  # warm up
        t0 = time.perf_counter()
        times = []
        for chunk in tqdm(range(0, pushes, 100), desc="1 process", unit="x100", disable=not progress):
            times += _typical_pushes(world, min(100, pushes - chunk), seed=chunk)
        wall = time.perf_counter() - t0
    physics, render = np.mean(times, axis=0) * 1e3
    one_process = pushes / wall
    per = max(1, pushes // processes)
    jobs = [(per, image_size, 1000 + k) for k in range(processes)]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(processes) as pool:
        done = sum(pool.map(_worker, jobs))
    wall = time.perf_counter() - t0
    return {"image_size": image_size, "pushes": pushes, "processes": processes,
            "physics_ms": float(physics), "render_ms": float(render),
            "one_process_per_s": one_process, "pool_per_s": done / wall}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pushes", type=int, default=2000, help="pushes per run")
    parser.add_argument("--processes", type=int, default=os.cpu_count(),
                        help="pool size (default: os.cpu_count())")
    parser.add_argument("--image-size", type=int, default=WorldConfig().image_size)
    args = parser.parse_args(argv)
    if args.pushes < 1 or args.processes < 1:
        parser.error("--pushes and --processes must be >= 1")
    m = measure(args.pushes, args.processes, args.image_size)
    print(f"image {m['image_size']} px: physics {m['physics_ms']:.2f} ms/push, render {m['render_ms']:.2f} ms/frame")
    print(f"1 process: {m['one_process_per_s']:.0f} pushes/s")
    print(f"pool of {m['processes']}: {m['pool_per_s']:.0f} pushes/s "
          f"({m['pool_per_s'] / m['processes']:.0f} per process, including start-up)")


if __name__ == "__main__":
    main()
