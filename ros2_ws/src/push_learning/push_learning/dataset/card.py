"""The dataset card: what a collected dataset holds, written next to it as CARD.md.

Counts, the shape mix, and statistics of the actions and of what they did, so a reader
can tell whether the pushes cover what stage 2 needs (rotating pushes near corners and
edges, translating pushes through the middle).
"""
import collections
import json
import math
import pathlib

import numpy as np

from push_learning.dataset.format import DatasetReader

CARD_FILE = 'CARD.md'


def _wrap(angles):
    return (np.asarray(angles) + np.pi) % (2 * np.pi) - np.pi


def dataset_statistics(reader):
    """Plain-python statistics of a dataset (see module docstring)."""
    shapes = collections.Counter()
    lengths, lever, moved, turned, gaps, pcom = [], [], [], [], [], []
    pushes_per_sequence = collections.Counter()
    for sequence in reader:
        shapes[sequence.shape_name] += 1
        pushes_per_sequence[sequence.num_pushes] += 1
        pcom.append(np.hypot(*sequence.pcom_offset))
        action = np.asarray(sequence.action)
        start, end = action[:, :2], action[:, 2:]
        direction = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
        lengths.extend(np.linalg.norm(end - start, axis=1))
        # Lever arm of the push line about the VCOM: ~0 translates, large rotates.
        offset = sequence.vcom[:-1] - start
        lever.extend(np.abs(offset[:, 0] * direction[:, 1] - offset[:, 1] * direction[:, 0]))
        delta = np.diff(sequence.gt_pose, axis=0)
        moved.extend(np.hypot(delta[:, 0], delta[:, 1]))
        turned.extend(np.abs(_wrap(delta[:, 2])))
        gaps.extend(sequence.travel_before_contact)

    def summary(values, scale=1.0):
        values = np.asarray(values, dtype=float) * scale
        if values.size == 0:
            return {}
        q = np.percentile(values, [10, 50, 90])
        return {'mean': float(values.mean()), 'p10': float(q[0]), 'median': float(q[1]), 'p90': float(q[2])}

    return {
        'sequences': len(reader),
        'pushes': int(sum(k * v for k, v in pushes_per_sequence.items())),
        'pushes_per_sequence': dict(sorted(pushes_per_sequence.items())),
        'shapes': dict(sorted(shapes.items())),
        'push_length_mm': summary(lengths, 1e3),
        'lever_arm_about_vcom_mm': summary(lever, 1e3),
        'travel_before_contact_mm': summary(gaps, 1e3),
        'translation_per_push_mm': summary(moved, 1e3),
        'rotation_per_push_deg': summary(turned, 180 / math.pi),
        'pcom_offset_from_vcom_mm': summary(pcom, 1e3),
    }


def randomisation_lines(ranges):
    """The card's domain-randomisation section: the ranges drawn from per sequence."""
    if not ranges:
        return ['Domain randomisation: none (one world, as in the paper).', '']
    return ['## Domain randomisation', '', 'Drawn per sequence (push_learning.dataset.randomisation):', '',
            '| factor | range |', '| --- | --- |',
            *[f'| {name} | {low:g} to {high:g} |' for name, (low, high) in ranges.items()], '']


def write_dataset_card(root):
    """Compute the statistics of the dataset at `root` and write CARD.md (and card.json)."""
    root = pathlib.Path(root)
    reader = DatasetReader(root)
    stats = dataset_statistics(reader)
    metadata = json.loads((root / 'metadata.json').read_text())
    (root / 'card.json').write_text(json.dumps(stats, indent=2))
    lines = [
        f'# Dataset card: {root.name}', '',
        f'- sequences: {stats["sequences"]}, pushes: {stats["pushes"]}',
        f'- seed: {metadata.get("seed")}, code version: {metadata.get("code_version")}',
        f'- image: {metadata["image_shape"][1]} x {metadata["image_shape"][0]} px',
        f'- pushes per sequence: {stats["pushes_per_sequence"]}', '',
        *randomisation_lines(metadata.get('collection', {}).get('randomisation')),
        '## Shape mix', '', '| shape | sequences |', '| --- | --- |',
        *[f'| {name} | {count} |' for name, count in stats['shapes'].items()], '',
        '## Actions and their effect', '', '| quantity | mean | p10 | median | p90 |',
        '| --- | --- | --- | --- | --- |',
    ]
    for key in ('push_length_mm', 'lever_arm_about_vcom_mm', 'travel_before_contact_mm',
                'translation_per_push_mm', 'rotation_per_push_deg', 'pcom_offset_from_vcom_mm'):
        s = stats[key]
        if s:
            lines.append(f'| {key} | {s["mean"]:.2f} | {s["p10"]:.2f} | {s["median"]:.2f} | {s["p90"]:.2f} |')
    path = root / CARD_FILE
    path.write_text('\n'.join(lines) + '\n')
    return path
