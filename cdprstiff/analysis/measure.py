"""Boundary-accurate areas, volumes and integrals of margin fields on a rectilinear grid."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .simplices import clip_simplices, kuhn_simplices

_SLAB_CELLS = 1 << 17  # cells per vectorised block: bounds the memory of 3-D grids


@dataclass(frozen=True)
class GridMeasure:
    """What ``grid_measure`` finds.

    measure : float [m^d]
        Volume (area in the plane) of {margin > 0}, the boundary located in every cell by
        linear interpolation on the Kuhn simplices of the cell.
    inner, outer : float [m^d]
        A bracket from whole cells: the cells whose corners are all > tol, and the cells with
        some corner >= -tol or NaN (which touch the region or cannot be decided).
    undefined : float [m^d]
        Volume of the simplices left out because a corner's margin is NaN.
    box : float [m^d]
        Volume of the grid's box.
    integrals : dict of str -> float [field units x m^d]
        Integral over {margin > 0} of each field, linearly interpolated on the same clipped
        simplices.
    supports : dict of str -> float [m^d]
        The measure of {margin > 0} over the simplices where that field is finite at every
        corner: ``mean(name) = integrals[name] / supports[name]``.
    """

    measure: float
    inner: float
    outer: float
    undefined: float
    box: float
    integrals: dict[str, float] = field(default_factory=dict)
    supports: dict[str, float] = field(default_factory=dict)

    @property
    def coverage(self) -> float:
        """measure / box."""
        return self.measure / self.box

    def mean(self, name: str) -> float:
        """Mean of a field over the region: its integral / the region's measure (nan if empty)."""
        s = self.supports[name]
        return self.integrals[name] / s if s > 0 else math.nan


def _axes_arrays(axes) -> list[np.ndarray]:
    """Grid axes as arrays, slowest first; accepts ``Grid.axes`` ((name, values) pairs) too."""
    out = []
    for a in axes:
        if isinstance(a, tuple) and len(a) == 2 and isinstance(a[0], str):
            a = a[1]
        out.append(np.asarray(a, dtype=float))
    return out


def grid_measure(
    margin: np.ndarray,
    axes: Sequence,
    values: Mapping[str, np.ndarray] | None = None,
    tol: float = 0.0,
) -> GridMeasure:
    """Measure of {margin > 0} on a grid, with a bracket, and integrals of fields over it.

    Every cell is split into d! Kuhn simplices (2 triangles per square, 6 tetrahedra per
    cube, the same diagonal everywhere, so neighbouring cells agree on their shared faces)
    and the exact measure of {linear interpolant of the margin > 0} is taken in each (see
    ``clip_simplices``). For a margin that is smooth across the boundary the error is
    O(h^2) (the interpolant's zero set is O(h^2) from the true one), not the O(h) of a count
    of grid points; ties (margins at rounding level) change the result by O(noise) only.

    NaN corners (singular poses, e.g. P on an anchor) are left out: a simplex with a NaN
    margin corner adds nothing to ``measure`` and its volume to ``undefined``; a cell with a
    NaN corner counts in ``outer`` (undecided), never in ``inner``. A field's NaN corners
    leave that simplex out of that field's integral and support only.

    Parameters
    ----------
    margin : ndarray, shape (ny, nx) or (nz, ny, nx)
        Signed margin (> 0 inside), e.g. ``wcw_margin`` or ``wfw_margin`` of a sweep.
    axes : sequence of d ndarrays, slowest first (or ``Grid.axes``)
        Strictly increasing coordinates of the grid lines [m]; any spacing.
    values : dict of str -> ndarray of margin's shape, optional
        Fields to integrate over {margin > 0}.
    tol : float
        Decision tolerance of the bracket (e.g. ``wcw_tolerance``'s scale); the measure
        itself needs none.

    Returns
    -------
    GridMeasure
    """
    margin = np.asarray(margin, dtype=float)
    ax = _axes_arrays(axes)
    d = margin.ndim
    if d not in (2, 3) or len(ax) != d or margin.shape != tuple(a.size for a in ax):
        raise ValueError(f"margin of shape {margin.shape} does not match axes of sizes {[a.size for a in ax]}")
    if any(a.size < 2 or np.any(np.diff(a) <= 0) for a in ax):
        raise ValueError("every axis needs at least 2 strictly increasing coordinates")
    values = {k: np.asarray(v, dtype=float) for k, v in (values or {}).items()}
    for k, v in values.items():
        if v.shape != margin.shape:
            raise ValueError(f"field {k!r} has shape {v.shape}, the margin {margin.shape}")
    names = list(values)
    widths = [np.diff(a) for a in ax]
    box = math.prod(float(a[-1] - a[0]) for a in ax)
    simplices = kuhn_simplices(d)
    factor = 1.0 / math.factorial(d)

    total = {"measure": 0.0, "inner": 0.0, "outer": 0.0, "undefined": 0.0}
    integrals = dict.fromkeys(names, 0.0)
    supports = dict.fromkeys(names, 0.0)
    ncells0 = ax[0].size - 1
    per_slab = max(1, _SLAB_CELLS // max(1, math.prod(a.size - 1 for a in ax[1:])))
    for r0 in range(0, ncells0, per_slab):
        r1 = min(r0 + per_slab, ncells0)
        F = _corners(margin, r0, r1)  # (cells, 2^d)
        V = np.stack([_corners(values[k], r0, r1) for k in names], axis=-1) if names else None
        vol = _cell_volumes(widths, r0, r1)
        nan_cell = np.isnan(F).any(axis=1)
        with np.errstate(invalid="ignore"):
            total["inner"] += float(vol[(tol < F).all(axis=1) & ~nan_cell].sum())
            total["outer"] += float(vol[(-tol <= F).any(axis=1) | nan_cell].sum())
        for s in simplices:
            fs = F[:, s]
            bad = np.isnan(fs).any(axis=1)
            total["undefined"] += factor * float(vol[bad].sum())
            positive = fs > 0
            whole = positive.all(axis=1)  # inside at every corner (never NaN): no clipping needed
            rows = np.flatnonzero(~bad & positive.any(axis=1) & ~whole)
            total["measure"] += factor * float(vol[whole].sum())
            if names:  # a whole simplex: the interpolant's integral is the corners' mean
                vw = V[whole][:, s, :]
                finite = np.isfinite(vw).all(axis=1)
                mean = np.where(finite, vw.mean(axis=1), 0.0)
                wvol = factor * vol[whole]
                for j, k in enumerate(names):
                    integrals[k] += float(np.dot(mean[:, j], wvol))
                    supports[k] += float(np.dot(finite[:, j], wvol))
            if rows.size == 0:
                continue
            svol = factor * vol[rows]
            vs = None
            if names:
                vs = V[rows][:, s, :]
                finite = np.isfinite(vs).all(axis=1)  # (rows, k)
                vs = np.where(np.isfinite(vs), vs, 0.0)
            frac, vint, _ = clip_simplices(fs[rows], vs)
            total["measure"] += float(np.dot(frac, svol))
            for j, k in enumerate(names):
                integrals[k] += float(np.dot(np.where(finite[:, j], vint[:, j], 0.0), svol))
                supports[k] += float(np.dot(np.where(finite[:, j], frac, 0.0), svol))
    return GridMeasure(box=box, integrals=integrals, supports=supports, **total)


def _corners(a: np.ndarray, r0: int, r1: int) -> np.ndarray:
    """Corner values (cells, 2^d) of the cells r0:r1 along the first axis, corner index as in
    ``kuhn_simplices``."""
    d = a.ndim
    out = []
    for c in range(1 << d):
        offs = [(c >> (d - 1 - i)) & 1 for i in range(d)]
        sl = [slice(r0 + offs[0], r1 + offs[0])]
        sl += [slice(o, a.shape[i] - 1 + o) for i, o in enumerate(offs) if i > 0]
        out.append(a[tuple(sl)].reshape(-1))
    return np.stack(out, axis=1)


def _cell_volumes(widths: list[np.ndarray], r0: int, r1: int) -> np.ndarray:
    vol = widths[0][r0:r1]
    for w in widths[1:]:
        vol = np.multiply.outer(vol, w)
    return vol.reshape(-1)
