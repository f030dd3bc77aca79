"""The top-face sizes FDE was trained on against the dev shapes' (section 3 of README.md).

    python docs/diagnosis/fde_schedule/area_range.py --data DATA > docs/diagnosis/fde_schedule/area_range.json

Training: the perceived area and the footprint's Sxx + Syy of every training-split push
(the inputs FDE reads). Dev shapes: the same two quantities of each polygon, from a
400 x 400 grid of points inside it.
"""
import argparse
import json

import numpy as np
import shapely
from shapely.geometry import Polygon

from push_learning.training.data import load_split_transitions
from push_sim.shape_sets import shipped_set


def polygon_area_and_gyration(points):
    polygon = Polygon(points)
    min_x, min_y, max_x, max_y = polygon.bounds
    xs, ys = np.meshgrid(np.linspace(min_x, max_x, 400), np.linspace(min_y, max_y, 400))
    inside = shapely.contains_xy(polygon, xs.ravel(), ys.ravel())
    grid = np.c_[xs.ravel(), ys.ravel()][inside]
    centred = grid - grid.mean(axis=0)
    return polygon.area, float((centred ** 2).sum(axis=1).mean())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="the dataset FDE was trained on")
    args = parser.parse_args()
    train, _, info = load_split_transitions(args.data, 0.1, 0, with_crops=False, with_footprint=True)
    area_cm2 = np.asarray(train.area) * 1e4
    gyration_cm2 = (np.asarray(train.footprint)[:, 0] + np.asarray(train.footprint)[:, 1]) * 1e4
    percentiles = [50, 99, 100]
    dev = shipped_set("dev")
    shapes = {}
    for name in dev.names:
        area, gyration = polygon_area_and_gyration(np.asarray(dev.polygon(name)))
        shapes[name] = {"area_cm2": round(area * 1e4, 1), "gyration_cm2": round(gyration * 1e4, 2)}
    print(json.dumps({
        "command": f"python docs/diagnosis/fde_schedule/area_range.py --data {args.data}",
        "dataset": {key: info[key] for key in ("dataset_code_version", "dataset_seed", "counts", "train_pushes")},
        "train_area_cm2": dict(zip(("p50", "p99", "max"), np.round(np.percentile(area_cm2, percentiles), 1).tolist())),
        "train_gyration_cm2": dict(zip(("p50", "p99", "max"),
                                       np.round(np.percentile(gyration_cm2, percentiles), 2).tolist())),
        "dev_shapes": shapes,
    }, indent=1))


if __name__ == "__main__":
    main()
