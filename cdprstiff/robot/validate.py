"""The validation of a robot file: its YAML text in, the checked values of a ``Robot``'s
fields out (``robot_fields``), every problem a RobotFileError naming the file, the key and,
where YAML knows it, the line. It knows nothing of the robot model: ``schema.parse_robot``
and ``Robot.replace`` make the Robot of its fields.

Numbers must lie in physically sensible ranges (``limits.LIMITS``), so that no field can
overflow to an infinity or a NaN: coordinates within 1e6 m, E and A within [1e-15, 1e15],
tensions, forces and moments within 1e12.

The helpers a study file shares (``run.study_schema``) are public: ``Checker`` (the checks of
one value with the file, key and line), ``NAME_PATTERN``, ``closest_hint`` and the readers of
the sections a study file has too: ``read_cable``, ``read_tension``, ``read_force``,
``read_grid``.
"""

from __future__ import annotations

import math
import re
from itertools import pairwise
from typing import Any

from ..errors import RobotFileError
from .expr import ExpressionError, evaluate
from .limits import LIMITS, digits, grid_size_problem, grid_spacing_problem
from .lines import LineMap, load_yaml
from .parts import END_EFFECTOR, Cable, Grid

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]+$")  # robot, point and anchor names

# Defaults are the paper's (Birglen & Gouttefarde 2019, Sect. 4): normalised units.
DEFAULT_CABLE = {"E": 1.0, "A": 0.001}
DEFAULT_TENSION = {"min": 0.1, "max": 1.0}
DEFAULT_FORCE = {"radius": 0.1, "center": (0.0, 0.0)}
DEFAULT_MOMENT = {"radius": 0.0}  # centre 0: rigid bodies need only hold the force set by default
DEFAULT_GRID_N = 401  # planar grids (the paper's)
DEFAULT_GRID_N_3D = 41  # grids with a third axis (z, or phi): 41^3 = 68921 poses
DEFAULT_EXTENT = (-1.0, 1.0)  # m, every position axis

_TOP_KEYS = (
    "name",
    "description",
    "points",
    "platform",
    "cables",
    "cable",
    "tension",
    "force",
    "moment",
    "orientation",
    "grid",
)


# ---------------------------------------------------------------- checks of one value


def _values(value: Any) -> str:
    """What was given for a list of coordinates: ``1 value``, ``3 values``, or the value itself."""
    if not isinstance(value, list):
        return repr(value)
    return f"{len(value)} value" + ("" if len(value) == 1 else "s")


class Checker:
    """Validation helpers that raise RobotFileError with the file (``path``), the key and the line."""

    def __init__(self, path: str):
        self.path = path

    def fail(self, key: str | None, message: str, line: int | None = None) -> None:
        raise RobotFileError(self.path, key, message, line)

    @staticmethod
    def line_of(container: Any, key: Any) -> int | None:
        lines = getattr(container, "lines", None)
        if lines is None:
            return getattr(container, "line", None)
        try:
            return lines[key]
        except (KeyError, IndexError, TypeError):
            return getattr(container, "line", None)

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...], line: int | None) -> LineMap:
        if not isinstance(value, dict):
            self.fail(key, f"must be a mapping with keys {', '.join(allowed)}", line)
        for k in value:
            if k not in allowed:
                hint = closest_hint(k, allowed)
                self.fail(
                    f"{key}.{k}" if key else k,
                    f"unknown key{hint}; allowed: {', '.join(allowed)}",
                    self.line_of(value, k),
                )
        return value

    def number(self, value: Any, key: str, line: int | None, limit: float | None = None, unit: str = "") -> float:
        """A finite number or expression; with ``limit``, |value| <= limit."""
        if isinstance(value, bool) or value is None:
            self.fail(key, f"expected a number, got {value!r}", line)
        if isinstance(value, int | float):
            try:
                result = float(value)
            except OverflowError:
                self.fail(key, f"a number of {digits(value)} digits is too large", line)
        elif isinstance(value, str):
            try:
                result = evaluate(value)
            except ExpressionError as exc:
                self.fail(key, str(exc), line)
        else:
            self.fail(key, f"expected a number or an expression, got {type(value).__name__}", line)
        if not math.isfinite(result):
            self.fail(key, f"expected a finite number, got {value!r}", line)
        if limit is not None and abs(result) > limit:
            self.fail(key, f"{result:g} is out of range: at most {limit:g}{unit} in magnitude", line)
        return result

    def positive(self, value: Any, key: str, line: int | None) -> float:
        """A finite number (or expression) > 0."""
        v = self.number(value, key, line)
        if v <= 0:
            self.fail(key, f"must be > 0, got {v:g}", line)
        return v

    def integer(self, value: Any, key: str, line: int | None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {value!r:.80}", line)
        if abs(value) >= 2**63:  # no count is that large; and str() of a huge int raises
            self.fail(key, f"an integer of {digits(value)} digits is too large", line)
        return value

    def vector(
        self,
        value: Any,
        key: str,
        line: int | None,
        sizes: tuple[int, ...] = (2,),
        what: str = "[x, y]",
        limit: float | None = None,
        unit: str = "",
    ) -> tuple[float, ...]:
        """A list of ``sizes`` numbers (one of them), each within ``limit``."""
        if not isinstance(value, list) or len(value) not in sizes:
            got = _values(value)
            count = " or ".join(str(s) for s in sizes)
            self.fail(key, f"expected {count} coordinates {what}, got {got}", line)
        return tuple(self.number(v, f"{key}[{i}]", self.line_of(value, i), limit, unit) for i, v in enumerate(value))

    def pair(self, value: Any, key: str, line: int | None, what: str = "[x, y]", limit: float | None = None):
        """Exactly two numbers."""
        if not isinstance(value, list) or len(value) != 2:
            got = _values(value)
            self.fail(key, f"expected exactly two coordinates {what}, got {got}", line)
        return self.vector(value, key, line, (2,), what, limit)


def closest_hint(name: str, allowed: tuple[str, ...]) -> str:
    """`` (did you mean 'x'?)`` with the allowed name closest to ``name``, or ""."""
    import difflib

    match = difflib.get_close_matches(name, allowed, n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""


# ---------------------------------------------------------------- a robot file


def robot_fields(text: str, path: str = "<robot>") -> dict[str, Any]:
    """Validate robot YAML text: the keyword arguments of its ``Robot`` (``source`` the text,
    ``path`` as given: it is only used in messages). RobotFileError for any problem."""
    if not text.strip():
        raise RobotFileError(path, None, "file is empty")
    data = load_yaml(text, path)
    c = Checker(path)
    if not isinstance(data, dict):
        c.fail(None, "the top level must be a mapping (name:, points:, cables:, ...)", getattr(data, "line", 1))
    c.mapping(data, "", _TOP_KEYS, data.line)
    line = c.line_of

    if "name" not in data:
        c.fail("name", "required key is missing", 1)
    # name and description as written: YAML would read `007` as 7 and `yes` as True
    name = data.texts.get("name", data["name"])
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        c.fail("name", f"must be letters, digits, _ and - only, got {name!r}", line(data, "name"))
    description = data.texts.get("description", data.get("description", "")) or ""
    if not isinstance(description, str):
        c.fail("description", "must be text", line(data, "description"))

    points = _points(c, data)
    dim = len(next(iter(points.values())))
    platform = _platform(c, data, points, dim)
    cable_defaults = read_cable(c, data)
    tension = read_tension(c, data.get("tension"), "tension", line(data, "tension"), dict(DEFAULT_TENSION))
    cables = _cables(c, data, points, platform, cable_defaults, tension)
    center, radius = read_force(c, data, dim)
    moment_center, moment_radius = _moment(c, data, dim, bool(platform))
    grid = read_grid(c, data, dim, rigid=bool(platform))
    orientation = _orientation(c, data, dim, bool(platform), grid)
    return {
        "name": name,
        "description": description.strip(),
        "points": points,
        "platform": platform,
        "cables": cables,
        "force_center": center,
        "force_radius": radius,
        "moment_center": moment_center,
        "moment_radius": moment_radius,
        "orientation": orientation,
        "grid": grid,
        "source": text,
        "path": path,
    }


def _points(c: Checker, data: LineMap) -> dict[str, tuple[float, ...]]:
    if "points" not in data:
        c.fail("points", "required key is missing", 1)
    raw = data["points"]
    if not isinstance(raw, dict) or not raw:
        c.fail("points", "must be a mapping of point names to [x, y] or [x, y, z]", c.line_of(data, "points"))
    points: dict[str, tuple[float, ...]] = {}
    # The dimension most points have (the first point's on a tie): the odd one out is named.
    sizes = [len(v) for v in raw.values() if isinstance(v, list) and len(v) in (2, 3)]
    dim = max((2, 3), key=lambda d: (sizes.count(d), sizes[:1] == [d])) if sizes else 2
    what = "[x, y]" if dim == 2 else "[x, y, z]"
    for pname, value in raw.items():
        key = f"points.{pname}"
        if pname == END_EFFECTOR:
            c.fail(key, f"{END_EFFECTOR!r} is the end-effector and cannot be a ground point", c.line_of(raw, pname))
        if not NAME_PATTERN.match(pname):
            c.fail(key, "point names are letters, digits, _ and - only", c.line_of(raw, pname))
        if isinstance(value, list) and len(value) in (2, 3) and len(value) != dim:
            c.fail(
                key,
                f"has {len(value)} coordinates where the other ground points have {dim}: "
                "every ground point has the same dimension",
                c.line_of(raw, pname),
            )
        if not sizes:
            what = "[x, y] or [x, y, z]"
        xy = c.vector(value, key, c.line_of(raw, pname), (dim,) if sizes else (2, 3), what, LIMITS["coordinate"], " m")
        points[pname] = xy
    return points


def _platform(c: Checker, data: LineMap, points: dict, dim: int) -> dict[str, tuple[float, ...]]:
    if "platform" not in data:
        return {}
    raw = data["platform"]
    what = "[x, y]" if dim == 2 else "[x, y, z]"
    if not isinstance(raw, dict) or not raw:
        c.fail(
            "platform", f"must be a mapping of platform point names to body-frame {what}", c.line_of(data, "platform")
        )
    out: dict[str, tuple[float, ...]] = {}
    for pname, value in raw.items():
        key = f"platform.{pname}"
        if pname == END_EFFECTOR:
            c.fail(
                key,
                f"{END_EFFECTOR!r} is the point mass's end-effector; name the platform's points otherwise",
                c.line_of(raw, pname),
            )
        if not NAME_PATTERN.match(pname):
            c.fail(key, "point names are letters, digits, _ and - only", c.line_of(raw, pname))
        if pname in points:
            c.fail(
                key,
                f"{pname!r} is already a ground point: platform points need names of their own",
                c.line_of(raw, pname),
            )
        if isinstance(value, list) and len(value) in (2, 3) and len(value) != dim:
            c.fail(key, f"has {len(value)} coordinates but the ground points have {dim}", c.line_of(raw, pname))
        out[pname] = c.vector(value, key, c.line_of(raw, pname), (dim,), what, LIMITS["coordinate"], " m")
    return out


def read_cable(c: Checker, data: LineMap) -> dict[str, float]:
    """The ``cable:`` section: {"E": [Pa], "A": [m^2]}, DEFAULT_CABLE where not given."""
    raw = data.get("cable")
    out = dict(DEFAULT_CABLE)
    if raw is None:
        return out
    c.mapping(raw, "cable", ("E", "A"), c.line_of(data, "cable"))
    for k in ("E", "A"):
        if k in raw:
            out[k] = _modulus(c, raw[k], f"cable.{k}", c.line_of(raw, k))
    _check_ea(c, out, "cable", c.line_of(data, "cable"))
    return out


def _modulus(c: Checker, value: Any, key: str, line: int | None) -> float:
    """E [Pa] or A [m^2]: > 0 and within LIMITS["modulus"]."""
    v = c.positive(value, key, line)
    lo, hi = LIMITS["modulus"]
    if not lo <= v <= hi:
        c.fail(key, f"{v:g} is out of range: between {lo:g} and {hi:g}", line)
    return v


def _check_ea(c: Checker, props: dict[str, float], key: str, line: int | None) -> None:
    lo, hi = LIMITS["EA"]
    ea = props["E"] * props["A"]
    if not lo <= ea <= hi:
        c.fail(key, f"E A = {ea:g} N is out of range: between {lo:g} and {hi:g} N", line)


def read_tension(c: Checker, raw: Any, key: str, line: int | None, base: dict[str, float]) -> dict[str, float]:
    """A ``tension:`` mapping ``raw`` (at ``key``, ``line``): {"min": [N], "max": [N]}, those of
    ``base`` where not given; 0 <= min < max."""
    out = dict(base)
    if raw is None:
        return out
    c.mapping(raw, key, ("min", "max"), line)
    for k in ("min", "max"):
        if k in raw:
            out[k] = c.number(raw[k], f"{key}.{k}", c.line_of(raw, k), LIMITS["tension"], " N")
    if out["min"] < 0:
        c.fail(f"{key}.min", f"must be >= 0, got {out['min']:g}", c.line_of(raw, "min"))
    if not out["min"] < out["max"]:
        c.fail(f"{key}", f"needs min < max, got min {out['min']:g} and max {out['max']:g}", line)
    return out


def _cables(
    c: Checker, data: LineMap, points: dict, platform: dict, defaults: dict[str, float], tension: dict[str, float]
) -> tuple[Cable, ...]:
    if "cables" not in data:
        c.fail("cables", "required key is missing", 1)
    raw = data["cables"]
    if not isinstance(raw, list):
        c.fail("cables", "must be a list of routes", c.line_of(data, "cables"))
    if len(raw) < 2:
        c.fail("cables", f"at least 2 cables are needed, got {len(raw)}", c.line_of(data, "cables"))
    cables = []
    for i, item in enumerate(raw):
        key = f"cables[{i}]"
        item_line = c.line_of(raw, i)
        props = dict(defaults)
        ten = tension
        if isinstance(item, dict):
            c.mapping(item, key, ("route", "E", "A", "tension"), item_line)
            if "route" not in item:
                c.fail(f"{key}.route", "required key is missing", item_line)
            for k in ("E", "A"):
                if k in item:
                    props[k] = _modulus(c, item[k], f"{key}.{k}", c.line_of(item, k))
            _check_ea(c, props, key, item_line)
            ten = read_tension(c, item.get("tension"), f"{key}.tension", c.line_of(item, "tension"), tension)
            route_raw, key, route_line = item["route"], f"{key}.route", c.line_of(item, "route")
        else:
            route_raw, route_line = item, item_line
        route = _route(c, route_raw, key, route_line, points, platform)
        cables.append(Cable(route=route, E=props["E"], A=props["A"], tmin=ten["min"], tmax=ten["max"]))
    return tuple(cables)


MAX_ROUTE = 64  # points in a route


def _route(c: Checker, raw: Any, key: str, line: int | None, points: dict, platform: dict) -> tuple[str, ...]:
    texts = getattr(raw, "texts", None)
    if isinstance(raw, list) and texts is not None:
        # a scalar that YAML reads as a number, a bool or null is still a point name as written
        raw = [s if isinstance(s, str) or t is None else t for s, t in zip(raw, texts, strict=True)]
    moving = set(platform) if platform else {END_EFFECTOR}
    example = "[B1, P, E1, M1, P]" if not platform else f"[A1, {next(iter(platform))}]"
    if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
        c.fail(key, f"a route is a list of point names, e.g. {example}", line)
    if len(raw) < 2:
        c.fail(key, "a route needs at least two points", line)
    if len(raw) > MAX_ROUTE:
        c.fail(key, f"a route of {len(raw)} points; at most {MAX_ROUTE}", line)
    for j, name in enumerate(raw):
        if name in points or name in moving:
            continue
        if name == END_EFFECTOR:
            c.fail(
                f"{key}[{j}]",
                "P is the end-effector of a point mass; this robot has a platform: route through its points "
                f"({', '.join(platform)})",
                line,
            )
        hint = closest_hint(name, tuple(points) + tuple(moving))
        c.fail(f"{key}[{j}]", f"unknown point {name!r}{hint}", line)
    if not platform:
        if END_EFFECTOR not in raw:
            c.fail(key, f"the route never reaches the end-effector {END_EFFECTOR}", line)
        for j in range(1, len(raw)):
            if raw[j] == END_EFFECTOR and raw[j - 1] == END_EFFECTOR:
                c.fail(f"{key}[{j}]", f"{END_EFFECTOR} twice in a row", line)
    else:
        if not any((a in points) != (b in points) for a, b in pairwise(raw)):
            c.fail(key, "the route never runs between a ground point and the platform (no active segment)", line)
        for j in range(1, len(raw)):
            if raw[j] == raw[j - 1] and raw[j] in platform:
                c.fail(f"{key}[{j}]", f"{raw[j]} twice in a row", line)
    return tuple(raw)


def read_force(c: Checker, data: LineMap, dim: int = 2) -> tuple[tuple[float, ...], float]:
    """The ``force:`` section: (centre (dim,), radius) [N], the origin and DEFAULT_FORCE's radius
    where not given."""
    raw = data.get("force")
    center, radius = (0.0,) * dim, DEFAULT_FORCE["radius"]
    if raw is None:
        return center, radius
    c.mapping(raw, "force", ("radius", "center"), c.line_of(data, "force"))
    if "radius" in raw:
        radius = c.number(raw["radius"], "force.radius", c.line_of(raw, "radius"), LIMITS["force"], " N")
        if radius < 0:
            c.fail("force.radius", f"must be >= 0, got {radius:g}", c.line_of(raw, "radius"))
    if "center" in raw:
        what = "[fx, fy]" if dim == 2 else "[fx, fy, fz]"
        center = c.vector(raw["center"], "force.center", c.line_of(raw, "center"), (dim,), what, LIMITS["force"], " N")
    return center, radius


def _moment(c: Checker, data: LineMap, dim: int, rigid: bool) -> tuple[tuple[float, ...], float]:
    raw = data.get("moment")
    if not rigid:
        if raw is not None:
            c.fail(
                "moment",
                "a point mass takes no moment; give a platform: to make a rigid body",
                c.line_of(data, "moment"),
            )
        return (), 0.0
    size = 1 if dim == 2 else 3
    center, radius = (0.0,) * size, DEFAULT_MOMENT["radius"]
    if raw is None:
        return center, radius
    c.mapping(raw, "moment", ("radius", "center"), c.line_of(data, "moment"))
    if "radius" in raw:
        radius = c.number(raw["radius"], "moment.radius", c.line_of(raw, "radius"), LIMITS["moment"], " N m")
        if radius < 0:
            c.fail("moment.radius", f"must be >= 0, got {radius:g}", c.line_of(raw, "radius"))
    if "center" in raw:
        value, where = raw["center"], c.line_of(raw, "center")
        if dim == 2 and not isinstance(value, list):
            center = (c.number(value, "moment.center", where, LIMITS["moment"], " N m"),)
        else:
            what = "[mz] (or a number)" if dim == 2 else "[mx, my, mz]"
            center = c.vector(value, "moment.center", where, (size,), what, LIMITS["moment"], " N m")
    return center, radius


def _orientation(c: Checker, data: LineMap, dim: int, rigid: bool, grid: Grid) -> tuple[float, ...]:
    if "orientation" not in data:
        return ((0.0,) if dim == 2 else (0.0, 0.0, 0.0)) if rigid else ()
    value, where = data["orientation"], c.line_of(data, "orientation")
    if not rigid:
        c.fail("orientation", "a point mass has no orientation; give a platform: to make a rigid body", where)
    if grid.phi is not None:
        c.fail("orientation", "grid.phi sweeps the orientation: give grid.phi or orientation, not both", where)
    if dim == 2:
        if isinstance(value, list):
            return c.vector(value, "orientation", where, (1,), "[phi] (or a number)", LIMITS["angle"], " rad")
        return (c.number(value, "orientation", where, LIMITS["angle"], " rad"),)
    return c.vector(value, "orientation", where, (3,), "[roll, pitch, yaw]", LIMITS["angle"], " rad")


def read_grid(c: Checker, data: LineMap, dim: int = 2, rigid: bool = False) -> Grid:
    """The ``grid:`` section as a Grid: ranges and counts checked (``limits``), DEFAULT_EXTENT
    and DEFAULT_GRID_N (DEFAULT_GRID_N_3D with a third axis) where not given; ``phi`` only for
    a planar rigid body."""
    raw = data.get("grid")
    spatial = dim == 3
    sweep_phi = isinstance(raw, dict) and "phi" in raw
    default_n = DEFAULT_GRID_N_3D if spatial or sweep_phi else DEFAULT_GRID_N
    if raw is None:
        z = DEFAULT_EXTENT if spatial else None
        n = default_n
        return Grid(DEFAULT_EXTENT, DEFAULT_EXTENT, n, n, z=z, nz=n if spatial else 1)
    allowed = ["x", "y", "n", "nx", "ny"]
    if spatial:
        allowed += ["z", "nz"]
    elif rigid:
        allowed += ["phi", "nphi"]
    for key, why in (
        ("z", "a planar robot has no z axis"),
        ("nz", "a planar robot has no z axis"),
        ("phi", "only a planar rigid body sweeps its orientation phi"),
        ("nphi", "only a planar rigid body sweeps its orientation phi"),
    ):
        if isinstance(raw, dict) and key in raw and key not in allowed:
            c.fail(f"grid.{key}", why, c.line_of(raw, key))
    c.mapping(raw, "grid", tuple(allowed), c.line_of(data, "grid"))
    ranges: dict[str, tuple[float, float] | None] = {"z": None, "phi": None}
    axes = ["x", "y"] + (["z"] if spatial else []) + (["phi"] if sweep_phi else [])
    for k in axes:
        limit = LIMITS["angle"] if k == "phi" else LIMITS["coordinate"]
        if k not in raw:
            if k == "phi":
                c.fail("grid.phi", "required with nphi", c.line_of(data, "grid"))
            lo, hi = DEFAULT_EXTENT
        else:
            lo, hi = c.pair(raw[k], f"grid.{k}", c.line_of(raw, k), "[min, max]", limit)
        if not lo < hi:
            c.fail(f"grid.{k}", f"needs min < max, got [{lo:g}, {hi:g}]", c.line_of(raw, k))
        ranges[k] = (lo, hi)
    if "nphi" in raw and not sweep_phi:
        c.fail("grid.nphi", "needs grid.phi, the range of orientations [min, max] in rad", c.line_of(raw, "nphi"))
    n = default_n
    if "n" in raw:
        n = c.integer(raw["n"], "grid.n", c.line_of(raw, "n"))
        problem = grid_size_problem((n, n))
        if problem:
            c.fail("grid.n", problem, c.line_of(raw, "n"))
    counts = {}
    for k in axes:
        key = f"n{k}"
        counts[key] = n
        if key in raw:
            counts[key] = c.integer(raw[key], f"grid.{key}", c.line_of(raw, key))
            problem = grid_size_problem((counts[key], 2))
            if problem:
                c.fail(f"grid.{key}", problem, c.line_of(raw, key))
    grid = Grid(
        ranges["x"],
        ranges["y"],
        counts["nx"],
        counts["ny"],
        z=ranges["z"],
        nz=counts.get("nz", 1),
        phi=ranges["phi"],
        nphi=counts.get("nphi", 1),
    )
    problem = grid_size_problem(grid.shape)
    if problem:
        c.fail("grid", problem, c.line_of(data, "grid"))
    spacing = grid_spacing_problem(grid)
    if spacing:
        key, problem = spacing
        c.fail(f"grid.{key}", problem, c.line_of(raw, key) if key in raw else c.line_of(data, "grid"))
    return grid
