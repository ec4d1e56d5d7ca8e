# Several obstacles in a row: four pillars staggered either side of the
# start-goal line, so the path weaves between them. Units: m, rad.
name: obstacle_row
description: >-
  Four pillars (r = 0.5 m) in a row, staggered 0.6 m either side of the
  straight line to a goal 12 m ahead.
robot_radius: 0.3
nominal_walking_height: 0.98
workspace:
  lower: [-2.0, -3.0]
  upper: [14.0, 3.0]
start:
  position: [0.0, 0.0]
  yaw: 0.0
goal:
  position: [12.0, 0.0]
  tolerance: 0.25
obstacles:
  - name: pillar_1
    center: [3.0, 0.6]
    radius: 0.5
  - name: pillar_2
    center: [5.5, -0.6]
    radius: 0.5
  - name: pillar_3
    center: [8.0, 0.6]
    radius: 0.5
  - name: pillar_4
    center: [10.5, -0.6]
    radius: 0.5
