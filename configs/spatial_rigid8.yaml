# A spatial 6-DOF robot with a rigid platform, IPAnema-like: eight cables from the corners of a
# 4 x 3 x 2 m frame to the corners of a 0.2 m cube platform, crossed so that the platform is
# fully constrained; the first cable is a differential through the platform pulley B1 and the
# ground pulley F1, ending at B2. Real units: 4 mm steel wire rope (E about 100 GPa for a rope,
# A = 12.6 mm^2), a 10 kg platform (the cables hold 98.1 N upwards, plus any force of 20 N and
# any moment of 2 N m).
name: spatial_rigid8
description: IPAnema-like 8-cable spatial robot, one differential through platform pulleys, steel cable
points:
  A1: [-2, 1.5, 2]
  A2: [2, 1.5, 2]
  A3: [2, -1.5, 2]
  A4: [-2, -1.5, 2]
  A5: [-2, 1.5, 0]
  A6: [2, 1.5, 0]
  A7: [2, -1.5, 0]
  A8: [-2, -1.5, 0]
  F1: [0, -1.5, 2]
platform:                              # body frame, m
  B1: [0.1, -0.1, 0.1]
  B2: [-0.1, -0.1, 0.1]
  B3: [-0.1, 0.1, 0.1]
  B4: [0.1, 0.1, 0.1]
  B5: [-0.1, 0.1, -0.1]
  B6: [0.1, 0.1, -0.1]
  B7: [0.1, -0.1, -0.1]
  B8: [-0.1, -0.1, -0.1]
cables:
  - [A1, B1, F1, B2]                   # winch A1, platform pulley B1, ground pulley F1, ends at B2
  - [A2, B2]
  - [A3, B3]
  - [A4, B4]
  - [A5, B5]
  - [A6, B6]
  - [A7, B7]
  - [A8, B8]
cable: {E: 1.0e11, A: 1.26e-5}         # Pa, m^2: E A = 1.26 MN
tension: {min: 10, max: 1500}          # N
force: {radius: 20, center: [0, 0, 98.1]}   # N: the weight of 10 kg, plus any 20 N
moment: {radius: 2, center: [0, 0, 0]}      # N m
orientation: [0, 0, 0]                 # roll, pitch, yaw (rad); R = Rz(yaw) Ry(pitch) Rx(roll)
grid: {x: [-1.5, 1.5], y: [-1.0, 1.0], z: [0.3, 1.7], n: 41}
