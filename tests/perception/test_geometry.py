import numpy as np
import pytest
from shapely.geometry import LineString, Point

from push_perception.geometry import (closest_points_on_segments, cyclic_next, cyclic_previous,
                                     squared_distance_to_segments)


@pytest.mark.parametrize("shape, segments, max_elements", [((40, 2), 7, 1 << 20), ((3, 25, 2), 30, 64),
                                                           ((200, 2), 50, 1)])
def test_squared_distance_is_exactly_closest_points_first_output(shape, segments, max_elements):
    # Registration and the planner use the cheaper function where only the distance is
    # needed; it must give the very same numbers (bit for bit), whatever the chunking.
    rng = np.random.default_rng(segments)
    points = rng.normal(size=shape)
    starts, vectors = rng.normal(size=(segments, 2)), rng.normal(size=(segments, 2))
    vectors[0] = 0.0                                   # a degenerate (point) segment
    expected = closest_points_on_segments(points, starts, vectors)[0]
    got = squared_distance_to_segments(points, starts, vectors, max_elements=max_elements)
    assert got.shape == shape[:-1]
    assert np.array_equal(got, expected)
    assert np.array_equal(got, closest_points_on_segments(points, starts, vectors, max_elements=max_elements)[0])


def test_squared_distance_matches_shapely():
    rng = np.random.default_rng(1)
    points, starts, vectors = rng.normal(size=(30, 2)), rng.normal(size=(6, 2)), rng.normal(size=(6, 2))
    lines = [LineString([s, s + v]) for s, v in zip(starts, vectors)]
    expected = [min(line.distance(Point(p)) for line in lines) ** 2 for p in points]
    assert squared_distance_to_segments(points, starts, vectors) == pytest.approx(expected, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("distance", [0.004, -0.004, 0.0076, -0.0076])
def test_offset_polygon_matches_shapely_mitre_buffer(distance):
    """Every edge moves `distance` outward (inward if negative); corners as a mitre join
    limited to 4 x |distance| (shapely's mitre_limit), on an object-sized outline with
    a concave corner, in either orientation."""
    from shapely.geometry import Polygon
    from push_perception.geometry import offset_polygon
    outline = np.array([[0.0, 0.0], [0.06, 0.0], [0.06, 0.04], [0.03, 0.03], [0.0, 0.04]])
    expected = Polygon(outline).buffer(distance, join_style=2, mitre_limit=4.0)
    for polygon in (outline, outline[::-1]):
        got = Polygon(offset_polygon(polygon, distance))
        assert got.is_valid
        assert got.symmetric_difference(expected).area < 1e-3 * expected.area
    assert np.array_equal(offset_polygon(outline, 0.0), outline)


def test_offset_polygon_keeps_a_sharp_corner_within_the_mitre_limit():
    from push_perception.geometry import offset_polygon
    needle = np.array([[0.0, 0.0], [0.05, 0.0], [0.025, 0.002]])
    moved = offset_polygon(needle, 0.001)
    assert np.all(np.linalg.norm(moved - needle, axis=1) <= 4 * 0.001 + 1e-12)


def test_cyclic_next_and_previous_are_np_roll_along_the_first_axis():
    rng = np.random.default_rng(3)
    for values in (rng.normal(size=7), rng.normal(size=(12, 2)), rng.normal(size=(1, 2))):
        assert np.array_equal(cyclic_next(values), np.roll(values, -1, axis=0))
        assert np.array_equal(cyclic_previous(values), np.roll(values, 1, axis=0))
