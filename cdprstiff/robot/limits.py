"""The sizes and ranges a robot file may have, below everything else in ``robot``: the model
(``Robot.with_grid``), the validation and the YAML writer check against them.

Numbers must lie in physically sensible ranges (``LIMITS``), so that no field can overflow to
an infinity or a NaN; a grid has at least 2 and at most MAX_AXIS points per axis, at most
MAX_POINTS in all, and points that stay distinct numbers (MIN_SPACING, MIN_RELATIVE_SPACING).
"""

from __future__ import annotations

import math

MAX_DEPTH = 32  # YAML nesting: a robot file needs 4; deeper is an error, not a RecursionError

# Physically sensible magnitudes: inside them no field can overflow (k = EA / l with l >= 1e-9
# times the robot's size, squares of K entries, sums of t |w|) and nothing underflows to 0.
LIMITS = {
    "coordinate": 1e6,  # m: ground and platform points, grid extents
    "modulus": (1e-15, 1e15),  # E [Pa] and A [m^2], each
    "EA": (1e-15, 1e15),  # N
    "tension": 1e12,  # N
    "force": 1e12,  # N: force centre and radius
    "moment": 1e12,  # N m: moment centre and radius
    "angle": 1e3,  # rad: orientation, the phi axis (a few hundred turns)
}

MAX_AXIS = 10_000_000  # grid points per axis
MAX_POINTS = 2**36  # about 7e10 grid points, a 2 TB result file


MIN_SPACING = 1e-9  # m (rad for phi): grid points closer than a nanometre measure nothing
MIN_RELATIVE_SPACING = 1e-12  # of the largest coordinate: the points stay distinct numbers


def digits(value: int) -> int:
    """Decimal digits of an integer, without converting it to text (which Python refuses
    beyond ``sys.get_int_max_str_digits`` digits): exact to within one."""
    return max(1, math.ceil(abs(value).bit_length() * math.log10(2)))


def grid_spacing_problem(grid) -> tuple[str, str] | None:
    """(axis, what is wrong) for an axis of ``grid`` whose spacing (hi - lo) / (n - 1) is below
    MIN_SPACING or MIN_RELATIVE_SPACING of its largest coordinate (cell sizes that round to 0
    or points that coincide), or None."""
    for key in ("x", "y", "z", "phi"):
        bounds = getattr(grid, key)
        if bounds is None:
            continue
        lo, hi = bounds
        n = getattr(grid, f"n{key}")
        step = (hi - lo) / (n - 1)
        least = max(MIN_SPACING, MIN_RELATIVE_SPACING * max(abs(lo), abs(hi)))
        if not step >= least:
            unit = "rad" if key == "phi" else "m"
            return key, (
                f"the spacing of {n} points over [{lo:g}, {hi:g}] is {step:.3g} {unit}, below the least of "
                f"{least:.3g} {unit}; widen the range or use fewer points"
            )
    return None


def grid_size_problem(shape: tuple[int, ...]) -> str | None:
    """What is wrong with a grid of this shape (points per axis), or None."""
    if min(shape) < 2:
        return f"a grid needs at least 2 points per axis, got {min(shape)}"
    if max(shape) > MAX_AXIS:
        return f"at most {MAX_AXIS} points per axis, got {max(shape)}"
    if math.prod(shape) > MAX_POINTS:
        return f"at most {MAX_POINTS} grid points, got {' x '.join(map(str, shape))}"
    return None
