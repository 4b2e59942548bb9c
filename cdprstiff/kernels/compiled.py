"""The compiled kernels of every robot class behind one interface: poses in, fields out.

``evaluate_rows`` fills preallocated arrays for rows of a grid, ``evaluate_points`` for any
array of poses; both run the same compiled per-tile code, so a pose gives bitwise the same
fields through either. ``warm_up`` loads (or compiles, on the first run after installation)
a class's kernels in this process: call it before forking workers so that they do not
compile. numba caches the machine code next to the modules (``cache=True``; set
NUMBA_CACHE_DIR to put it elsewhere).

Array conventions: ``xs`` (nx,) [m]; ``coords`` maps the leading grid coordinates of the rows
to (rows,) arrays (``grid.row_coords``): planar point {"y"}, spatial classes {"z", "y"},
planar rigid {"y"} and optionally {"phi"} [rad]; ``out`` maps every name of
``field_specs(robot_class)`` to an array of shape (rows, nx) (float64 or uint8 as specified).
``poses`` maps "x", "y" (and "z"; "phi" for a planar rigid body, "orientation" (N, 3) or (3,)
for a spatial one, both optional) to (N,) arrays; ``out`` then holds (N,) arrays (any shape of
N elements).
"""

from __future__ import annotations

import importlib

import numpy as np

from .specs import field_specs

_MODULES = {
    "planar_point": "planar_point",
    "spatial_point": "spatial_point",
    "planar_rigid": "planar_rigid",
    "spatial_rigid": "spatial_rigid",
}


def kernel_module(robot_class: str):
    """The compiled kernel module of a class (imported on first use)."""
    return importlib.import_module(f".{_MODULES[robot_class]}", __package__)


def _usable(a: np.ndarray) -> bool:
    # one compiled specialisation per class: C-contiguous, aligned, writeable arrays
    return a.flags.c_contiguous and a.flags.aligned and a.flags.writeable


def _run(fill, robot_class: str, out: dict, shape: tuple[int, ...]) -> dict:
    specs = field_specs(robot_class)
    direct, copies = {}, {}
    for name, spec in specs.items():
        a = out[name]
        if a.size == int(np.prod(shape)) and a.dtype == spec.dtype and _usable(a):
            direct[name] = a.reshape(shape)  # a view: C-contiguous
        else:
            direct[name] = copies[name] = np.empty(shape, dtype=spec.dtype)
    fill(direct)
    for name, tmp in copies.items():
        out[name][...] = tmp.reshape(out[name].shape)
    return out


def evaluate_rows(geom, xs: np.ndarray, coords: dict, out: dict | None = None, args: tuple | None = None) -> dict:
    """Every field of the rows of a grid.

    Parameters
    ----------
    geom : Geometry
    xs : ndarray, shape (nx,) [m]
    coords : dict of (rows,) arrays, the rows' leading coordinates (see the module docstring)
    out : dict of arrays (rows, nx), optional (made if not given)
    args : the kernel's arguments (``kernel_module(cls).kernel_args(geom)``), to reuse

    Returns ``out``.
    """
    mod = kernel_module(geom.robot_class)
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    nrows = np.asarray(coords["y"]).size
    shape = (nrows, xs.size)
    if out is None:
        out = empty_fields(geom.robot_class, shape)
    args = args or mod.kernel_args(geom)
    return _run(lambda o: mod.rows(geom, xs, coords, o, args), geom.robot_class, out, shape)


def evaluate_points(geom, poses: dict, out: dict | None = None, args: tuple | None = None) -> dict:
    """Every field at arbitrary poses (a trajectory, scattered points): ``poses`` of (N,)
    arrays (see the module docstring); ``out`` of arrays with N elements. Returns ``out``."""
    mod = kernel_module(geom.robot_class)
    n = np.asarray(poses["x"]).size
    if out is None:
        out = empty_fields(geom.robot_class, (n,))
    args = args or mod.kernel_args(geom)
    return _run(lambda o: mod.points(geom, poses, o, args), geom.robot_class, out, (n,))


def empty_fields(robot_class: str, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Uninitialised output arrays of a class's fields."""
    return {name: np.empty(shape, dtype=spec.dtype) for name, spec in field_specs(robot_class).items()}


def warm_up(geom) -> None:
    """Load (or compile) the kernels of ``geom``'s class in this process, rows and points,
    with the argument types a sweep uses. Cheap once loaded (about a millisecond)."""
    g = geom.ground[0] if geom.n_segments else np.zeros(geom.dim)
    x = np.array([g[0] + 1.0])
    coords = {"y": np.array([g[1] + 1.0])}
    poses = {"x": x, "y": coords["y"]}
    if geom.dim == 3:
        coords["z"] = poses["z"] = np.array([g[2] + 1.0])
    evaluate_rows(geom, x, coords)
    evaluate_points(geom, poses)
