"""Robot files: YAML in, a validated, frozen Robot of any class out (the only place inputs are checked).

Every problem raises RobotFileError naming the file, the key and, where YAML knows it, the line.
Numbers must lie in physically sensible ranges (``LIMITS``), so that no field can overflow to an
infinity or a NaN: coordinates within 1e6 m, E and A within [1e-15, 1e15], tensions, forces and
moments within 1e12.
"""

from __future__ import annotations

import math
import re
from itertools import pairwise
from pathlib import Path
from typing import Any

import yaml

from ..errors import RobotFileError
from .expr import ExpressionError, evaluate
from .model import END_EFFECTOR, Cable, Grid, Robot

__all__ = ["END_EFFECTOR", "Cable", "Grid", "Robot", "load_robot", "parse_robot", "read_input"]

_NAME = re.compile(r"^[A-Za-z0-9_-]+$")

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
        return _construct(loader, node, path, "", {}, set(), 0)
    except RecursionError:  # PyYAML composes nodes recursively
        raise RobotFileError(
            path, None, f"YAML nested too deeply (a robot file needs at most {MAX_DEPTH} levels)"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = (exc.problem or exc.context or "invalid YAML").strip()
        raise RobotFileError(path, None, f"YAML syntax error: {problem}", mark.line + 1 if mark else None) from None
    except yaml.YAMLError as exc:
        raise RobotFileError(path, None, f"YAML error: {' '.join(str(exc).split())}") from None
    finally:
        loader.dispose()


def _key_text(loader: yaml.SafeLoader, node: yaml.Node, path: str = "<robot>", key: str = "") -> str:
    # A key as written: ``1:`` or ``on:`` name points "1" and "on", not 1 and True.
    if isinstance(node, yaml.ScalarNode):
        return node.value
    return str(_value(loader, node, path, key, node.start_mark.line + 1))


def _value(loader: yaml.SafeLoader, node: yaml.Node, path: str, key: str, line: int) -> Any:
    """A scalar as YAML reads it; RobotFileError for one Python refuses to make: an integer of
    more digits than ``int`` converts (``sys.get_int_max_str_digits``), a date that does not
    exist (``2024-02-30``)."""
    try:
        return loader.construct_object(node, deep=True)
    except (ValueError, OverflowError) as exc:
        text = str(getattr(node, "value", ""))
        digits = sum(c.isdigit() for c in text)
        if "digits" in str(exc) and digits:
            why = f"an integer of {digits} digits is too large"
        else:
            shown = text if len(text) <= 40 else text[:37] + "..."
            why = f"cannot read {shown!r}: {exc}"
        raise RobotFileError(path, key or None, why, line) from None


def _construct(loader: yaml.SafeLoader, node: yaml.Node, path: str, key: str, done: dict, busy: set, depth: int) -> Any:
    """Plain containers with line numbers; ``key`` is the dotted path of ``node`` for messages.

    ``done`` shares the value of a node reached again through an alias (so aliases cost no
    more than their text); ``busy`` holds the nodes being built, an alias inside itself.
    """
    line = node.start_mark.line + 1
    if depth > MAX_DEPTH:
        raise RobotFileError(path, key or None, f"nested more than {MAX_DEPTH} levels deep", line)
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
                name = _key_text(loader, key_node, path, key)
                where = f"{key}.{name}" if key else name
                if name in out:
                    raise RobotFileError(path, where, "duplicate key", key_node.start_mark.line + 1)
                out[name] = _construct(loader, value_node, path, where, done, busy, depth + 1)
                out.lines[name] = key_node.start_mark.line + 1
                if isinstance(value_node, yaml.ScalarNode):
                    out.texts[name] = value_node.value
        elif isinstance(node, yaml.SequenceNode):
            out = _Seq(
                _construct(loader, item, path, f"{key}[{i}]", done, busy, depth + 1)
                for i, item in enumerate(node.value)
            )
            out.line, out.lines = line, [item.start_mark.line + 1 for item in node.value]
            out.texts = [item.value if isinstance(item, yaml.ScalarNode) else None for item in node.value]
        else:
            out = _value(loader, node, path, key, line)
    finally:
        busy.discard(id(node))
    done[id(node)] = out
    return out


# ---------------------------------------------------------------- validation


def _digits(value: int) -> int:
    """Decimal digits of an integer, without converting it to text (which Python refuses
    beyond ``sys.get_int_max_str_digits`` digits): exact to within one."""
    return max(1, math.ceil(abs(value).bit_length() * math.log10(2)))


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

    def number(self, value: Any, key: str, line: int | None, limit: float | None = None, unit: str = "") -> float:
        """A finite number or expression; with ``limit``, |value| <= limit."""
        if isinstance(value, bool) or value is None:
            self.fail(key, f"expected a number, got {value!r}", line)
        if isinstance(value, int | float):
            try:
                result = float(value)
            except OverflowError:
                self.fail(key, f"a number of {_digits(value)} digits is too large", line)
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

    def integer(self, value: Any, key: str, line: int | None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {value!r:.80}", line)
        if abs(value) >= 2**63:  # no count is that large; and str() of a huge int raises
            self.fail(key, f"an integer of {_digits(value)} digits is too large", line)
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
            got = f"{len(value)} values" if isinstance(value, list) else repr(value)
            count = " or ".join(str(s) for s in sizes)
            self.fail(key, f"expected {count} coordinates {what}, got {got}", line)
        return tuple(self.number(v, f"{key}[{i}]", self.line_of(value, i), limit, unit) for i, v in enumerate(value))

    def pair(self, value: Any, key: str, line: int | None, what: str = "[x, y]", limit: float | None = None):
        """Exactly two numbers."""
        if not isinstance(value, list) or len(value) != 2:
            got = f"{len(value)} values" if isinstance(value, list) else repr(value)
            self.fail(key, f"expected exactly two coordinates {what}, got {got}", line)
        return self.vector(value, key, line, (2,), what, limit)


def _closest(name: str, allowed: tuple[str, ...]) -> str:
    import difflib

    match = difflib.get_close_matches(name, allowed, n=1)
    return f" (did you mean {match[0]!r}?)" if match else ""


READ_LIMIT = 16 * 2**20  # bytes: a robot file is a few kB; this bounds what the parser is given


def read_input(path: str | Path, what: str = "robot file") -> str:
    """The text of an input file; RobotFileError (naming the file) when it cannot be read."""
    shown = str(path)
    try:
        with open(path, "rb") as f:
            # bytes, then decoded: the text is kept exactly as in the file (CRLF included)
            data = f.read(READ_LIMIT + 1)
        if len(data) > READ_LIMIT:
            raise RobotFileError(shown, None, f"larger than {READ_LIMIT // 2**20} MB: not a {what}")
        return data.decode("utf-8")
    except IsADirectoryError:
        raise RobotFileError(shown, None, f"is a directory, not a {what}") from None
    except OSError as exc:
        from ..run.files import why_missing

        raise RobotFileError(shown, None, why_missing(path) or f"cannot read: {exc}") from None
    except UnicodeDecodeError as exc:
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
    dim = len(next(iter(points.values())))
    platform = _platform(c, data, points, dim)
    cable_defaults = _cable_defaults(c, data)
    tension = _tension(c, data.get("tension"), "tension", line(data, "tension"), dict(DEFAULT_TENSION))
    cables = _cables(c, data, points, platform, cable_defaults, tension)
    center, radius = _force(c, data, dim)
    moment_center, moment_radius = _moment(c, data, dim, bool(platform))
    grid = _grid(c, data, dim, rigid=bool(platform))
    orientation = _orientation(c, data, dim, bool(platform), grid)
    return Robot(
        name=name,
        description=description.strip(),
        points=points,
        platform=platform,
        cables=cables,
        force_center=center,
        force_radius=radius,
        moment_center=moment_center,
        moment_radius=moment_radius,
        orientation=orientation,
        grid=grid,
        source=text,
        path=path,
    )


def _points(c: _Checker, data: _Map) -> dict[str, tuple[float, ...]]:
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
        if not _NAME.match(pname):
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


def _platform(c: _Checker, data: _Map, points: dict, dim: int) -> dict[str, tuple[float, ...]]:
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
        if not _NAME.match(pname):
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


def _cable_defaults(c: _Checker, data: _Map) -> dict[str, float]:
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


def _modulus(c: _Checker, value: Any, key: str, line: int | None) -> float:
    """E [Pa] or A [m^2]: > 0 and within LIMITS["modulus"]."""
    v = _positive(c, value, key, line)
    lo, hi = LIMITS["modulus"]
    if not lo <= v <= hi:
        c.fail(key, f"{v:g} is out of range: between {lo:g} and {hi:g}", line)
    return v


def _check_ea(c: _Checker, props: dict[str, float], key: str, line: int | None) -> None:
    lo, hi = LIMITS["EA"]
    ea = props["E"] * props["A"]
    if not lo <= ea <= hi:
        c.fail(key, f"E A = {ea:g} N is out of range: between {lo:g} and {hi:g} N", line)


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
            out[k] = c.number(raw[k], f"{key}.{k}", c.line_of(raw, k), LIMITS["tension"], " N")
    if out["min"] < 0:
        c.fail(f"{key}.min", f"must be >= 0, got {out['min']:g}", c.line_of(raw, "min"))
    if not out["min"] < out["max"]:
        c.fail(f"{key}", f"needs min < max, got min {out['min']:g} and max {out['max']:g}", line)
    return out


def _cables(
    c: _Checker, data: _Map, points: dict, platform: dict, defaults: dict[str, float], tension: dict[str, float]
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
            ten = _tension(c, item.get("tension"), f"{key}.tension", c.line_of(item, "tension"), tension)
            route_raw, key, route_line = item["route"], f"{key}.route", c.line_of(item, "route")
        else:
            route_raw, route_line = item, item_line
        route = _route(c, route_raw, key, route_line, points, platform)
        cables.append(Cable(route=route, E=props["E"], A=props["A"], tmin=ten["min"], tmax=ten["max"]))
    return tuple(cables)


MAX_ROUTE = 64  # points in a route


def _route(c: _Checker, raw: Any, key: str, line: int | None, points: dict, platform: dict) -> tuple[str, ...]:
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
        hint = _closest(name, tuple(points) + tuple(moving))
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


def _force(c: _Checker, data: _Map, dim: int = 2) -> tuple[tuple[float, ...], float]:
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


def _moment(c: _Checker, data: _Map, dim: int, rigid: bool) -> tuple[tuple[float, ...], float]:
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


def _orientation(c: _Checker, data: _Map, dim: int, rigid: bool, grid: Grid) -> tuple[float, ...]:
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


def _grid(c: _Checker, data: _Map, dim: int = 2, rigid: bool = False) -> Grid:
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


MAX_AXIS = 10_000_000  # grid points per axis
MAX_POINTS = 2**36  # about 7e10 grid points, a 2 TB result file


MIN_SPACING = 1e-9  # m (rad for phi): grid points closer than a nanometre measure nothing
MIN_RELATIVE_SPACING = 1e-12  # of the largest coordinate: the points stay distinct numbers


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
