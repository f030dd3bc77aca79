import numpy as np
import pytest
from shapely.geometry import LineString, Point

from push_perception.geometry import closest_points_on_segments, squared_distance_to_segments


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
