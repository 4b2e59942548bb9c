"""The study file: YAML in, a validated ``Study`` (a design family) out, with the robot file's
checks and messages (``robot.validate``): every problem a RobotFileError naming the file, the
key and the line. A family far too large is refused from its counts alone, before its designs
are listed.
"""

from __future__ import annotations

import math
from dataclasses import replace
from itertools import combinations
from pathlib import Path
from typing import Any

from ..errors import RobotFileError
from ..robot.lines import LineMap, load_yaml
from ..robot.model import END_EFFECTOR, Robot
from ..robot.schema import LIMITS, load_robot, read_input
from ..robot.validate import (
    DEFAULT_TENSION,
    NAME_PATTERN,
    Checker,
    closest_hint,
    read_cable,
    read_force,
    read_grid,
    read_tension,
)
from .study_plan import COUNT_CAP, DEFAULT_MAX_DESIGNS, MATCH_RTOL, SHAPES, Family, Study, design_lower_bound

DEFAULT_CASES = tuple(f"case{i}" for i in range(1, 7))  # the paper's; located in the family if they belong
DEFAULT_GRID_N = 101  # a study is many sweeps: a coarse grid by default
DEFAULT_GRID_N_3D = 21  # a spatial family: 21^3 = 9261 points a design
_TOP_KEYS = (
    "name",
    "description",
    "anchors",
    "cables",
    "shapes",
    "symmetry",
    "mirror",
    "cable",
    "tension",
    "force",
    "grid",
    "cases",
    "max_designs",
)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; RobotFileError names the file, the key and the line."""
    return parse_study(read_input(path, "study file"), str(path))


def resolve_study(name: str) -> Path:
    """A study argument as a path: an existing file, else a bundled study's name."""
    from ..robot.bundled import resolve

    return resolve(name, kind="study")


def parse_study(text: str, path: str = "<study>") -> Study:
    """Validate study YAML text; ``path`` names the file in messages and anchors ``cases``."""
    if not text.strip():
        raise RobotFileError(path, None, "file is empty")
    data = load_yaml(text, path)
    c = Checker(path)
    if not isinstance(data, dict):
        c.fail(None, "the top level must be a mapping (name:, anchors:, cables:, ...)", getattr(data, "line", 1))
    if "points" in data and "anchors" not in data:
        robot_file = "this is a robot file, not a study file (which names anchors:); sweep it with `cdprstiff sweep`"
        c.fail("points", robot_file, c.line_of(data, "points"))
    c.mapping(data, "", _TOP_KEYS, data.line)
    line = c.line_of
    for key in ("name", "anchors", "cables"):
        if key not in data:
            c.fail(key, "required key is missing", 1)
    name = data["name"]
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        c.fail("name", f"must be letters, digits, _ and - only, got {name!r}", line(data, "name"))
    description = data.get("description", "") or ""
    if not isinstance(description, str):
        c.fail("description", "must be text", line(data, "description"))

    n_cables = c.integer(data["cables"], "cables", line(data, "cables"))
    if n_cables < 2:
        c.fail("cables", f"at least 2 cables are needed, got {n_cables}", line(data, "cables"))
    shapes = _shapes(c, data)
    symmetry = 1
    if "symmetry" in data:
        symmetry = c.integer(data["symmetry"], "symmetry", line(data, "symmetry"))
        if symmetry < 1:
            c.fail("symmetry", f"the order of the rotation is an integer >= 1, got {symmetry}", line(data, "symmetry"))
    if n_cables % symmetry:
        c.fail(
            "symmetry",
            f"{n_cables} cables cannot be tied in groups of {symmetry} (cable i+1 is cable i rotated by "
            f"{360 / symmetry:g} degrees): the number of cables must be a multiple of the order",
            line(data, "symmetry"),
        )
    mirror = data.get("mirror", False)
    if not isinstance(mirror, bool):
        c.fail("mirror", f"expected true or false, got {mirror!r}", line(data, "mirror"))
    max_designs = DEFAULT_MAX_DESIGNS
    if "max_designs" in data:
        max_designs = c.integer(data["max_designs"], "max_designs", line(data, "max_designs"))
        if max_designs < 1:
            c.fail("max_designs", f"must be >= 1, got {max_designs}", line(data, "max_designs"))
    # Count before enumerating: a family far too large is refused now, in microseconds,
    # from the number of anchors alone (listing its cables could take minutes and gigabytes).
    k = _anchor_count(c, data)
    at_least, routes = design_lower_bound(k, shapes, n_cables, symmetry, mirror)
    if at_least > max_designs and routes > CHEAP_ROUTES:
        shown = f"at least {at_least}" if at_least < COUNT_CAP else "more than 1e30"
        c.fail(
            "max_designs",
            f"the family has {shown} designs ({k} anchors), more than {max_designs}: add a symmetry, "
            "use fewer anchors or shapes, or raise max_designs",
            line(data, "max_designs") if "max_designs" in data else None,
        )

    names, points = _anchors(c, data)
    tol = MATCH_RTOL * max(1.0, max(abs(v) for xy in points for v in xy))
    rotation: tuple[int, ...] = ()
    if symmetry > 1:
        angle = 2 * math.pi / symmetry
        cs, sn = math.cos(angle), math.sin(angle)
        turned = [(cs * p[0] - sn * p[1], sn * p[0] + cs * p[1], *p[2:]) for p in points]  # about z
        rotation, lost = _permutation(points, turned, tol)
        if lost is not None:
            c.fail(
                "symmetry",
                f"rotating the anchors by {360 / symmetry:g} degrees about the origin does not map them onto "
                f"themselves ({names[lost]} goes to a point that is not an anchor)",
                line(data, "symmetry"),
            )
    reflection: tuple[int, ...] = ()
    if mirror:
        reflection, lost = _permutation(points, [(p[0], -p[1], *p[2:]) for p in points], tol)
        if lost is not None:
            c.fail(
                "mirror",
                f"the anchors are not symmetric about the x axis ({names[lost]} mirrored in y -> -y is not an "
                "anchor), so mirror images cannot be identified",
                line(data, "mirror"),
            )

    material = read_cable(c, data)
    tension = read_tension(c, data.get("tension"), "tension", line(data, "tension"), dict(DEFAULT_TENSION))
    dim = len(points[0])
    center, radius = read_force(c, data, dim)
    grid = read_grid(c, data, dim)
    raw_grid = data.get("grid") or {}
    if "n" not in raw_grid:  # a study is many sweeps: coarser defaults than a sweep's
        default = DEFAULT_GRID_N if dim == 2 else DEFAULT_GRID_N_3D
        grid = replace(
            grid,
            nx=grid.nx if "nx" in raw_grid else default,
            ny=grid.ny if "ny" in raw_grid else default,
            nz=(grid.nz if "nz" in raw_grid else default) if dim == 3 else 1,
        )
    cases = _cases(c, data, path, dim)

    study = Study(
        name=name,
        description=description.strip(),
        anchor_names=tuple(names),
        anchors=tuple(points),
        n_cables=n_cables,
        shapes=shapes,
        symmetry=symmetry,
        mirror=mirror,
        E=material["E"],
        A=material["A"],
        tmin=tension["min"],
        tmax=tension["max"],
        force_center=center,
        force_radius=radius,
        grid=grid,
        rotation=rotation,
        reflection=reflection,
        cases=cases,
        max_designs=max_designs,
        source=text,
        path=path,
    )
    count = Family(study).count()
    if count == 0:
        c.fail("shapes", f"no route of these shapes fits on {len(points)} anchors", line(data, "shapes"))
    if count > max_designs:
        c.fail(
            "max_designs",
            f"the family has {count} designs{' (before pairing mirror images)' if mirror else ''}, more than "
            f"{max_designs}: add a symmetry, use fewer anchors or shapes, or raise max_designs",
            line(data, "max_designs") if "max_designs" in data else None,
        )
    return study


_ANCHORS_WHAT = (
    "{circle: {count: K, radius: r, phase: rad, height: z}} (or circles: a list of them), a list of [x, y] "
    "or [x, y, z], or a mapping of names to them"
)
CHEAP_ROUTES = 20_000  # routes listed in well under a second: below, the exact count is made


def _circles(c: Checker, data: LineMap) -> list[tuple[LineMap, int, str]]:
    """The circles of ``anchors: {circle: ...}`` or ``anchors: {circles: [...]}``: (mapping,
    count, key) each."""
    raw, line = data["anchors"], c.line_of(data, "anchors")
    c.mapping(raw, "anchors", ("circle", "circles"), line)
    if ("circle" in raw) == ("circles" in raw):
        c.fail("anchors", "give circle: (one circle) or circles: (a list), not both", line)
    if "circle" in raw:
        items, keys = [raw["circle"]], ["anchors.circle"]
    else:
        if not isinstance(raw["circles"], list) or not raw["circles"]:
            c.fail("anchors.circles", "must be a list of {count, radius, phase, height}", c.line_of(raw, "circles"))
        items = raw["circles"]
        keys = [f"anchors.circles[{i}]" for i in range(len(items))]
    out = []
    for item, key in zip(items, keys, strict=True):
        circle = c.mapping(item, key, ("count", "radius", "phase", "height"), line)
        if "count" not in circle:
            c.fail(f"{key}.count", "required key is missing", line)
        count = c.integer(circle["count"], f"{key}.count", c.line_of(circle, "count"))
        if count < 1 or (count < 2 and len(items) == 1):
            c.fail(f"{key}.count", f"at least 2 anchors are needed, got {count}", c.line_of(circle, "count"))
        out.append((circle, count, key))
    heights = {"height" in circle for circle, _, _ in out}
    if len(heights) > 1:
        c.fail("anchors", "give every circle a height (a spatial family) or none (a planar one)", line)
    return out


def _circular(raw: Any) -> bool:
    return isinstance(raw, dict) and (isinstance(raw.get("circle"), dict) or "circles" in raw)


def _anchor_count(c: Checker, data: LineMap) -> int:
    """How many anchors the study file names, without making them."""
    raw = data["anchors"]
    if _circular(raw):
        return sum(count for _, count, _ in _circles(c, data))
    if not isinstance(raw, dict | list):
        c.fail("anchors", f"must be {_ANCHORS_WHAT}", c.line_of(data, "anchors"))
    if len(raw) < 2:
        c.fail("anchors", f"at least 2 anchors are needed, got {len(raw)}", c.line_of(data, "anchors"))
    return len(raw)


def _anchors(c: Checker, data: LineMap) -> tuple[list[str], list[tuple[float, ...]]]:
    raw, line = data["anchors"], c.line_of(data, "anchors")
    what = _ANCHORS_WHAT
    limit = LIMITS["coordinate"]
    if _circular(raw):
        names, points = [], []
        for circle, count, key in _circles(c, data):
            radius = c.positive(circle.get("radius", 1.0), f"{key}.radius", c.line_of(circle, "radius"))
            phase = c.number(circle.get("phase", 0.0), f"{key}.phase", c.line_of(circle, "phase"), LIMITS["angle"])
            if radius > limit:
                c.fail(f"{key}.radius", f"{radius:g} is out of range: at most {limit:g} m", c.line_of(circle, "radius"))
            height = () if "height" not in circle else (c.number(circle["height"], f"{key}.height", None, limit),)
            for k in range(count):
                a = phase + 2 * math.pi * k / count
                names.append(f"A{len(names)}")
                points.append((radius * math.cos(a), radius * math.sin(a), *height))
    elif isinstance(raw, dict | list):
        items = list(raw.items()) if isinstance(raw, dict) else [(f"A{k}", v) for k, v in enumerate(raw)]
        names, points = [], []
        sizes = [len(v) for _, v in items if isinstance(v, list) and len(v) in (2, 3)]
        dim = max((2, 3), key=lambda d: (sizes.count(d), sizes[:1] == [d])) if sizes else 2
        for k, (pname, value) in enumerate(items):
            key = f"anchors.{pname}" if isinstance(raw, dict) else f"anchors[{k}]"
            where = c.line_of(raw, pname if isinstance(raw, dict) else k)
            if isinstance(raw, dict) and (pname == END_EFFECTOR or not NAME_PATTERN.match(pname)):
                c.fail(key, "anchor names are letters, digits, _ and - only, and not P", where)
            if isinstance(value, list) and len(value) in (2, 3) and len(value) != dim:
                c.fail(key, f"has {len(value)} coordinates where the other anchors have {dim}", where)
            names.append(pname)
            points.append(c.vector(value, key, where, (dim,), "[x, y]" if dim == 2 else "[x, y, z]", limit, " m"))
    else:
        c.fail("anchors", f"must be {what}", line)
    if len(points) < 2:
        c.fail("anchors", f"at least 2 anchors are needed, got {len(points)}", line)
    tol = MATCH_RTOL * max(1.0, max(abs(v) for xy in points for v in xy))
    for i, j in combinations(range(len(points)), 2):
        if math.dist(points[i], points[j]) <= tol:
            c.fail("anchors", f"{names[i]} and {names[j]} are the same point", line)
    return names, points


def _shapes(c: Checker, data: LineMap) -> tuple[str, ...]:
    allowed = ", ".join(f"{k} [{', '.join(v)}]" for k, v in SHAPES.items())
    if "shapes" not in data:
        return tuple(SHAPES)
    raw, line = data["shapes"], c.line_of(data, "shapes")
    if not isinstance(raw, list) or not raw:
        c.fail("shapes", f"must be a non-empty list of route shapes: {allowed}", line)
    by_pattern = {v: k for k, v in SHAPES.items()}
    out: list[str] = []
    for j, item in enumerate(raw):
        key, at = f"shapes[{j}]", c.line_of(raw, j)
        if isinstance(item, str) and item in SHAPES:
            shape = item
        elif isinstance(item, list) and tuple(str(s) for s in item) in by_pattern:
            shape = by_pattern[tuple(str(s) for s in item)]
        else:
            hint = closest_hint(item, tuple(SHAPES)) if isinstance(item, str) else ""
            c.fail(key, f"unknown route shape {item!r}{hint}; allowed: {allowed}", at)
        if shape in out:
            c.fail(key, f"{shape} is listed twice", at)
        out.append(shape)
    return tuple(out)


def _cases(c: Checker, data: LineMap, path: str, dim: int = 2) -> tuple[Robot, ...]:
    from ..robot.bundled import resolve

    raw = data.get("cases", list(DEFAULT_CASES) if dim == 2 else [])  # the paper's cases are planar
    line = c.line_of(data, "cases")
    if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
        c.fail("cases", "must be a list of robot files or bundled robot names (e.g. [case1, case3])", line)
    base = Path(path).parent
    robots = []
    for j, item in enumerate(raw):
        candidate = base / item
        try:
            where = candidate if not Path(item).is_absolute() and candidate.is_file() else resolve(item)
        except RobotFileError:
            c.fail(f"cases[{j}]", f"no robot file or bundled robot {item!r}", c.line_of(raw, j))
        if not where.is_file():
            c.fail(f"cases[{j}]", f"no robot file or bundled robot {item!r}", c.line_of(raw, j))
        robot = load_robot(where)
        if robot.rigid or robot.dim != dim:  # a family of point masses (Study.robot_class)
            kind = "planar" if dim == 2 else "spatial"
            c.fail(f"cases[{j}]", f"{item} is a {robot.robot_class.replace('_', ' ')}; the family is {kind}", line)
        robots.append(robot)
    return tuple(robots)


def _permutation(points, mapped, tol) -> tuple[tuple[int, ...], int | None]:
    """Where each mapped point lands among ``points``; the first lost one's index, if any."""
    out = []
    for k, q in enumerate(mapped):
        near = [j for j, p in enumerate(points) if math.dist(p, q) <= tol]
        if not near:
            return (), k
        out.append(near[0])
    return tuple(out), None


# ---------------------------------------------------------------- cables and designs
