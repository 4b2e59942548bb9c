"""The parts every robot is made of, below the robot model: its cables and its grid of poses
(and the name of a point mass's single platform point). The validation builds them, the model
(``model.Robot``) holds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..classes import END_EFFECTOR  # noqa: F401  (the single platform point of a point mass: the registry's)


@dataclass(frozen=True)
class Cable:
    """One cable: its route and its material and tension data.

    route : tuple of str
        Ground point names and platform point names (``P`` for a point mass) in the order the
        cable runs, from its winch.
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


def _axis(lo: float, hi: float, n: int) -> np.ndarray:
    return np.linspace(lo, hi, n)


@dataclass(frozen=True)
class Grid:
    """Inclusive rectangular grid of poses.

    ``x``, ``y`` [m] always; ``z`` [m] for spatial robots; ``phi`` [rad] for a planar rigid body
    swept over its orientation. Each range is (lo, hi) with ``nx``, ``ny``, ``nz``, ``nphi``
    points (an absent axis has None and a count of 1). Fields are stored with ``shape``, the
    axes from the slowest to the fastest (``axes``); a *row* is one value of every leading axis,
    a line of ``nx`` points along x.
    """

    x: tuple[float, float]
    y: tuple[float, float]
    nx: int
    ny: int
    z: tuple[float, float] | None = None
    nz: int = 1
    phi: tuple[float, float] | None = None
    nphi: int = 1

    @property
    def xs(self) -> np.ndarray:
        """Grid abscissae, shape (nx,) [m]."""
        return _axis(*self.x, self.nx)

    @property
    def ys(self) -> np.ndarray:
        """Grid ordinates, shape (ny,) [m]."""
        return _axis(*self.y, self.ny)

    @property
    def zs(self) -> np.ndarray | None:
        """Grid heights, shape (nz,) [m], or None for a planar grid."""
        return None if self.z is None else _axis(*self.z, self.nz)

    @property
    def phis(self) -> np.ndarray | None:
        """Grid orientations, shape (nphi,) [rad], or None without an orientation sweep."""
        return None if self.phi is None else _axis(*self.phi, self.nphi)

    @property
    def axes(self) -> tuple[tuple[str, np.ndarray], ...]:
        """(name, values) of every axis, from the slowest to the fastest: ``(("y", ys), ("x",
        xs))``, with ``("z", zs)`` or ``("phi", phis)`` first where the grid has them."""
        lead = []
        if self.z is not None:
            lead.append(("z", self.zs))
        if self.phi is not None:
            lead.append(("phi", self.phis))
        return (*lead, ("y", self.ys), ("x", self.xs))

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names, slowest first."""
        return tuple(name for name, _ in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of every field, slowest axis first, e.g. (nz, ny, nx)."""
        out = []
        if self.z is not None:
            out.append(self.nz)
        if self.phi is not None:
            out.append(self.nphi)
        return (*out, self.ny, self.nx)

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def n_rows(self) -> int:
        """Rows of nx points: the product of the leading axes' sizes."""
        return self.n_points // self.nx

    @property
    def cell_volume(self) -> float:
        """Extent of the grid's box in its position axes (area in the plane, volume in space) [m^2 or m^3]."""
        out = (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])
        return out * (self.z[1] - self.z[0]) if self.z is not None else out

    def row_coords(self, r0: int, r1: int) -> dict[str, np.ndarray]:
        """Leading coordinates of flat rows r0:r1: {axis name: array (r1 - r0,)}, e.g. {"z", "y"}.

        Flat row r of a grid of leading shape (n0, ny) is (r // ny, r % ny).
        """
        rows = np.arange(r0, r1)
        lead = [(name, values) for name, values in self.axes[:-1]]
        out: dict[str, np.ndarray] = {}
        rest = rows
        for i, (name, values) in enumerate(lead):
            inner = math.prod(v.size for _, v in lead[i + 1 :])
            out[name] = values[rest // inner]
            rest = rest % inner
        return out

    def with_counts(self, n: int | None = None, **counts: int) -> Grid:
        """The same extent with other point counts: ``n`` for every axis, or ``nx=...`` etc."""
        new = {}
        for axis in ("x", "y", "z", "phi"):
            key = f"n{axis}"
            if axis in ("z", "phi") and getattr(self, axis) is None:
                continue
            value = counts.get(key, n)
            if value is not None:
                new[key] = value
        return replace(self, **new)
