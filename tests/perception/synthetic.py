"""Synthetic camera images and shapes for the perception tests (no simulator needed).

Images are rendered through the package's own camera model: objects are orange top
faces at the object-top plane on a light grey table, the pusher a dark grey disc.
"""
from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

from push_perception.camera import DEFAULT_PLANE_Z, overhead_camera
from push_perception.crops import polygon_mask
from push_perception.outline_calibration import intersection_over_union as iou  # noqa: F401 (the tests' overlap)

TABLE_RGB = (200, 200, 200)
OBJECT_RGB = (235, 110, 25)
PUSHER_RGB = (60, 60, 60)
PUSHER_TOP_Z = 0.03


def camera(size: int = 128):
    """Overhead camera whose image spans the 0.6 m table."""
    return overhead_camera(size, view_width_m=0.6)


def rotate(points, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.asarray(points) @ np.array([[c, -s], [s, c]]).T


def disc(centre, radius, count=48):
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return np.asarray(centre) + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def random_shape(rng, min_area=14e-4, max_area=60e-4):
    """A random simple polygon (star-shaped, 3-8 vertices), centred at its centroid, CCW."""
    while True:
        count = rng.integers(3, 9)
        angles = np.sort(rng.uniform(0, 2 * np.pi, count))
        radii = rng.uniform(0.015, 0.06, count)
        points = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        shape = Polygon(points)
        if shape.is_valid and min_area <= shape.area <= max_area:
            return points - np.array(shape.centroid.coords[0])


def centroid(points):
    return np.array(Polygon(points).centroid.coords[0])


def render(cam, polygons, pusher_xy=None, pusher_radius=0.005, noise=3.0, seed=0,
           plane_z=DEFAULT_PLANE_Z):
    """uint8 (H, W, 3) RGB image of orange polygons (table frame) and an optional pusher."""
    image = np.empty((cam.height, cam.width, 3), np.float64)
    image[:] = TABLE_RGB
    for polygon in polygons:
        image[polygon_mask(polygon, cam, plane_z)] = OBJECT_RGB
    if pusher_xy is not None:
        image[polygon_mask(disc(pusher_xy, pusher_radius), cam, PUSHER_TOP_Z)] = PUSHER_RGB
    image += np.random.default_rng(seed).normal(0.0, noise, image.shape)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)

