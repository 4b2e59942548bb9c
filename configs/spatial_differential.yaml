# A spatial 3-DOF point mass: the paper's Case 1 (three 3-differential cables, Table 1) laid in
# the plane z = 0, plus one classic cable from above, in the paper's normalised units (Sect. 4).
# Replacing the differentials by the classic cables [B1, P], [B2, P], [B3, P] shrinks the WCW, as
# in the plane (differential actuation of spatial point masses: Khakpour & Birglen, IROS 2014).
name: spatial_differential
description: Case 1's 3-differential cables in the plane z = 0 and a cable from above
points:
  B1: [cos(pi/3), sin(pi/3), 0]
  E1: [cos(2*pi/3), sin(2*pi/3), 0]
  M1: [0, 1, 0]
  B2: [-1, 0, 0]
  E2: [cos(-2*pi/3), sin(-2*pi/3), 0]
  M2: [cos(-5*pi/6), sin(-5*pi/6), 0]
  B3: [cos(-pi/3), sin(-pi/3), 0]
  E3: [1, 0, 0]
  M3: [cos(-pi/6), sin(-pi/6), 0]
  T: [0, 0, 2]
cables:
  - [B1, P, E1, M1, P]
  - [B2, P, E2, M2, P]
  - [B3, P, E3, M3, P]
  - [T, P]
cable: {E: 1.0, A: 0.001}              # the paper's normalised units
tension: {min: 0.1, max: 1.0}          # N
force: {radius: 0.1, center: [0, 0, 0]}
grid: {x: [-1, 1], y: [-1, 1], z: [0.1, 1.5], n: 41}
