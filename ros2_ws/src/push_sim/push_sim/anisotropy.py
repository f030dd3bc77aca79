"""How much Bullet's friction depends on the object's yaw: ``python -m push_sim.anisotropy``.

Bullet approximates the friction cone by a pyramid, so sliding can be easier in some
directions than others relative to the world axes. The same push, expressed in the
object frame, is applied with the object at yaw 0 and at yaw 45 degrees; with isotropic
friction the outcomes (displacement in the object frame, rotation) would be identical.
"""

from __future__ import annotations

import math
from typing import Dict, Optional

import numpy as np

from .world import PushWorld, WorldConfig


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _push_in_object_frame(world: PushWorld, shape: str, yaw: float, offset: float,
                          length: float):
    """Spawn at the table centre with ``yaw``, push along the object's +x through a
    point ``offset`` to the side of the VCOM (PCOM = VCOM); return the displacement in
    the object's initial frame and the rotation."""
    spawn = world.reset(shape, pose=(0.0, 0.0, yaw))
    xmin = spawn.polygon[:, 0].min()
    r = _rot(yaw)
    start_obj = np.array([xmin - world.config.pusher_radius - 0.005, offset])
    start = r @ start_obj
    end = r @ (start_obj + np.array([length, 0.0]))
    result = world.push(start, end)
    disp = r.T @ (np.array(result.pose[:2]) - np.array(spawn.pose[:2]))
    dyaw = math.remainder(result.pose[2] - yaw, 2 * math.pi)
    return disp, dyaw


def measure_anisotropy(shape: str = "trapezoid", offset: float = 0.0, length: float = 0.03,
                       config: Optional[WorldConfig] = None) -> Dict[str, float]:
    """The same object-frame push at yaw 0 and yaw 45 degrees.

    Returns displacements along the push (m), lateral drift (m) and rotations (deg) for
    both, and their differences (``d_*``, yaw 45 minus yaw 0).
    """
    with PushWorld(config) as world:
        d0, r0 = _push_in_object_frame(world, shape, 0.0, offset, length)
        d45, r45 = _push_in_object_frame(world, shape, math.radians(45.0), offset, length)
    return {
        "along_0": d0[0], "along_45": d45[0], "d_along": d45[0] - d0[0],
        "lateral_0": d0[1], "lateral_45": d45[1], "d_lateral": d45[1] - d0[1],
        "rot_0_deg": math.degrees(r0), "rot_45_deg": math.degrees(r45),
        "d_rot_deg": math.degrees(r45 - r0),
    }


# (shape, push offset from VCOM [m]): a centred and an off-centre push, a concave shape, a novel shape.
CASES = (("trapezoid", 0.0), ("trapezoid", 0.01), ("l_shape", 0.0), ("object5", 0.015))


def main() -> None:
    for shape, offset in CASES:
        m = measure_anisotropy(shape, offset)
        print(f"{shape:10s} offset {offset * 100:4.1f} cm | along 0/45 deg: "
              f"{m['along_0'] * 1e3:6.2f}/{m['along_45'] * 1e3:6.2f} mm "
              f"(diff {m['d_along'] * 1e3:+.2f}) | lateral {m['lateral_0'] * 1e3:+.2f}/"
              f"{m['lateral_45'] * 1e3:+.2f} mm | rotation {m['rot_0_deg']:+.2f}/"
              f"{m['rot_45_deg']:+.2f} deg (diff {m['d_rot_deg']:+.2f})")


if __name__ == "__main__":
    main()
