"""Pinhole camera model mapping between image pixels and horizontal planes of `table`.

Perception sees only what a real camera driver would give it: the intrinsics of a
`sensor_msgs/CameraInfo` (K, width, height) and the pose of the camera's optical frame
in `table` (REP 103 optical frame: z forward, x right in the image, y down in the image).

Pixel convention: that of ROS CameraInfo and OpenCV, the centre of pixel (column i,
row j) is at (u, v) = (i, j), so a camera centred on the image has cx = (width - 1) / 2
(what push_sim publishes). Everything in this package (centroids, contours, warps,
rasterisation) uses it, so K from any ROS camera driver can be used unchanged.

Every projection goes through a plane z = plane_z of `table`: the masks we see are of
the object's top face, which lies at the object's thickness above the table top.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from push_common.workspace import OBJECT_THICKNESS

#: Height of the objects' top face, the plane pixels are mapped to (docs/contracts.md).
DEFAULT_PLANE_Z = OBJECT_THICKNESS


def quaternion_to_matrix(quaternion_xyzw) -> np.ndarray:
    """Rotation matrix of a unit quaternion given as (x, y, z, w)."""
    q = np.asarray(quaternion_xyzw, dtype=float).reshape(-1)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError(f"quaternion_xyzw must be 4 finite numbers (x, y, z, w), got {q!r}")
    norm = np.linalg.norm(q)
    if not 0.9 < norm < 1.1:
        raise ValueError(f"quaternion_xyzw must have unit norm (0.9..1.1 accepted), got norm {norm:.3f}")
    x, y, z, w = q / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _as_points(name: str, points) -> np.ndarray:
    """Validate an (N, 2) or (2,) array of finite coordinates; return it as (N, 2) float."""
    array = np.asarray(points, dtype=float)
    if array.ndim == 1 and array.shape == (2,):
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2) or (2,), got {np.shape(points)}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def apply_homography(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map (N, 2) points by a 3x3 homography (dehomogenised)."""
    homogeneous = points @ matrix[:, :2].T + matrix[:, 2]
    return homogeneous[:, :2] / homogeneous[:, 2:3]


@dataclass(frozen=True)
class CameraModel:
    """Pinhole camera: intrinsics K (3x3), image size, and optical-frame pose in `table`.

    `position` is the optical centre in `table` (metres); `quaternion_xyzw` rotates
    optical-frame vectors into `table`.
    """

    K: np.ndarray
    width: int
    height: int
    position: np.ndarray
    quaternion_xyzw: np.ndarray

    def __post_init__(self):
        K = np.asarray(self.K, dtype=float)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise ValueError(f"K must be a finite 3x3 matrix, got shape {K.shape}")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ValueError(f"K focal lengths fx, fy must be > 0, got {K[0, 0]}, {K[1, 1]}")
        if not np.allclose(K[2], [0.0, 0.0, 1.0]):
            raise ValueError(f"K last row must be [0, 0, 1], got {K[2].tolist()}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if int(value) != value or int(value) < 1:
                raise ValueError(f"{name} must be a positive integer number of pixels, got {value!r}")
        position = np.asarray(self.position, dtype=float).reshape(-1)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ValueError(f"position must be 3 finite numbers (x, y, z) in table, got {self.position!r}")
        rotation = quaternion_to_matrix(self.quaternion_xyzw)
        # Frozen dataclass: store normalised copies through object.__setattr__.
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quaternion_xyzw", np.asarray(self.quaternion_xyzw, dtype=float))
        object.__setattr__(self, "rotation", rotation)  # optical -> table
        # plane_z -> (pixel_from_table, table_from_pixel) homographies, read-only: the
        # planner warps and crops masks with them several times a decision.
        object.__setattr__(self, "_homographies", {})

    @classmethod
    def from_camera_info(cls, k_flat9, width, height, position, quaternion_xyzw) -> "CameraModel":
        """Build from CameraInfo's row-major `k` (9 numbers), size, and the camera pose."""
        k = np.asarray(k_flat9, dtype=float).reshape(-1)
        if k.shape != (9,):
            raise ValueError(f"k_flat9 must hold 9 numbers (row-major K), got {k.shape[0]}")
        return cls(k.reshape(3, 3), width, height, position, quaternion_xyzw)

    def check_image_shape(self, name: str, image: np.ndarray) -> None:
        """Raise if `image` is not height x width (first two dimensions)."""
        if np.ndim(image) < 2 or tuple(np.shape(image)[:2]) != (self.height, self.width):
            raise ValueError(
                f"{name} must be {self.height}x{self.width} (height x width of the camera), "
                f"got shape {np.shape(image)}")

    def _plane_homographies(self, plane_z: float):
        """(pixel_from_table, table_from_pixel or None if edge-on) of plane z = plane_z,
        computed once per plane and read-only."""
        plane_z = float(plane_z)
        cached = self._homographies.get(plane_z)
        if cached is None:
            # Table point (x, y, plane_z) in the optical frame: R^T (p - t).
            r_t = self.rotation.T
            offset = r_t @ (np.array([0.0, 0.0, plane_z]) - self.position)
            camera_from_plane = np.column_stack([r_t[:, 0], r_t[:, 1], offset])
            forward = self.K @ camera_from_plane
            inverse = np.linalg.inv(forward) if abs(np.linalg.det(forward)) >= 1e-12 else None
            for matrix in (forward, inverse):
                if matrix is not None:
                    matrix.flags.writeable = False
            cached = self._homographies[plane_z] = (forward, inverse)
        return cached

    def pixel_from_table_homography(self, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
        """3x3 homography mapping (x, y, 1) on plane z = plane_z to pixel (u, v, 1)
        (read-only: copy it to change it)."""
        return self._plane_homographies(plane_z)[0]

    def table_from_pixel_homography(self, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
        """3x3 homography mapping pixel (u, v, 1) to (x, y, 1) on plane z = plane_z
        (read-only: copy it to change it)."""
        inverse = self._plane_homographies(plane_z)[1]
        if inverse is None:
            raise ValueError(f"plane_z={plane_z} is seen edge-on by the camera (no 1:1 mapping)")
        return inverse

    def table_to_pixel(self, xy, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
        """Project (N, 2) table points on plane z = plane_z to (N, 2) pixel coordinates."""
        points = _as_points("xy", xy)
        return apply_homography(self.pixel_from_table_homography(plane_z), points)

    def pixel_to_table(self, uv, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
        """Intersect the rays through (N, 2) pixels with plane z = plane_z; (N, 2) x, y."""
        pixels = _as_points("uv", uv)
        rays = np.column_stack([pixels, np.ones(len(pixels))]) @ np.linalg.inv(self.K).T
        rays_table = rays @ self.rotation.T
        dz = rays_table[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = (plane_z - self.position[2]) / dz
        if np.any(~np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(f"some pixel rays do not meet plane z={plane_z} in front of the camera")
        return self.position[:2] + scale[:, None] * rays_table[:, :2]

    def pixel_area_m2(self, uv, plane_z: float = DEFAULT_PLANE_Z) -> np.ndarray:
        """Area on plane z = plane_z covered by one pixel at each (N, 2) pixel position.

        The Jacobian determinant of the pixel -> plane homography H is det(H) / w^3,
        with w the homogeneous coordinate; constant for a camera looking straight down.
        """
        pixels = _as_points("uv", uv)
        matrix = self.table_from_pixel_homography(plane_z)
        w = pixels @ matrix[2, :2] + matrix[2, 2]
        return np.abs(np.linalg.det(matrix) / w ** 3)


def overhead_camera(width: int, height: int | None = None, view_width_m: float = 0.6,
                    camera_z: float = 1.0) -> CameraModel:
    """An ideal camera straight above the table centre whose image width spans
    `view_width_m` metres on the table top (z = 0); square pixels; cx, cy at the image
    centre. Rows run along -y, columns along +x (docs/contracts.md). For tests and tools.
    """
    height = width if height is None else height
    if view_width_m <= 0:
        raise ValueError(f"view_width_m must be > 0 metres, got {view_width_m}")
    if camera_z <= 0:
        raise ValueError(f"camera_z must be > 0 metres above the table, got {camera_z}")
    focal = width / 2.0 / (view_width_m / 2.0 / camera_z)
    K = np.array([[focal, 0.0, (width - 1) / 2.0], [0.0, focal, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
    # Optical x = +x table, optical y = -y table, optical z = -z table: 180 deg about x.
    return CameraModel(K, width, height, np.array([0.0, 0.0, camera_z]), np.array([1.0, 0.0, 0.0, 0.0]))
