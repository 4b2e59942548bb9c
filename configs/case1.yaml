# Case 1: 3-differential cables with distinct segments
# Source: Birglen & Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential Cable-Driven
# Parallel Robots", CableCon 2019, Table 1; E, A, tmin, tmax and the force radius from Sect. 4.
name: case1
description: 3-differential cables with distinct segments
points:
  B1: [cos(pi/3), sin(pi/3)]
  E1: [cos(2*pi/3), sin(2*pi/3)]
  M1: [0, 1]
  B2: [-1, 0]
  E2: [cos(-2*pi/3), sin(-2*pi/3)]
  M2: [cos(-5*pi/6), sin(-5*pi/6)]
  B3: [cos(-pi/3), sin(-pi/3)]
  E3: [1, 0]
  M3: [cos(-pi/6), sin(-pi/6)]
cables:
  - [B1, P, E1, M1, P]
  - [B2, P, E2, M2, P]
  - [B3, P, E3, M3, P]
cable: {E: 1.0, A: 0.001}           # the paper's normalised units (Sect. 4)
tension: {min: 0.1, max: 1.0}       # N
force: {radius: 0.1, center: [0, 0]} # any force of magnitude <= 0.1 N
grid: {x: [-1, 1], y: [-1, 1], n: 401}
