import time

import numpy as np
import pytest
from shapely.geometry import Point, Polygon
from shapely.ops import nearest_points

from push_perception.contacts import contact_features

import synthetic

RADIUS = 0.005


def _brute_force(polygon, start, end, radius=RADIUS, samples=400):
    """First contact by sampling the path and bisecting on shapely distances."""
    shape = Polygon(polygon)
    direction = (end - start) / np.linalg.norm(end - start)
    reach = np.linalg.norm(end - start) + 0.1  # look past the end, like the ray
    gaps = np.array([shape.distance(Point(start + t * direction)) - radius
                     for t in np.linspace(0.0, reach, samples)])
    hits = np.flatnonzero(gaps <= 0)
    if len(hits) == 0:
        return None
    low, high = reach * (hits[0] - 1) / (samples - 1), reach * hits[0] / (samples - 1)
    for _ in range(50):
        middle = 0.5 * (low + high)
        if shape.distance(Point(start + middle * direction)) - radius > 0:
            low = middle
        else:
            high = middle
    centre = start + high * direction
    point = np.array(nearest_points(shape.exterior, Point(centre))[0].coords[0])
    normal = (centre - point) / np.linalg.norm(centre - point)
    return high, point, normal


def _random_pushes(rng, count):
    angle = rng.uniform(0, 2 * np.pi, count)
    starts = 0.08 * np.column_stack([np.cos(angle), np.sin(angle)])
    heading = angle + np.pi + rng.uniform(-0.5, 0.5, count)
    ends = starts + rng.uniform(0.02, 0.06, (count, 1)) * np.column_stack([np.cos(heading), np.sin(heading)])
    return starts, ends


def test_matches_a_shapely_brute_force_reference():
    rng = np.random.default_rng(3)
    checked = vertex_contacts = 0
    for _ in range(6):
        polygon = synthetic.random_shape(rng)
        starts, ends = _random_pushes(rng, 20)
        result = contact_features(polygon, starts, ends)
        for index in range(len(starts)):
            reference = _brute_force(polygon, starts[index], ends[index])
            if reference is None:
                assert not np.isfinite(result.distance[index]) and not result.in_contact[index]
                continue
            distance, point, normal = reference
            assert result.distance[index] == pytest.approx(distance, abs=1e-6)
            assert np.linalg.norm(result.point[index] - point) < 2e-4
            angle = np.rad2deg(np.arccos(np.clip(result.normal[index] @ normal, -1, 1)))
            assert angle < 0.5
            assert result.in_contact[index] == (distance <= np.linalg.norm(ends[index] - starts[index]))
            vertex_contacts += np.min(np.linalg.norm(polygon - point, axis=1)) < 1e-9
            checked += 1
    assert checked > 80 and vertex_contacts > 3  # both contact kinds were exercised


def test_edge_and_vertex_contacts_of_a_square():
    square = 0.02 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    starts = np.array([[-0.05, 0.0], [-0.05, 0.02 + 0.003], [0.0, 0.05], [-0.05, 0.1]])
    ends = starts + np.array([[0.025, 0.0], [0.025, 0.0], [0.0, -0.025], [0.025, 0.0]])
    result = contact_features(square[::-1], starts, ends)  # clockwise input is accepted
    np.testing.assert_allclose(result.distance[:3], [0.025, 0.03 - 0.004, 0.025], atol=1e-12)
    np.testing.assert_allclose(result.point[0], [-0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(result.normal[0], [-1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(result.point[1], [-0.02, 0.02], atol=1e-12)  # the corner
    np.testing.assert_allclose(result.normal[1], [-0.8, 0.6], atol=1e-12)
    np.testing.assert_allclose(result.normal[2], [0.0, 1.0], atol=1e-12)
    assert result.in_contact.tolist() == [True, False, True, False]  # the 2nd stops 1 mm short
    assert np.isinf(result.distance[3]) and np.all(np.isnan(result.point[3]))
    np.testing.assert_allclose(result.travel_before_contact[1:2], [0.025])


def test_a_start_overlapping_the_object_is_flagged():
    square = 0.02 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    result = contact_features(square, np.array([[-0.022, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [0.02, 0.0]]))
    assert result.overlapping_start.tolist() == [True, True]
    assert np.all(result.distance == 0) and np.all(result.in_contact)
    np.testing.assert_allclose(result.point[0], [-0.02, 0.0])


def test_a_batch_gives_each_push_what_it_gets_alone():
    # Only starts near the polygon's bounding box take the overlap test: a batch that
    # mixes far, near and overlapping starts must give every row its own answer.
    rng = np.random.default_rng(5)
    polygon = synthetic.random_shape(rng)
    starts = np.vstack([rng.uniform(-0.3, 0.3, (30, 2)), rng.uniform(-0.03, 0.03, (30, 2)),
                        polygon[:4] + 0.004])
    ends = starts + rng.uniform(-0.05, 0.05, starts.shape)
    batch = contact_features(polygon, starts, ends)
    assert batch.overlapping_start.any() and not batch.overlapping_start.all()
    for index in range(len(starts)):
        alone = contact_features(polygon, starts[index:index + 1], ends[index:index + 1])
        for field in ("in_contact", "point", "normal", "distance", "overlapping_start", "length"):
            np.testing.assert_array_equal(getattr(batch, field)[index], getattr(alone, field)[0], err_msg=field)


def test_five_hundred_pushes_are_fast():
    rng = np.random.default_rng(0)
    angles = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    polygon = np.column_stack([0.04 * np.cos(angles), 0.025 * np.sin(angles)])
    starts, ends = _random_pushes(rng, 500)
    contact_features(polygon, starts, ends)
    times = []
    for _ in range(10):
        begin = time.perf_counter()
        contact_features(polygon, starts, ends)
        times.append(time.perf_counter() - begin)
    # The budget is 5 ms (benchmark.py); a loaded CI machine gets 4x slack.
    assert np.median(times) < 0.020


@pytest.mark.parametrize("kwargs, field", [
    (dict(polygon=np.zeros((2, 2))), "polygon"),
    (dict(starts=np.zeros((3, 3))), "starts"),
    (dict(ends=np.zeros((2, 2))), "ends"),
    (dict(pusher_radius=0.0), "pusher_radius"),
    (dict(ends=np.zeros((1, 2))), "length"),
])
def test_bad_arguments_name_the_field(kwargs, field):
    arguments = dict(polygon=synthetic.disc((0, 0), 0.03, 6), starts=np.zeros((1, 2)) + 0.1,
                     ends=np.zeros((1, 2)) + 0.12)
    if "ends" in kwargs and kwargs["ends"].shape == (1, 2):
        arguments["starts"] = np.zeros((1, 2))
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=field):
        contact_features(**arguments)
