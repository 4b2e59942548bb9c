# Case 4: 3-differential cables with distinct segments
# Source: Birglen & Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential Cable-Driven
# Parallel Robots", CableCon 2019, Table 2; E, A, tmin, tmax and the force radius from Sect. 4.
name: case4
description: 3-differential cables with distinct segments
points:
  B1: [1, 0]
  E1: [cos(2*pi/3), sin(2*pi/3)]
  M1: [cos(pi/3), sin(pi/3)]
  B2: [cos(2*pi/3), sin(2*pi/3)]
  E2: [cos(-2*pi/3), sin(-2*pi/3)]
  M2: [-1, 0]
  B3: [cos(-2*pi/3), sin(-2*pi/3)]
  E3: [1, 0]
  M3: [cos(-pi/3), sin(-pi/3)]
cables:
  - [B1, P, E1, M1, P]
  - [B2, P, E2, M2, P]
  - [B3, P, E3, M3, P]
cable: {E: 1.0, A: 0.001}           # the paper's normalised units (Sect. 4)
tension: {min: 0.1, max: 1.0}       # N
force: {radius: 0.1, center: [0, 0]} # any force of magnitude <= 0.1 N
grid: {x: [-1, 1], y: [-1, 1], n: 401}
