"""STAND-IN dataset for the learning tests until the real collector exists.

Random convex-ish polygons rasterised with cv2.fillPoly, pushed by a toy quasi-static
rule (the contact point moves along the push, the object turns about its PCOM in
proportion to the push's moment about it), written with the real `DatasetWriter`.
The physics is fake on purpose: it only has to give the models a learnable signal
(PCOM changes the rotation, so PPE and FDE can use it). Replace with collector output.
"""
from __future__ import annotations

import cv2
import numpy as np

from push_planner.dataset.format import DatasetWriter, Sequence
from push_planner.dataset.transitions import rotate, wrap_angle

IMAGE_SIDE = 128
TABLE_SIDE = 0.6
METRES_PER_PIXEL = TABLE_SIDE / IMAGE_SIDE
ORIGIN_XY = (-TABLE_SIDE / 2 + METRES_PER_PIXEL / 2, TABLE_SIDE / 2 - METRES_PER_PIXEL / 2)
PUSH_LENGTH = 0.025
PUSHER_RADIUS = 0.005
SHAPES = ("blob3", "blob4", "blob5", "blob6")


def synthetic_metadata(seed: int = 0) -> dict:
    return {"image_shape": [IMAGE_SIDE, IMAGE_SIDE],
            "camera": {"metres_per_pixel": METRES_PER_PIXEL, "origin_xy": list(ORIGIN_XY)},
            "simulator": {"name": "synthetic-stand-in", "push_length": PUSH_LENGTH, "pusher_radius": PUSHER_RADIUS},
            "seed": seed, "code_version": "synthetic-test"}


def random_polygon(rng: np.random.Generator) -> tuple[str, np.ndarray, float, float]:
    """CCW polygon in its geometric frame (area centroid at the origin)."""
    count = int(rng.integers(3, 7))
    angles = np.sort(rng.uniform(0, 2 * np.pi, count) + np.arange(count) * 2 * np.pi / count) % (2 * np.pi)
    angles = np.sort(angles)
    scale, aspect = rng.uniform(0.03, 0.05), rng.uniform(0.7, 1.3)
    radii = scale * rng.uniform(0.7, 1.0, count)
    points = np.stack([radii * np.cos(angles) * aspect, radii * np.sin(angles)], axis=1)
    x, y = points[:, 0], points[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    centroid = np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6 * area)
    return f"blob{count}", points - centroid, float(scale), float(aspect)


def rasterise(polygon_world: np.ndarray) -> np.ndarray:
    shift = 4  # sub-pixel vertex precision for fillPoly
    cols = (polygon_world[:, 0] - ORIGIN_XY[0]) / METRES_PER_PIXEL
    rows = (ORIGIN_XY[1] - polygon_world[:, 1]) / METRES_PER_PIXEL
    points = np.round(np.stack([cols, rows], axis=1) * (1 << shift)).astype(np.int32)
    image = np.zeros((IMAGE_SIDE, IMAGE_SIDE), np.uint8)
    cv2.fillPoly(image, [points], 1, lineType=cv2.LINE_8, shift=shift)
    return image.astype(bool)


def mask_vcom_area(mask: np.ndarray) -> tuple[np.ndarray, float]:
    rows, cols = np.nonzero(mask)
    vcom = np.array([ORIGIN_XY[0] + cols.mean() * METRES_PER_PIXEL, ORIGIN_XY[1] - rows.mean() * METRES_PER_PIXEL])
    return vcom, float(len(rows) * METRES_PER_PIXEL ** 2)


def synthetic_sequence(seed: int) -> Sequence:
    rng = np.random.default_rng(seed)
    shape_name, polygon, scale, aspect = random_polygon(rng)
    half_box = (polygon.max(0) - polygon.min(0)) / 2
    pcom = rng.uniform(-0.5, 0.5, 2) * half_box
    pose = np.array([*rng.uniform(-0.12, 0.12, 2), rng.uniform(-np.pi, np.pi)])
    num_pushes = int(rng.integers(3, 9))
    poses, actions, contacts, normals = [pose.copy()], [], [], []
    for _ in range(num_pushes):
        edge = int(rng.integers(len(polygon)))
        a, b = polygon[edge], polygon[(edge + 1) % len(polygon)]
        contact_obj = a + rng.uniform(0.2, 0.8) * (b - a)
        normal_obj = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)  # outward for CCW
        contact = rotate(pose[2], contact_obj) + pose[:2]
        normal = rotate(pose[2], normal_obj)
        direction = rotate(rng.uniform(-0.3, 0.3), -normal)
        start = contact - direction * (PUSHER_RADIUS + 0.005)
        travel = PUSH_LENGTH - 0.005  # pusher travel after the contact
        pcom_world = rotate(pose[2], pcom) + pose[:2]
        lever = contact - pcom_world
        dtheta = 0.8 * travel * (lever[0] * direction[1] - lever[1] * direction[0]) / (lever @ lever + 0.02 ** 2)
        new_pcom = pcom_world + 0.8 * travel * direction
        pose = np.array([*(new_pcom + rotate(dtheta, pose[:2] - pcom_world)), wrap_angle(pose[2] + dtheta)])
        poses.append(pose.copy())
        actions.append(np.concatenate([start, start + direction * PUSH_LENGTH]))
        contacts.append(contact)
        normals.append(normal)
    poses = np.array(poses)
    masks = np.stack([rasterise(rotate(p[2], polygon) + p[:2]) for p in poses])
    vcom_area = [mask_vcom_area(m) for m in masks]
    return Sequence(
        mask=masks, vcom=np.array([v for v, _ in vcom_area]), area=np.array([a for _, a in vcom_area]),
        tracked_yaw=poses[:, 2] + rng.normal(0, 0.01, len(poses)), gt_pose=poses,
        action=np.array(actions), contact_point=np.array(contacts), normal=np.array(normals),
        in_contact=np.ones(num_pushes, bool), travel_before_contact=np.full(num_pushes, 0.005),
        shape_name=shape_name, scale=scale, aspect=aspect, pcom_offset=pcom, friction=0.5, seed=seed)


def write_synthetic_dataset(root, num_sequences: int, seed: int = 0, shard_size: int = 16) -> DatasetWriter:
    """Write `num_sequences` stand-in sequences (sequence i has seed `seed * 100003 + i`)."""
    with DatasetWriter(root, synthetic_metadata(seed), shard_size=shard_size) as writer:
        for i in range(num_sequences):
            writer.append(synthetic_sequence(seed * 100003 + i))
    return writer
