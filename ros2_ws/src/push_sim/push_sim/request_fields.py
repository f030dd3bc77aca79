"""How the sim's ROS requests (ResetScene, ExecutePush) map onto PushWorld's arguments.

A message field cannot be left out, so 0 stands for "the simulator's default" in the
optional numeric fields (friction, speed, scale, aspect). Anything else is passed on
and checked: NaN, infinities and negative values are refused with the field's name,
never read as "use the default". The world then checks each value's range.
"""
from __future__ import annotations

import math

YAW_LIMIT = 2 * math.pi      # rad: a yaw beyond one turn either way is a unit mistake, not an angle


def zero_means_default(name: str, value: float, unit: str = ''):
    """None for exactly 0 (the default), else the value; ValueError naming `name` for a
    value that is not a finite positive number."""
    value = float(value)
    if value == 0.0:
        return None
    if not math.isfinite(value) or value < 0:
        raise ValueError(f'{name}: {value}{unit}, must be a finite number > 0 (or 0 for the default)')
    return value


def check_yaw(name: str, yaw: float) -> float:
    yaw = float(yaw)
    if not (math.isfinite(yaw) and abs(yaw) <= YAW_LIMIT):
        raise ValueError(f'{name}: {yaw!r} rad, must be a finite angle in [-2 pi, 2 pi]')
    return yaw


def check_seed(seed: int) -> int:
    if int(seed) < 0:
        raise ValueError(f'seed: {seed}, must be a non-negative integer')
    return int(seed)
