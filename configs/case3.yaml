# Case 3: classic cables B_i P, no pulley differential
# Source: Birglen & Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential Cable-Driven
# Parallel Robots", CableCon 2019, Table 1; E, A, tmin, tmax and the force radius from Sect. 4.
name: case3
description: classic cables B_i P, no pulley differential
points:
  B1: [cos(pi/3), sin(pi/3)]
  B2: [-1, 0]
  B3: [cos(-pi/3), sin(-pi/3)]
cables:
  - [B1, P]
  - [B2, P]
  - [B3, P]
cable: {E: 1.0, A: 0.001}           # the paper's normalised units (Sect. 4)
tension: {min: 0.1, max: 1.0}       # N
force: {radius: 0.1, center: [0, 0]} # any force of magnitude <= 0.1 N
grid: {x: [-1, 1], y: [-1, 1], n: 401}
