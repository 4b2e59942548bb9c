"""The compiled pieces the general kernels (spatial point, planar rigid, spatial rigid) share,
one topic a module, under one name (``from . import _shared as sh``):

- ``_common``: thresholds, tiles, the decorators (``jit``, ``jit_inline``), the layouts of
  the parameter rows (``P_*``) and accumulators (``W_*``), branch-free min / max, the closed
  form eigenvalues of 2 x 2 and 3 x 3 symmetric matrices;
- ``_elastic``: J's rows, K = J^T D J, its Schur complements and eigenvalues;
- ``_tables``: the index tables of the facets;
- ``_facets3``, ``_facets6``: the facets of a 3-D and of the 6-D wrench space;
- ``_workspace``: the parameters, accumulators, column norms, WCW weights and the close
  (``finish``);
- ``_rankloss``: the margin of a rank-deficient W (``flat_margin``).

Tiles (see ``_common``): J is held as rows ``bj[i * d + c]`` (cable i, pose coordinate c) of
length T, every loop over the T points of a tile simple enough for LLVM to vectorise (few
arrays written, branches as selects). The workspace part works in d = 3 (facets: pairs of
columns, normals their cross products) or d = 6 (facets: 5-subsets, normals the cofactor
vectors of their 6 x 5 matrices).
"""

from __future__ import annotations

from ._common import (
    CHUNK,
    N_PRM,
    N_WS,
    NEAR2,
    P_POINT,
    P_RF,
    P_RM,
    P_TOL,
    P_WFW_TOL,
    P_ZERO_MARGIN,
    W_E,
    W_NB,
    W_SC,
    W_SDET,
    W_WM,
    W_XB,
    jit,
    jit_inline,
)
from ._elastic import eig3_rows, elastic_k, mark_singular, rows_of_j, schur_soa, sym_index
from ._facets3 import centre_rows, facets3, facets3_point, facets3_rigid
from ._facets6 import facets6
from ._rankloss import flat_margin
from ._tables import WEDGE6, n_facets, tables3, tables6
from ._workspace import (
    acc6,
    acc9,
    column_norms,
    drop_twins,
    finish,
    params,
    reset_best,
    wcw_scale,
    wcw_weights,
    ws_buffers,
    zero_margin,
)

__all__ = [
    "CHUNK",
    "NEAR2",
    "N_PRM",
    "N_WS",
    "P_POINT",
    "P_RF",
    "P_RM",
    "P_TOL",
    "P_WFW_TOL",
    "P_ZERO_MARGIN",
    "WEDGE6",
    "W_E",
    "W_NB",
    "W_SC",
    "W_SDET",
    "W_WM",
    "W_XB",
    "acc6",
    "acc9",
    "centre_rows",
    "column_norms",
    "drop_twins",
    "eig3_rows",
    "elastic_k",
    "facets3",
    "facets3_point",
    "facets3_rigid",
    "facets6",
    "finish",
    "flat_margin",
    "jit",
    "jit_inline",
    "mark_singular",
    "n_facets",
    "params",
    "reset_best",
    "rows_of_j",
    "schur_soa",
    "sym_index",
    "tables3",
    "tables6",
    "wcw_scale",
    "wcw_weights",
    "ws_buffers",
    "zero_margin",
]
