# Case 2: Case 1 with the three active segments of each cable superposed (B = E = M)
# Source: Birglen & Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential Cable-Driven
# Parallel Robots", CableCon 2019, Table 1; E, A, tmin, tmax and the force radius from Sect. 4.
name: case2
description: Case 1 with the three active segments of each cable superposed (B = E = M)
points:
  B1: [cos(pi/3), sin(pi/3)]
  B2: [-1, 0]
  B3: [cos(-pi/3), sin(-pi/3)]
cables:
  - [B1, P, B1, B1, P]   # E1 = M1 = B1
  - [B2, P, B2, B2, P]   # E2 = M2 = B2
  - [B3, P, B3, B3, P]   # E3 = M3 = B3
cable: {E: 1.0, A: 0.001}           # the paper's normalised units (Sect. 4)
tension: {min: 0.1, max: 1.0}       # N
force: {radius: 0.1, center: [0, 0]} # any force of magnitude <= 0.1 N
grid: {x: [-1, 1], y: [-1, 1], n: 401}
