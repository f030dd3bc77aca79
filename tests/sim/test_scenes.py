"""Random scenes: PCOM offsets drawn from their valid region, for any polygon."""
from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from push_sim import scenes, shapes


@pytest.mark.parametrize("name", sorted(shapes.ALL_SHAPES))
def test_pcom_offsets_lie_in_the_valid_region(name):
    polygon = shapes.get_shape(name)
    outline = Polygon(polygon)
    low, high = polygon.min(axis=0), polygon.max(axis=0)
    centre, half = (low + high) / 2, (high - low) / 4
    rng = np.random.default_rng(0)
    for _ in range(100):
        offset = np.array(scenes.random_pcom_offset(polygon, rng))
        assert outline.contains(Point(offset))
        assert outline.exterior.distance(Point(offset)) >= scenes.PCOM_MIN_EDGE_DISTANCE - 1e-9
        assert np.all(np.abs(offset - centre) <= half + 1e-12)


def test_thin_shapes_get_a_uniform_density_not_a_fallback():
    # object2 (a U): its valid region is ~6 % of the half bounding box, where rejection
    # sampling from the box gave up and returned the centre; now draws cover the region.
    polygon = shapes.get_shape("object2")
    region = scenes.pcom_region(polygon)
    assert 0 < region.area < 0.1 * np.prod(np.ptp(polygon, axis=0) / 2)
    rng = np.random.default_rng(1)
    points = np.array([scenes.random_pcom_offset(polygon, rng) for _ in range(4000)])
    assert not np.any(np.all(points == 0.0, axis=1))
    # Uniform: the share of draws in each half of the region matches its share of the area.
    x_split = region.centroid.x
    left = region.intersection(Polygon([(-1, -1), (x_split, -1), (x_split, 1), (-1, 1)])).area / region.area
    assert abs(np.mean(points[:, 0] < x_split) - left) < 0.03


def test_a_polygon_without_a_valid_region_is_refused():
    sliver = [(0.0, 0.0), (0.06, 0.0), (0.06, 0.008), (0.0, 0.008)]   # 8 mm wide: no point 6 mm inside
    with pytest.raises(ValueError, match="nowhere to put a PCOM"):
        scenes.random_pcom_offset(sliver, np.random.default_rng(0))


def test_draws_are_deterministic_per_generator():
    polygon = shapes.get_shape("dev_hook")
    first = [scenes.random_pcom_offset(polygon, np.random.default_rng(7)) for _ in range(3)]
    assert first[0] == first[1] == first[2]
