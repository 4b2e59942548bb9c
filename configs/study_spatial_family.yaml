# A spatial family: 8 cables with 90-degree symmetry about the vertical axis (two orbits of 4),
# on 8 anchors: a square at the floor and a square at the top turned by 45 degrees, in the
# paper's normalised units; classic cables and two-segment differentials (which may join a
# floor and a top anchor). `cdprstiff study study_spatial_family`.
name: spatial_family
description: 8 cables, 90-degree symmetric about z, on a floor square and a turned top square
anchors:
  circles:
    - {count: 4, radius: 1, phase: 0, height: 0}          # A0 ... A3, at the floor
    - {count: 4, radius: 1, phase: deg(45), height: 1.5}  # A4 ... A7, at the top
cables: 8
shapes: [classic, two-segment]
symmetry: 4          # cable i+1 is cable i turned by 90 degrees about the z axis
cable: {E: 1.0, A: 0.001}
tension: {min: 0.1, max: 1.0}
force: {radius: 0.05, center: [0, 0, 0]}
grid: {x: [-0.7, 0.7], y: [-0.7, 0.7], z: [0.1, 1.4], n: 15}
