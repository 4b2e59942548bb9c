"""Robot files: YAML in, a validated, frozen robot model out (the only place inputs are checked)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import RobotFileError
from .expr import ExpressionError, evaluate

END_EFFECTOR = "P"
_NAME = re.compile(r"^[A-Za-z0-9_-]+$")

# Defaults are the paper's (Birglen & Gouttefarde 2019, Sect. 4): normalised units.
DEFAULT_CABLE = {"E": 1.0, "A": 0.001}
DEFAULT_TENSION = {"min": 0.1, "max": 1.0}
DEFAULT_FORCE = {"radius": 0.1, "center": (0.0, 0.0)}
DEFAULT_GRID_N = 401

_TOP_KEYS = ("name", "description", "points", "cables", "cable", "tension", "force", "grid")


@dataclass(frozen=True)
class Cable:
    """One cable: its route and its material and tension data.

    route : tuple of str
        Ground point names and ``P`` in the order the cable runs, from its winch.
    E, A : float
        Elastic modulus [Pa] and cross-section [m^2].
    tmin, tmax : float
        Tension limits [N], 0 <= tmin < tmax.
    """

    route: tuple[str, ...]
    E: float
    A: float
    tmin: float
    tmax: float

    def segments(self) -> list[tuple[str, str]]:
        """Consecutive pairs of the route."""
        return list(zip(self.route[:-1], self.route[1:], strict=True))


@dataclass(frozen=True)
class Grid:
    """Inclusive rectangular grid: ``nx`` points on ``x`` [m], ``ny`` points on ``y`` [m]."""

    x: tuple[float, float]
    y: tuple[float, float]
    nx: int
    ny: int

    @property
    def xs(self) -> np.ndarray:
        """Grid abscissae, shape (nx,) [m]."""
        return np.linspace(self.x[0], self.x[1], self.nx)

    @property
    def ys(self) -> np.ndarray:
        """Grid ordinates, shape (ny,) [m]."""
        return np.linspace(self.y[0], self.y[1], self.ny)

    @property
    def n_points(self) -> int:
        return self.nx * self.ny


@dataclass(frozen=True)
class Robot:
    """A validated robot: ground points, cables, force set and grid."""

    name: str
    points: dict[str, tuple[float, float]]
    cables: tuple[Cable, ...]
    force_center: tuple[float, float]
    force_radius: float
    grid: Grid
    description: str = ""
    source: str = field(default="", repr=False)  # the YAML text it came from
    path: str = ""

    @property
    def n_cables(self) -> int:
        return len(self.cables)

    def with_grid(self, n: int | None = None, nx: int | None = None, ny: int | None = None) -> Robot:
        """The same robot on a grid with another number of points (same extent)."""
        gx = nx if nx is not None else (n if n is not None else self.grid.nx)
        gy = ny if ny is not None else (n if n is not None else self.grid.ny)
        problem = _grid_size_problem(gx, gy)
        if problem:
            label = "--n" if n is not None else ("--nx" if nx is not None else "--ny")
            raise RobotFileError(self.path, label, problem)
        return replace(self, grid=replace(self.grid, nx=gx, ny=gy))


# ---------------------------------------------------------------- YAML with line numbers


class _Map(dict):
    """A mapping that remembers the line of each key (1-based) and the text of its scalar values."""

    line: int | None = None
    lines: dict[str, int]
    texts: dict[str, str]


class _Seq(list):
    """A sequence that remembers the line of each item (1-based) and the text of its scalars."""

    line: int | None = None
    lines: list[int]
    texts: list[str | None]  # a scalar item as written (``1`` or ``on`` as a point name), else None


def _load_yaml(text: str, path: str) -> Any:
    try:
        loader = yaml.SafeLoader(text)
    except yaml.YAMLError as exc:  # the reader checks the characters at once (e.g. a NUL)
        raise RobotFileError(path, None, f"YAML error: {' '.join(str(exc).split())}") from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise RobotFileError(path, None, "file is empty")
        return _construct(loader, node, path, "", {}, set())
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = (exc.problem or exc.context or "invalid YAML").strip()
        raise RobotFileError(path, None, f"YAML syntax error: {problem}", mark.line + 1 if mark else None) from None
    except yaml.YAMLError as exc:
        raise RobotFileError(path, None, f"YAML error: {' '.join(str(exc).split())}") from None
    finally:
        loader.dispose()


def _key_text(loader: yaml.SafeLoader, node: yaml.Node) -> str:
    # A key as written: ``1:`` or ``on:`` name points "1" and "on", not 1 and True.
    if isinstance(node, yaml.ScalarNode):
        return node.value
    return str(loader.construct_object(node, deep=True))


def _construct(loader: yaml.SafeLoader, node: yaml.Node, path: str, key: str, done: dict, busy: set) -> Any:
    """Plain containers with line numbers; ``key`` is the dotted path of ``node`` for messages.

    ``done`` shares the value of a node reached again through an alias (so aliases cost no
    more than their text); ``busy`` holds the nodes being built, an alias inside itself.
    """
    line = node.start_mark.line + 1
    if id(node) in done:
        return done[id(node)]
    if id(node) in busy:
        raise RobotFileError(path, key or None, "a YAML alias refers to itself", line)
    busy.add(id(node))
    try:
        if isinstance(node, yaml.MappingNode):
            out: Any = _Map()
            out.line, out.lines, out.texts = line, {}, {}
            for key_node, value_node in node.value:
                name = _key_text(loader, key_node)
                where = f"{key}.{name}" if key else name
                if name in out:
                    raise RobotFileError(path, where, "duplicate key", key_node.start_mark.line + 1)
                out[name] = _construct(loader, value_node, path, where, done, busy)
                out.lines[name] = key_node.start_mark.line + 1
                if isinstance(value_node, yaml.ScalarNode):
                    out.texts[name] = value_node.value
        elif isinstance(node, yaml.SequenceNode):
            out = _Seq(_construct(loader, item, path, f"{key}[{i}]", done, busy) for i, item in enumerate(node.value))
            out.line, out.lines = line, [item.start_mark.line + 1 for item in node.value]
            out.texts = [item.value if isinstance(item, yaml.ScalarNode) else None for item in node.value]
        else:
            out = loader.construct_object(node, deep=True)
    finally:
        busy.discard(id(node))
    done[id(node)] = out
    return out


# ---------------------------------------------------------------- validation


class _Checker:
    """Validation helpers that raise RobotFileError with the file, the key and the line."""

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

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...], line: int | None) -> _Map:
        if not isinstance(value, dict):
            self.fail(key, f"must be a mapping with keys {', '.join(allowed)}", line)
        for k in value:
            if k not in allowed:
                hint = _closest(k, allowed)
                self.fail(
                    f"{key}.{k}" if key else k,
                    f"unknown key{hint}; allowed: {', '.join(allowed)}",
                    self.line_of(value, k),
                )
        return value

    def number(self, value: Any, key: str, line: int | None) -> float:
        if isinstance(value, bool) or value is None:
            self.fail(key, f"expected a number, got {value!r}", line)
        if isinstance(value, int | float):
            try:
                result = float(value)
            except OverflowError:
                self.fail(key, f"a number of {len(str(abs(value)))} digits is too large", line)
        elif isinstance(value, str):
            try:
                result = evaluate(value)
            except ExpressionError as exc:
                self.fail(key, str(exc), line)
        else:
            self.fail(key, f"expected a number or an expression, got {type(value).__name__}", line)
        if not math.isfinite(result):
            self.fail(key, f"expected a finite number, got {value!r}", line)
        return result

    def integer(self, value: Any, key: str, line: int | None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {value!r}", line)
        return value

    def pair(self, value: Any, key: str, line: int | None, what: str = "[x, y]") -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            got = f"{len(value)} values" if isinstance(value, list) else repr(value)
            self.fail(key, f"expected exactly two coordinates {what}, got {got}", line)
        return (
            self.number(value[0], f"{key}[0]", self.line_of(value, 0)),
            self.number(value[1], f"{key}[1]", self.line_of(value, 1)),
        )


def _closest(name: str, allowed: tuple[str, ...]) -> str:
    import difflib

    match = difflib.get_close_matches(name, allowed, n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""


def read_input(path: str | Path, what: str = "robot file") -> str:
    """The text of an input file; RobotFileError (naming the file) when it cannot be read."""
    shown = str(path)
    try:
        # bytes, then decoded: the text is kept exactly as in the file (CRLF included)
        return Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise RobotFileError(shown, None, "no such file") from None
    except IsADirectoryError:
        raise RobotFileError(shown, None, f"is a directory, not a {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(shown, None, f"cannot read: {exc}") from None


def load_robot(path: str | Path) -> Robot:
    """Read and validate a robot file.

    Raises
    ------
    RobotFileError
        With the file, the key and the line, for any problem.
    """
    return parse_robot(read_input(path), str(path))


def parse_robot(text: str, path: str = "<robot>") -> Robot:
    """Validate robot YAML text; ``path`` is only used in messages."""
    if not text.strip():
        raise RobotFileError(path, None, "file is empty")
    data = _load_yaml(text, path)
    c = _Checker(path)
    if not isinstance(data, dict):
        c.fail(None, "the top level must be a mapping (name:, points:, cables:, ...)", getattr(data, "line", 1))
    c.mapping(data, "", _TOP_KEYS, data.line)
    line = c.line_of

    if "name" not in data:
        c.fail("name", "required key is missing", 1)
    # name and description as written: YAML would read `007` as 7 and `yes` as True
    name = data.texts.get("name", data["name"])
    if not isinstance(name, str) or not _NAME.match(name):
        c.fail("name", f"must be letters, digits, _ and - only, got {name!r}", line(data, "name"))
    description = data.texts.get("description", data.get("description", "")) or ""
    if not isinstance(description, str):
        c.fail("description", "must be text", line(data, "description"))

    points = _points(c, data)
    cable_defaults = _cable_defaults(c, data)
    tension = _tension(c, data.get("tension"), "tension", line(data, "tension"), dict(DEFAULT_TENSION))
    cables = _cables(c, data, points, cable_defaults, tension)
    center, radius = _force(c, data)
    grid = _grid(c, data)
    return Robot(
        name=name,
        description=description.strip(),
        points=points,
        cables=cables,
        force_center=center,
        force_radius=radius,
        grid=grid,
        source=text,
        path=path,
    )


def _points(c: _Checker, data: _Map) -> dict[str, tuple[float, float]]:
    if "points" not in data:
        c.fail("points", "required key is missing", 1)
    raw = data["points"]
    if not isinstance(raw, dict) or not raw:
        c.fail("points", "must be a mapping of point names to [x, y]", c.line_of(data, "points"))
    points = {}
    for pname, value in raw.items():
        key = f"points.{pname}"
        if pname == END_EFFECTOR:
            c.fail(key, f"{END_EFFECTOR!r} is the end-effector and cannot be a ground point", c.line_of(raw, pname))
        if not _NAME.match(pname):
            c.fail(key, "point names are letters, digits, _ and - only", c.line_of(raw, pname))
        points[pname] = c.pair(value, key, c.line_of(raw, pname))
    return points


def _cable_defaults(c: _Checker, data: _Map) -> dict[str, float]:
    raw = data.get("cable")
    out = dict(DEFAULT_CABLE)
    if raw is None:
        return out
    c.mapping(raw, "cable", ("E", "A"), c.line_of(data, "cable"))
    for k in ("E", "A"):
        if k in raw:
            out[k] = _positive(c, raw[k], f"cable.{k}", c.line_of(raw, k))
    return out


def _positive(c: _Checker, value: Any, key: str, line: int | None) -> float:
    v = c.number(value, key, line)
    if v <= 0:
        c.fail(key, f"must be > 0, got {v:g}", line)
    return v


def _tension(c: _Checker, raw: Any, key: str, line: int | None, base: dict[str, float]) -> dict[str, float]:
    out = dict(base)
    if raw is None:
        return out
    c.mapping(raw, key, ("min", "max"), line)
    for k in ("min", "max"):
        if k in raw:
            out[k] = c.number(raw[k], f"{key}.{k}", c.line_of(raw, k))
    if out["min"] < 0:
        c.fail(f"{key}.min", f"must be >= 0, got {out['min']:g}", c.line_of(raw, "min"))
    if not out["min"] < out["max"]:
        c.fail(f"{key}", f"needs min < max, got min {out['min']:g} and max {out['max']:g}", line)
    return out


def _cables(
    c: _Checker, data: _Map, points: dict, defaults: dict[str, float], tension: dict[str, float]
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
                    props[k] = _positive(c, item[k], f"{key}.{k}", c.line_of(item, k))
            ten = _tension(c, item.get("tension"), f"{key}.tension", c.line_of(item, "tension"), tension)
            route_raw, key, route_line = item["route"], f"{key}.route", c.line_of(item, "route")
        else:
            route_raw, route_line = item, item_line
        route = _route(c, route_raw, key, route_line, points)
        cables.append(Cable(route=route, E=props["E"], A=props["A"], tmin=ten["min"], tmax=ten["max"]))
    return tuple(cables)


def _route(c: _Checker, raw: Any, key: str, line: int | None, points: dict) -> tuple[str, ...]:
    texts = getattr(raw, "texts", None)
    if isinstance(raw, list) and texts is not None:
        # a scalar that YAML reads as a number, a bool or null is still a point name as written
        raw = [s if isinstance(s, str) or t is None else t for s, t in zip(raw, texts, strict=True)]
    if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
        c.fail(key, "a route is a list of point names and P, e.g. [B1, P, E1, M1, P]", line)
    if len(raw) < 2:
        c.fail(key, "a route needs at least two points", line)
    if END_EFFECTOR not in raw:
        c.fail(key, f"the route never reaches the end-effector {END_EFFECTOR}", line)
    for j, name in enumerate(raw):
        if name != END_EFFECTOR and name not in points:
            hint = _closest(name, tuple(points))
            c.fail(f"{key}[{j}]", f"unknown point {name!r}{hint}", line)
        if j and name == END_EFFECTOR and raw[j - 1] == END_EFFECTOR:
            c.fail(f"{key}[{j}]", f"{END_EFFECTOR} twice in a row", line)
    return tuple(raw)


def _force(c: _Checker, data: _Map) -> tuple[tuple[float, float], float]:
    raw = data.get("force")
    center, radius = DEFAULT_FORCE["center"], DEFAULT_FORCE["radius"]
    if raw is None:
        return center, radius
    c.mapping(raw, "force", ("radius", "center"), c.line_of(data, "force"))
    if "radius" in raw:
        radius = c.number(raw["radius"], "force.radius", c.line_of(raw, "radius"))
        if radius < 0:
            c.fail("force.radius", f"must be >= 0, got {radius:g}", c.line_of(raw, "radius"))
    if "center" in raw:
        center = c.pair(raw["center"], "force.center", c.line_of(raw, "center"), "[fx, fy]")
    return center, radius


def _grid(c: _Checker, data: _Map) -> Grid:
    raw = data.get("grid")
    if raw is None:
        return Grid((-1.0, 1.0), (-1.0, 1.0), DEFAULT_GRID_N, DEFAULT_GRID_N)
    c.mapping(raw, "grid", ("x", "y", "n", "nx", "ny"), c.line_of(data, "grid"))
    ranges = {}
    for k in ("x", "y"):
        lo, hi = (-1.0, 1.0) if k not in raw else c.pair(raw[k], f"grid.{k}", c.line_of(raw, k), "[min, max]")
        if not lo < hi:
            c.fail(f"grid.{k}", f"needs min < max, got [{lo:g}, {hi:g}]", c.line_of(raw, k))
        if not math.isfinite(hi - lo):
            c.fail(f"grid.{k}", f"the extent [{lo:g}, {hi:g}] is too large", c.line_of(raw, k))
        ranges[k] = (lo, hi)
    counts = {}
    n = DEFAULT_GRID_N
    if "n" in raw:
        n = c.integer(raw["n"], "grid.n", c.line_of(raw, "n"))
        problem = _grid_size_problem(n, n)
        if problem:
            c.fail("grid.n", problem, c.line_of(raw, "n"))
    for k in ("nx", "ny"):
        counts[k] = n
        if k in raw:
            counts[k] = c.integer(raw[k], f"grid.{k}", c.line_of(raw, k))
            problem = _grid_size_problem(counts[k], 2)
            if problem:
                c.fail(f"grid.{k}", problem, c.line_of(raw, k))
    problem = _grid_size_problem(counts["nx"], counts["ny"])
    if problem:
        c.fail("grid", problem, c.line_of(data, "grid"))
    return Grid(ranges["x"], ranges["y"], counts["nx"], counts["ny"])


MAX_AXIS = 10_000_000  # grid points per axis
MAX_POINTS = 2**36  # about 7e10 grid points, a 2 TB result file


def _grid_size_problem(nx: int, ny: int) -> str | None:
    """What is wrong with a grid of nx x ny points, or None."""
    if min(nx, ny) < 2:
        return f"a grid needs at least 2 points per axis, got {min(nx, ny)}"
    if max(nx, ny) > MAX_AXIS:
        return f"at most {MAX_AXIS} points per axis, got {max(nx, ny)}"
    if nx * ny > MAX_POINTS:
        return f"at most {MAX_POINTS} grid points, got {nx} x {ny}"
    return None
