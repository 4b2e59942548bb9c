"""Robots drawn with matplotlib: frame, platform at a pose, cable routes, in the plane or in 3-D.

Imported only by the commands that draw (``plot``, ``show --plot``, ``paper --figures``).
A spatial robot is drawn either in 3-D (``draw_robot_3d``) or as its projection onto the xy
plane (``draw_robot_2d``, under a z-slice of a result).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.ticker import MaxNLocator

from ..classes import class_of
from ..errors import CdprError
from ..kernels.geometry import rotation_matrix
from ..robot.schema import END_EFFECTOR, LIMITS, Robot
from .probe import coincident_points

# one colour per cable; blue is left to the workspace regions
CABLE_COLOURS = ("#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#7f7f7f")
_PLATFORM_FILL = "#d9d9d9"
_PLATFORM_EDGE = "#404040"
_GRID_EDGE = "#4a7ab5"
# line styles of a route's segments: ground to platform (its length changes), ground to ground
# (passive, over pulleys of the frame), platform to platform (passive, moves with the platform)
_STYLES = {"active": "-", "passive": (0, (4, 2)), "platform": (0, (1, 1.5))}
SAMPLE_N = {2: 41, 3: 15}  # grid points per axis of the search for a sample pose, by dimension


@dataclass(frozen=True)
class Pose:
    """Where a robot is drawn.

    position : (x, y) or (x, y, z) [m], of P or of the platform origin
    orientation : () for a point mass, (phi,) planar or (roll, pitch, yaw) spatial [rad]
    how : how the pose was chosen, said in the figure ("given", "the WCW grid point nearest
        the grid centre", ...)
    """

    position: tuple[float, ...]
    orientation: tuple[float, ...] = ()
    how: str = "given"

    def text(self) -> str:
        """``P = (0, 0) m`` or ``platform at (0.1, 0) m, phi 5 deg``."""
        # round-off of a linspace (-2.2e-16) is 0
        at = "(" + ", ".join(f"{v:.3g}" if abs(v) > 1e-12 else "0" for v in self.position) + ") m"
        if not self.orientation:
            return f"{END_EFFECTOR} = {at}"
        if len(self.orientation) == 1:
            return f"platform at {at}, phi {math.degrees(self.orientation[0]):.3g} deg"
        roll, pitch, yaw = (math.degrees(v) for v in self.orientation)
        return f"platform at {at}, roll {roll:.3g}, pitch {pitch:.3g}, yaw {yaw:.3g} deg"

    def note(self) -> str:
        """The pose and how it was chosen: one line for a figure."""
        return f"{self.text()}" + ("" if self.how == "given" else f": {self.how}")


# ---------------------------------------------------------------- poses


def default_orientation(robot: Robot) -> tuple[float, ...]:
    """The sweep's fixed orientation of a rigid body (() for a point mass)."""
    if not robot.rigid:
        return ()
    return tuple(robot.orientation) or ((0.0,) if robot.dim == 2 else (0.0, 0.0, 0.0))


def check_pose(robot: Robot, position=None, orientation=None) -> None:
    """CdprError unless ``position`` (x, y) or (x, y, z) and ``orientation`` fit the robot's class."""
    if position is not None:
        if len(position) != robot.dim and not (robot.dim == 3 and len(position) == 2):
            want = "X,Y" if robot.dim == 2 else "X,Y,Z (or X,Y)"
            raise CdprError(f"--pose: {robot.name} is {_dims(robot)}: give {want}, got {len(position)} values")
        limit = LIMITS["coordinate"]
        if not all(math.isfinite(v) and abs(v) <= limit for v in position):
            raise CdprError(f"--pose: coordinates must be finite numbers within {limit:g} m, got {tuple(position)}")
    if orientation is not None:
        want = class_of(robot).orientation_size or None
        if want is None:
            raise CdprError(f"an orientation is for rigid bodies; {robot.name} is a {_class(robot)}")
        option = "--phi" if want == 1 else "--orientation"
        if len(orientation) != want:
            raise CdprError(f"{option}: {robot.name} is a {_class(robot)}: give {want} angle(s)")
        limit = LIMITS["angle"]
        if not all(math.isfinite(v) and abs(v) <= limit for v in orientation):
            raise CdprError(f"{option}: angles must be finite numbers within {limit:g} rad, got {tuple(orientation)}")


def _dims(robot: Robot) -> str:
    return "planar" if robot.dim == 2 else "spatial"


def _class(robot: Robot) -> str:
    return robot.robot_class.replace("_", " ")


def robot_pose(robot: Robot, orientation: tuple[float, ...] | None = None) -> Pose:
    """A sample pose for drawing: the WCW point nearest the grid centre, on a coarse grid of
    the robot's box (``SAMPLE_N`` points per axis), at ``orientation`` (default: the sweep's).
    The centre itself when no point of that grid is in the WCW."""
    from ..kernels.compiled import evaluate_points
    from ..kernels.geometry import geometry_from_robot

    g = robot.grid
    orientation = default_orientation(robot) if orientation is None else tuple(orientation)
    n = SAMPLE_N[robot.dim]
    ranges = [g.x, g.y] + ([g.z] if robot.dim == 3 else [])
    axes = [np.linspace(lo, hi, n) for lo, hi in ranges]
    mesh = [a.reshape(-1) for a in np.meshgrid(*axes, indexing="ij")]
    poses = dict(zip(("x", "y", "z"), mesh, strict=False))
    key = class_of(robot).orientation_key
    if key == "phi":
        poses["phi"] = np.full(mesh[0].size, orientation[0])
    elif key is not None:
        poses[key] = np.asarray(orientation, dtype=float)
    with np.errstate(all="ignore"):
        wcw = evaluate_points(geometry_from_robot(robot), poses)["wcw"].astype(bool)
    centre = np.array([(lo + hi) / 2 for lo, hi in ranges])
    if not wcw.any():
        return Pose(tuple(float(v) for v in centre), orientation, "the grid centre (no sample point is in the WCW)")
    inside = np.stack(mesh, axis=1)[wcw]
    best = inside[int(np.argmin(((inside - centre) ** 2).sum(axis=1)))]
    return Pose(tuple(float(v) for v in best), orientation, "the WCW point nearest the grid centre")


def sample_position(xs: np.ndarray, ys: np.ndarray, inside: np.ndarray, centre) -> tuple[float, float] | None:
    """The grid point of ``inside`` (ny, nx) nearest ``centre`` (x, y), or None when none is inside."""
    iy, ix = np.nonzero(inside)
    if iy.size == 0:
        return None
    d = (xs[ix] - centre[0]) ** 2 + (ys[iy] - centre[1]) ** 2
    k = int(np.argmin(d))
    return float(xs[ix[k]]), float(ys[iy[k]])


# ---------------------------------------------------------------- geometry of a drawing


def world_points(robot: Robot, pose: Pose) -> dict[str, np.ndarray]:
    """Every point of a route in the world frame at ``pose``: ground points as given,
    platform points (``P`` for a point mass) at position + R body [m]."""
    dim = robot.dim
    position = np.zeros(dim)
    position[: len(pose.position)] = pose.position[:dim]
    rot = rotation_matrix(robot.robot_class, pose.orientation or None)
    out = {name: np.asarray(xy, dtype=float) for name, xy in robot.points.items()}
    for name, body in robot.platform_points().items():
        out[name] = position + rot @ np.asarray(body, dtype=float)
    return out


def segment_kind(robot: Robot, a: str, b: str) -> str:
    """``active`` (ground to platform), ``passive`` (ground to ground) or ``platform``."""
    plat = robot.platform_points()
    if (a in plat) != (b in plat):
        return "active"
    return "platform" if a in plat else "passive"


def winch(robot: Robot, route: tuple[str, ...]) -> str:
    """A route runs from its winch; written from the platform, the winch is its far end."""
    plat = robot.platform_points()
    grounds = [n for n in route if n not in plat]
    return route[0] if route[0] not in plat else grounds[-1]


def platform_pulleys(robot: Robot, route: tuple[str, ...]) -> list[str]:
    """Platform points a route runs over (not where it ends): the pulleys of a differential."""
    plat = robot.platform_points()
    return [n for n in route[1:-1] if n in plat and robot.rigid]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of 2-D points (k, 2), counter-clockwise (monotone chain)."""
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segment_key(pa, pb) -> tuple:
    # rounded, so that coincident points named twice give one key
    ends = (tuple(round(float(v), 9) for v in p) for p in (pa, pb))
    return tuple(sorted(ends))


def _shared_segments(routes) -> dict[tuple, set[int]]:
    """Which cables run along each drawn segment (coincident ground points make cables overlap)."""
    out: dict[tuple, set[int]] = {}
    for i, at in enumerate(routes):
        for pa, pb in itertools.pairwise(at):
            out.setdefault(_segment_key(pa, pb), set()).add(i)
    return out


def _centre(robot: Robot) -> tuple[float, float]:
    g = robot.grid
    return (g.x[0] + g.x[1]) / 2, (g.y[0] + g.y[1]) / 2


def cable_label(i: int, route) -> str:
    return f"cable {i + 1}: {'-'.join(route)}"


# ---------------------------------------------------------------- in the plane (or projected on it)


def frame_patch(robot: Robot):
    """The frame in the xy plane: the circle through every ground point about the grid centre
    (a planar robot whose ground points lie on one), else the convex hull of the ground points
    (projected), else the grid's rectangle."""
    cx, cy = _centre(robot)
    xy = np.array([p[:2] for p in robot.points.values()], dtype=float)
    radii = np.hypot(xy[:, 0] - cx, xy[:, 1] - cy)
    r = float(radii.max())
    style = {"fill": False, "color": "0.25", "lw": 1.0, "zorder": 3}
    if robot.dim == 2 and r > 0 and radii.max() - radii.min() <= 1e-6 * r:
        return Circle((cx, cy), r, **style)
    hull = convex_hull(xy)
    if len(hull) >= 3:
        return Polygon(hull, closed=True, **style)
    g = robot.grid
    return Rectangle((g.x[0], g.y[0]), g.x[1] - g.x[0], g.y[1] - g.y[0], **style)


def set_limits(ax, robot: Robot) -> None:
    """Equal scale; the grid and every ground point in view, x and y labelled."""
    g = robot.grid
    xs = [*g.x, *(p[0] for p in robot.points.values())]
    ys = [*g.y, *(p[1] for p in robot.points.values())]
    pad = 0.08 * max(max(xs) - min(xs), max(ys) - min(ys))
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_robot_2d(
    ax, robot: Robot, pose: Pose, handles: list | None = None, *, light: bool = False, grid_box: bool = False
) -> None:
    """The robot in the xy plane (a spatial robot projected onto it): frame, ground points
    labelled, the platform (the convex hull of its body points) at ``pose``, each cable's route
    in its own colour.

    Active segments are solid, passive ones dashed (ground to ground) or dotted (on the
    platform); a square marks each cable's winch, a ring each platform pulley. ``light`` thins
    the cables and leaves the platform points unlabelled, so that a colour map stays readable
    under them. ``grid_box`` draws the grid's rectangle (dashed). Legend entries go into
    ``handles``.
    """
    handles = [] if handles is None else handles
    ax.add_patch(frame_patch(robot))
    if grid_box:
        g = robot.grid
        ax.add_patch(
            Rectangle(
                (g.x[0], g.y[0]),
                g.x[1] - g.x[0],
                g.y[1] - g.y[0],
                fill=False,
                ec=_GRID_EDGE,
                lw=0.9,
                ls=(0, (3, 3)),
                zorder=2,
            )
        )
        handles.append(Line2D([], [], color=_GRID_EDGE, lw=0.9, ls=(0, (3, 3)), label="grid"))
    at = {name: p[:2] for name, p in world_points(robot, pose).items()}
    if robot.rigid:
        _draw_platform_2d(ax, robot, at, light=light)
    lw, alpha = (1.0, 0.85) if light else (1.6, 1.0)
    routes = [[at[name] for name in c.route] for c in robot.cables]
    sharing = _shared_segments(routes)
    pulleys = False
    for i, (cable, points) in enumerate(zip(robot.cables, routes, strict=True)):
        colour = CABLE_COLOURS[i % len(CABLE_COLOURS)]
        for (a, b), pa, pb in zip(cable.segments(), points[:-1], points[1:], strict=True):
            # a segment that later cables share is drawn wider, so that it shows around theirs
            later = sum(j > i for j in sharing[_segment_key(pa, pb)])
            ax.plot(
                [pa[0], pb[0]],
                [pa[1], pb[1]],
                color=colour,
                lw=lw + (1.3 if light else 2.2) * later,
                alpha=alpha,
                ls=_STYLES[segment_kind(robot, a, b)],
                zorder=4,
                solid_capstyle="round",
            )
        for name in platform_pulleys(robot, cable.route):
            pulleys = True
            ax.plot(*at[name], marker="o", ms=7, mfc="none", mec=colour, mew=1.4, zorder=6)
        ax.plot(*at[winch(robot, cable.route)], marker="s", ms=7, color=colour, mec="black", mew=0.6, zorder=5)
        handles.append(Line2D([], [], color=colour, lw=1.6, marker="s", ms=5, label=cable_label(i, cable.route)))
    if pulleys:
        handles.append(Line2D([], [], ls="none", marker="o", ms=6, mfc="none", mec="0.2", label="platform pulley"))
    _label_ground_points(ax, robot)
    origin = pose.position[:2]
    ax.plot(*origin, marker="o" if not robot.rigid else "+", ms=6, mew=1.5, color="black", zorder=7)
    if not robot.rigid:
        ax.annotate(
            END_EFFECTOR, origin, xytext=(5, 5), textcoords="offset points", fontsize=9, weight="bold", zorder=7
        )
    handles.append(
        Line2D([], [], ls="none", marker="+" if robot.rigid else "o", ms=6, mew=1.5, color="black", label=pose.note())
    )


def _draw_platform_2d(ax, robot: Robot, at: dict[str, np.ndarray], *, light: bool) -> None:
    """The platform: the convex hull of its body points, filled, and a dot at each."""
    xy = np.array([at[name] for name in robot.platform])
    hull = convex_hull(xy)
    if len(hull) >= 3:
        ax.add_patch(Polygon(hull, closed=True, fc=_PLATFORM_FILL, ec=_PLATFORM_EDGE, lw=1.0, alpha=0.9, zorder=4.5))
    elif len(hull) == 2:
        ax.plot(hull[:, 0], hull[:, 1], color=_PLATFORM_EDGE, lw=2.5, zorder=4.5)
    ax.plot(xy[:, 0], xy[:, 1], ls="none", marker="o", ms=2.5, color=_PLATFORM_EDGE, zorder=6)
    if light:
        return
    centre = xy.mean(axis=0)
    for name, (x, y) in zip(robot.platform, xy, strict=True):
        dx, dy = x - centre[0], y - centre[1]
        norm = math.hypot(dx, dy)
        ux, uy = (dx / norm, dy / norm) if norm > 0 else (0.0, 1.0)
        ax.annotate(
            name, (x, y), xytext=(7 * ux, 7 * uy), textcoords="offset points", ha="center", va="center", fontsize=6
        )


def _label_ground_points(ax, robot: Robot) -> None:
    """A dot and a label outward from the centre for each place in the xy plane; coincident
    names share one label (``E1=B2``), names one above the other too (``A1/A5``)."""
    same = {name: group for group in coincident_points(robot) for name in group}
    places: dict[tuple, list[list[str]]] = {}
    done: set[str] = set()
    for name, p in robot.points.items():
        if name in done:
            continue
        group = same.get(name, [name])
        done.update(group)
        places.setdefault((round(p[0], 9), round(p[1], 9)), []).append(group)
    cx, cy = _centre(robot)
    for (x, y), groups in places.items():
        ax.plot(x, y, marker="o", ms=4, color="black", zorder=5)
        dx, dy = x - cx, y - cy
        norm = math.hypot(dx, dy)
        ux, uy = (dx / norm, dy / norm) if norm > 0 else (0.0, 1.0)
        ha = "left" if ux > 0.35 else "right" if ux < -0.35 else "center"
        va = "bottom" if uy > 0.35 else "top" if uy < -0.35 else "center"
        ax.annotate(
            "/".join("=".join(g) for g in groups),
            (x, y),
            xytext=(9 * ux, 9 * uy),
            textcoords="offset points",
            ha=ha,
            va=va,
            fontsize=8,
            zorder=6,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75},
        )


# ---------------------------------------------------------------- in 3-D


def _corners(lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """The 8 corners of the axis-aligned box [lo, hi] (3,), corner 4 i + 2 j + k taking x from
    (lo, hi)[i], y from (lo, hi)[j], z from (lo, hi)[k]."""
    ends = (lo, hi)
    return [np.array([ends[i][0], ends[j][1], ends[k][2]]) for i in (0, 1) for j in (0, 1) for k in (0, 1)]


def _box_edges(lo: np.ndarray, hi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The 12 edges of the axis-aligned box [lo, hi] (3,)."""
    return [(a, b) for a, b in itertools.combinations(_corners(lo, hi), 2) if np.count_nonzero(a != b) == 1]


# the faces of a box as cycles of corner indices (see _corners)
_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def draw_robot_3d(ax, robot: Robot, pose: Pose, handles: list | None = None) -> None:
    """A spatial robot in 3-D axes (mplot3d): the frame (the box of the ground points), the
    grid's box (dashed), the ground points labelled, the platform at ``pose`` (its body points
    and the edges of their box in the body frame) and every cable's route (active segments
    solid, passive dashed, on the platform dotted; a square at each winch, a ring at each
    platform pulley)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    handles = [] if handles is None else handles
    ground = np.array(list(robot.points.values()), dtype=float)
    lo, hi = ground.min(axis=0), ground.max(axis=0)
    for a, b in _box_edges(lo, hi):
        ax.plot(*np.stack([a, b]).T, color="0.55", lw=0.8, zorder=1)
    handles.append(Line2D([], [], color="0.55", lw=0.8, label="frame (box of the ground points)"))
    g = robot.grid
    glo, ghi = np.array([g.x[0], g.y[0], g.z[0]]), np.array([g.x[1], g.y[1], g.z[1]])
    for a, b in _box_edges(glo, ghi):
        ax.plot(*np.stack([a, b]).T, color=_GRID_EDGE, lw=0.8, ls=(0, (3, 3)))
    handles.append(Line2D([], [], color=_GRID_EDGE, lw=0.8, ls=(0, (3, 3)), label="grid"))

    at = world_points(robot, pose)
    if robot.rigid:
        body = np.array(list(robot.platform.values()), dtype=float)
        blo, bhi = body.min(axis=0), body.max(axis=0)
        rot = rotation_matrix(robot.robot_class, pose.orientation or None)
        position = np.asarray(pose.position, dtype=float)
        wc = [position + rot @ c for c in _corners(blo, bhi)]
        faces = [[wc[i] for i in face] for face in _FACES]
        ax.add_collection3d(
            Poly3DCollection(faces, facecolor=_PLATFORM_FILL, edgecolor=_PLATFORM_EDGE, lw=0.6, alpha=0.35)
        )
        pts = np.array([at[n] for n in robot.platform])
        ax.scatter(*pts.T, s=6, color=_PLATFORM_EDGE, depthshade=False)
        handles.append(Patch(facecolor=_PLATFORM_FILL, edgecolor=_PLATFORM_EDGE, label="platform (box of its points)"))
    pulleys = False
    for i, cable in enumerate(robot.cables):
        colour = CABLE_COLOURS[i % len(CABLE_COLOURS)]
        for a, b in cable.segments():
            seg = np.stack([at[a], at[b]])
            ax.plot(*seg.T, color=colour, lw=1.5, ls=_STYLES[segment_kind(robot, a, b)])
        for name in platform_pulleys(robot, cable.route):
            pulleys = True
            ax.scatter(*at[name], s=40, facecolors="none", edgecolors=colour, linewidths=1.3, depthshade=False)
        ax.scatter(*at[winch(robot, cable.route)], s=36, marker="s", color=colour, edgecolors="black", depthshade=False)
        handles.append(Line2D([], [], color=colour, lw=1.6, marker="s", ms=5, label=cable_label(i, cable.route)))
    if pulleys:
        handles.append(Line2D([], [], ls="none", marker="o", ms=6, mfc="none", mec="0.2", label="platform pulley"))
    same = {name: group for group in coincident_points(robot) for name in group}
    done: set[str] = set()
    centre = (lo + hi) / 2
    for name, p in robot.points.items():
        if name in done:
            continue
        group = same.get(name, [name])
        done.update(group)
        p = np.asarray(p, dtype=float)
        ax.scatter(*p, s=10, color="black", depthshade=False)
        out = p + 0.1 * (p - centre)
        ax.text(*out, "=".join(group), fontsize=7, ha="center", va="center")
    position = np.asarray(pose.position, dtype=float)
    ax.scatter(*position, s=25, marker="+" if robot.rigid else "o", color="black", depthshade=False)
    if not robot.rigid:
        ax.text(*position, f" {END_EFFECTOR}", fontsize=9, weight="bold")
    handles.append(
        Line2D([], [], ls="none", marker="+" if robot.rigid else "o", ms=6, mew=1.5, color="black", label=pose.note())
    )
    everything = np.vstack([ground, glo, ghi, *at.values()])
    lo3, hi3 = everything.min(axis=0), everything.max(axis=0)
    span = np.maximum(hi3 - lo3, 1e-9 * max(float((hi3 - lo3).max()), 1.0))
    pad = 0.04 * span
    ax.set_xlim(lo3[0] - pad[0], hi3[0] + pad[0])
    ax.set_ylim(lo3[1] - pad[1], hi3[1] + pad[1])
    ax.set_zlim(lo3[2] - pad[2], hi3[2] + pad[2])
    ax.set_box_aspect(tuple(span + 2 * pad))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.grid(False)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(nbins=5))
    ax.view_init(elev=22, azim=-58)
