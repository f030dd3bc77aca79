"""Shape library: the shipped sets, validation, scaling and convex decomposition."""

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import Polygon

from push_sim import shapes


def test_sets_sizes_and_disjoint():
    assert len(shapes.TRAINING_SHAPES) == 9
    assert len(shapes.NOVEL_SHAPES) == 7
    assert len(shapes.DEV_SHAPES) == 7
    assert not set(shapes.TRAINING_SHAPES) & set(shapes.NOVEL_SHAPES)
    assert not set(shapes.DEV_SHAPES) & (set(shapes.TRAINING_SHAPES) | set(shapes.NOVEL_SHAPES))
    polys = list(shapes.ALL_SHAPES.values())
    for i, a in enumerate(polys):
        for b in polys[i + 1:]:
            pa, pb = Polygon(a), Polygon(b)
            assert pa.symmetric_difference(pb).area > 1e-4  # genuinely different


@pytest.mark.parametrize("name", sorted(shapes.ALL_SHAPES))
def test_shape_valid_ccw_centred(name):
    poly = shapes.get_shape(name)
    shapes.validate_polygon(poly)
    assert shapes.polygon_area(poly) > 0  # counter-clockwise
    np.testing.assert_allclose(shapes.polygon_centroid(poly), 0.0, atol=1e-12)


def test_novel_areas_span_14_to_60_cm2():
    areas = [Polygon(p).area * 1e4 for p in shapes.NOVEL_SHAPES.values()]
    assert all(13.5 <= a <= 60.5 for a in areas)
    assert min(areas) < 15 and max(areas) > 55
    train = [Polygon(p).area * 1e4 for p in shapes.TRAINING_SHAPES.values()]
    assert all(10 <= a <= 60 for a in train)


@pytest.mark.parametrize("name", sorted(shapes.ALL_SHAPES))
def test_no_rotational_symmetry(name):
    poly = Polygon(shapes.get_shape(name))
    for angle in range(10, 351, 5):
        rot = affinity.rotate(poly, angle, origin=(0, 0))
        iou = poly.intersection(rot).area / poly.union(rot).area
        assert iou < 0.95, f"{name} looks the same rotated by {angle} deg (IoU {iou:.3f})"


def test_both_convex_and_non_convex_shipped():
    n_pieces = [len(shapes.convex_decomposition(p)) for p in shapes.ALL_SHAPES.values()]
    assert 1 in n_pieces and max(n_pieces) > 1


def _random_star(rng, k):
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.01, 0.05, k)
    return np.c_[radii * np.cos(angles), radii * np.sin(angles)]


def _check_tiling(poly):
    pieces = shapes.convex_decomposition(poly)
    total = Polygon(poly)
    union = Polygon()
    for piece in pieces:
        p = Polygon(piece)
        assert p.is_valid and shapes.polygon_area(piece) > 0
        assert abs(p.convex_hull.area - p.area) < 1e-12, "piece is not convex"
        union = union.union(p)
    assert abs(sum(Polygon(q).area for q in pieces) - total.area) < 1e-10  # no overlap
    assert total.symmetric_difference(union).area < 1e-10                 # full cover


@pytest.mark.parametrize("name", sorted(shapes.ALL_SHAPES))
def test_convex_decomposition_of_shipped(name):
    _check_tiling(shapes.get_shape(name))


def test_convex_decomposition_of_random_polygons_and_cw_input():
    rng = np.random.default_rng(3)
    for k in range(3, 25):
        _check_tiling(_random_star(rng, k))
    # Clockwise input with a collinear vertex still works.
    poly = np.array([(0, 0), (0, 0.05), (0.02, 0.05), (0.02, 0.02), (0.05, 0.02),
                     (0.05, 0.0), (0.03, 0.0)])
    _check_tiling(poly)


def test_scaled_area_aspect_and_centre():
    poly = shapes.get_shape("l_shape")
    out = shapes.scaled(poly, 1.2, 2.0)
    assert Polygon(out).area == pytest.approx(Polygon(poly).area * 1.44)
    ext0, ext1 = np.ptp(poly, axis=0), np.ptp(out, axis=0)
    assert ext1[0] / ext0[0] == pytest.approx(1.2 * np.sqrt(2))
    assert ext1[1] / ext0[1] == pytest.approx(1.2 / np.sqrt(2))
    np.testing.assert_allclose(shapes.polygon_centroid(out), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="scale"):
        shapes.scaled(poly, 0.0)
    with pytest.raises(ValueError, match="aspect"):
        shapes.scaled(poly, 1.0, -1.0)


@pytest.mark.parametrize("poly, message", [
    ([(0, 0), (0.05, 0)], "at least 3"),
    ([(0, 0), (0.05, 0.05), (0.05, 0), (0, 0.05)], "self-intersection"),
    ([(0, 0), (0.01, 0), (0, 0.01)], r"area .* \[4, 200\] cm\^2"),
    ([(0, 0), (0.3, 0), (0.3, 0.3), (0, 0.3)], r"area .* \[4, 200\] cm\^2"),
    ([(0, 0), (0.25, 0), (0.25, 0.005), (0, 0.005)], "extent"),
    ([(0, 0), (np.nan, 0), (0, 0.05)], "finite"),
])
def test_validate_polygon_errors(poly, message):
    with pytest.raises(ValueError, match=message):
        shapes.validate_polygon(poly)


def test_unknown_shape_lists_allowed():
    with pytest.raises(ValueError, match="allowed"):
        shapes.get_shape("nope")
