"""The rule and the tolerances of the kernels' wrench-closure margin (``analysis.margins.wcw_margin``).

Per point, from the columns of J (J_i = -w_i; the margin takes both signs of every facet
normal, so it is the same for W and -W):

1. unit columns; a column shorter than ZERO_RTOL x the longest is zero (left out), and a
   unit column within SAME_DIRECTION of an earlier one is the same direction (left out);
2. for every (d-1)-subset S of the kept columns (a facet) with normal c_S (the cofactor
   vector: perp in 2-D, the cross product in 3-D) and both of its signs, over the kept
   columns i not in S: g(c) = sum_i max(0, c.u_i) if max_i c.u_i > 0, else max_i c.u_i;
3. the margin is the least g over the facets whose normal is longer than PARALLEL_RTOL (0
   when there is none: rank loss, a boundary point); NaN in J gives NaN.

> 0 exactly inside the WCW, 0 on its boundary; decisions are ``margin > DECISION_RTOL``
(unit columns: the margin's scale is 1). The kernels fold it into their pass over the facets
of the capacity margin: with s_i = n.J_i the facet's values on J's own columns, c_S.u_i =
s_i / (|J_i| prod_(s in S) |J_s|) (the cofactor is multilinear), so only the weights
1 / |J_i| (0 for a column left out: ``_workspace.wcw_weights``) and four sums per facet are
added (``_facets3._chunk``, ``_facets3._close_wcw``; ``planar_point._fold_facet``).

The constants are defined here only; ``analysis.margins`` and ``_common`` import them.
"""

from __future__ import annotations

import numpy as np

ZERO_RTOL = 1e-12
PARALLEL_RTOL = 1e-12
SAME_DIRECTION = 1e-12
DECISION_RTOL = 1e-12


def tolerances(geom) -> dict[str, float]:
    """The decision tolerances of a robot's two margins: {"wcw": DECISION_RTOL, "wfw":
    ``wfw_tolerance``}; a pose is inside where its margin is above, on the boundary where
    |margin| is at most it."""
    return {"wcw": DECISION_RTOL, "wfw": wfw_tolerance(geom)}


def wfw_tolerance(geom) -> float:
    """Decision tolerance of the WFW margin [N]: DECISION_RTOL x (sum_i tmax_i c_i + |f0| + r_f
    + |m0| + r_m), c_i = sum_k mult_ik sqrt(1 + |b_k|^2) >= |w_i| at every pose (unit force
    parts, moment parts |R b_k x u| <= |b_k|): the size of the terms whose differences make
    the margin, one number per robot so that the boundary can be told from the stored field."""
    body = np.asarray(geom.body, float)
    seg = np.sqrt(1.0 + np.sum(body * body, axis=1)) if body.size else np.ones(np.shape(geom.mult)[1])
    cmax = np.abs(np.asarray(geom.mult, float)) @ seg
    scale = float(np.dot(np.asarray(geom.tmax, float), cmax))
    scale += float(np.linalg.norm(geom.force_center)) + float(geom.force_radius)
    if geom.dof > geom.dim:
        scale += float(np.linalg.norm(geom.moment_center)) + float(geom.moment_radius)
    return DECISION_RTOL * scale
