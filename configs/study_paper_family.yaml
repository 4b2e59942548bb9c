# The family of the paper's Cases 1 to 6: every 3-cable design with 120-degree symmetry on the
# twelve points at multiples of 30 degrees on the unit circle, in the paper's four route shapes.
# Source: Birglen & Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential Cable-Driven
# Parallel Robots", CableCon 2019: Tables 1 and 2 (all the cases' ground points are among these
# twelve), Sect. 4 (E, A, tmin, tmax and the force radius).
# 234 designs (see `cdprstiff.study` for the rules); `cdprstiff study study_paper_family`.
name: paper_family
description: 3 cables, 120-degree symmetric, on 12 points at multiples of 30 degrees on the unit circle
anchors: {circle: {count: 12, radius: 1, phase: 0}}   # A0 at 0 degrees, A1 at 30, ..., A11 at 330
cables: 3
shapes: [classic, two-segment, three-segment, superposed]   # [B,P], [B,P,E], [B,P,E,M,P], [B,P,B,B,P]
symmetry: 3        # cable i+1 is cable i rotated by 120 degrees about the origin
mirror: false      # a design and its mirror image are two designs
cable: {E: 1.0, A: 0.001}            # the paper's normalised units (Sect. 4)
tension: {min: 0.1, max: 1.0}        # N
force: {radius: 0.1, center: [0, 0]} # any force of magnitude <= 0.1 N
grid: {x: [-1, 1], y: [-1, 1], n: 101}
cases: [case1, case2, case3, case4, case5, case6]   # located in the family by their cables, not names
