"""The compiled kernels of every robot class behind one interface: poses in, fields out.

``evaluate_rows`` fills preallocated arrays for rows of a grid, ``evaluate_points`` for any
array of poses; both run the same compiled per-tile code, so a pose gives bitwise the same
fields through either. ``warm_up`` loads (or compiles, on the first run after installation)
a class's kernels in this process: call it before forking workers so that they do not
compile. numba caches the machine code next to the modules (``cache=True``; set
NUMBA_CACHE_DIR to put it elsewhere).

One driver for every class: the class's record (``registry``) names its kernel module, which
keeps the contract ``registry.KernelModule`` (``row_inputs``, ``point_inputs``, ``kernel_args``
and the compiled ``_rows``, ``_points``, whose outputs come in ``RobotClass.kernel_order``).

Array conventions: ``xs`` (nx,) [m]; ``coords`` maps the leading grid coordinates of the rows
(``RobotClass.row_axes``) to (rows,) arrays (``grid.row_coords``): planar point {"y"},
spatial classes {"z", "y"}, planar rigid {"y"} and optionally {"phi"} [rad]; ``out`` maps
every name of ``field_specs(robot_class)`` to an array of shape (rows, nx) (float64 or uint8
as specified). ``poses`` maps the class's ``pose_keys`` to (N,) arrays: "x", "y" (and "z";
"phi" for a planar rigid body, "orientation" (N, 3) or (3,) for a spatial one, both
optional); ``out`` then holds (N,) arrays (any shape of N elements).
"""

from __future__ import annotations

import numpy as np

from ..classes import class_of, field_specs


def kernel_module(robot_class: str):
    """The compiled kernel module of a class (imported on first use; ``registry.KernelModule``)."""
    return class_of(robot_class).kernel()


def _usable(a: np.ndarray) -> bool:
    # one compiled specialisation per class: C-contiguous, aligned, writeable arrays
    return a.flags.c_contiguous and a.flags.aligned and a.flags.writeable


def _run(fill, rc, out: dict, shape: tuple[int, ...]) -> dict:
    """``fill(outs)`` with outs the arrays of ``out`` in the kernel's order, each a C-contiguous
    view of ``shape`` where it can be, else a temporary copied into ``out`` after."""
    direct, copies = {}, {}
    for name, spec in rc.fields.items():
        a = out[name]
        if a.size == int(np.prod(shape)) and a.dtype == spec.dtype and _usable(a):
            direct[name] = a.reshape(shape)  # a view: C-contiguous
        else:
            direct[name] = copies[name] = np.empty(shape, dtype=spec.dtype)
    fill(tuple(direct[name] for name in rc.kernel_order))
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
    rc = class_of(geom)
    mod = rc.kernel()
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    nrows = np.asarray(coords["y"]).size
    shape = (nrows, xs.size)
    if out is None:
        out = empty_fields(rc.name, shape)
    args = args or mod.kernel_args(geom)
    inputs = mod.row_inputs(geom, xs, coords)
    return _run(lambda outs: mod._rows(*inputs, args, outs), rc, out, shape)


def evaluate_points(geom, poses: dict, out: dict | None = None, args: tuple | None = None) -> dict:
    """Every field at arbitrary poses (a trajectory, scattered points): ``poses`` of (N,)
    arrays (see the module docstring); ``out`` of arrays with N elements. Returns ``out``."""
    rc = class_of(geom)
    mod = rc.kernel()
    n = np.asarray(poses["x"]).size
    if out is None:
        out = empty_fields(rc.name, (n,))
    args = args or mod.kernel_args(geom)
    inputs = mod.point_inputs(geom, poses)
    return _run(lambda outs: mod._points(*inputs, args, outs), rc, out, (n,))


def empty_fields(robot_class: str, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Uninitialised output arrays of a class's fields."""
    return {name: np.empty(shape, dtype=spec.dtype) for name, spec in field_specs(class_of(robot_class).name).items()}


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
