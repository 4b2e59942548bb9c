# A planar 3-DOF robot with a rigid platform in a vertical plane (y up): five cables from the
# corners of a 4 x 3 m frame to a 0.4 x 0.3 m platform; the first cable is a differential
# through the platform pulley B2 and the ground pulley F1, ending at B1. Real units: 4 mm steel
# wire rope, a 5 kg platform (the cables hold 49.05 N upwards, plus any 20 N and any 1 N m).
name: planar_rigid5
description: planar 5-cable rigid platform, one differential through platform pulleys, steel cable
points: {A1: [-2, 1.5], A2: [2, 1.5], A3: [2, -1.5], A4: [-2, -1.5], F1: [0, 1.5]}
platform: {B1: [-0.2, 0.15], B2: [0.2, 0.15], B3: [0.2, -0.15], B4: [-0.2, -0.15]}
cables:
  - [A1, B2, F1, B1]                   # winch A1, platform pulley B2, ground pulley F1, ends at B1
  - [A2, B1]
  - [A3, B3]
  - [A4, B4]
  - [A2, B3]
cable: {E: 1.0e11, A: 1.26e-5}         # Pa, m^2
tension: {min: 10, max: 800}           # N
force: {radius: 20, center: [0, 49.05]}   # N
moment: {radius: 1, center: 0}            # N m
orientation: 0                            # rad
grid: {x: [-1.6, 1.6], y: [-1.2, 1.2], n: 201}
