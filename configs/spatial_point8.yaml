# A spatial 3-DOF point mass held by eight classic cables from the corners of a 4 x 3 x 3 m
# frame. Real units: 4 mm steel wire rope, a 10 kg load (98.1 N upwards, plus any 50 N).
name: spatial_point8
description: 8 classic cables to the corners of a box, spatial point mass, steel cable
points:
  A1: [-2, 1.5, 3]
  A2: [2, 1.5, 3]
  A3: [2, -1.5, 3]
  A4: [-2, -1.5, 3]
  A5: [-2, 1.5, 0]
  A6: [2, 1.5, 0]
  A7: [2, -1.5, 0]
  A8: [-2, -1.5, 0]
cables: [[A1, P], [A2, P], [A3, P], [A4, P], [A5, P], [A6, P], [A7, P], [A8, P]]
cable: {E: 1.0e11, A: 1.26e-5}         # Pa, m^2
tension: {min: 10, max: 300}           # N
force: {radius: 50, center: [0, 0, 98.1]}   # N
grid: {x: [-1.8, 1.8], y: [-1.3, 1.3], z: [0.2, 2.8], n: 41}
