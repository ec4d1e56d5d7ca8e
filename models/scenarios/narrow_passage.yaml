# A passage between two close pillars: the only way through a hallway
# (bounds of the global planner) is the 1.4 m gap between their surfaces;
# the robot's cylinder (0.6 m across) plus the 0.15 m buffer either side
# leaves 0.5 m of play. No arch. Units: m, rad; positions [x, y] in W.
name: narrow_passage
description: >-
  Two pillars 1.4 m apart (surface to surface) across a 5 m hallway; the
  goal lies straight beyond the gap, the start 0.5 m off its axis.
robot_radius: 0.3
nominal_walking_height: 0.98
workspace:
  lower: [-2.0, -2.5]
  upper: [10.0, 2.5]
start:
  position: [0.0, -0.5]
  yaw: 0.0
goal:
  position: [8.0, 0.0]
  tolerance: 0.25
obstacles:
  - name: lower_pillar
    center: [4.0, -1.7]
    radius: 1.0
  - name: upper_pillar
    center: [4.0, 1.7]
    radius: 1.0
  - name: lower_wall
    center: [4.0, -3.2]
    radius: 1.0
  - name: upper_wall
    center: [4.0, 3.2]
    radius: 1.0
