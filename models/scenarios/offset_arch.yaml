# An arch off the straight line start -> goal: a row of pillars closes the
# hallway except for an arch 2 m to the left of that line, so the robot
# veers left, crouches under the arch and comes back. Units: m, rad.
name: offset_arch
description: >-
  Four pillars across a hallway with one arch-covered gap 2 m left of the
  start-goal line; pelvis height must stay below 0.86 m under the arch.
robot_radius: 0.3
nominal_walking_height: 0.98
workspace:
  lower: [-2.0, -3.0]
  upper: [11.0, 4.0]
start:
  position: [0.0, 0.0]
  yaw: 0.0
goal:
  position: [9.0, 0.0]
  tolerance: 0.25
obstacles:
  - name: pillar_a
    center: [4.5, -2.4]
    radius: 0.8
  - name: pillar_b
    center: [4.5, -0.8]
    radius: 0.8
  - name: pillar_c
    center: [4.5, 0.8]
    radius: 0.8
  - name: pillar_d
    center: [4.5, 3.6]
    radius: 0.8
arches:
  - name: side_arch
    center: [4.5, 2.2]
    length: 1.6
    width: 1.2
    yaw: 0.0
    max_walking_height: 0.86
