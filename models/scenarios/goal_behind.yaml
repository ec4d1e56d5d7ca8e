# The goal behind the start: the robot faces +x and must turn round and
# walk past a pillar placed between it and the goal. Units: m, rad.
name: goal_behind
description: >-
  Start facing away from the goal, 7 m behind it, with a pillar on the
  straight line between them.
robot_radius: 0.3
nominal_walking_height: 0.98
workspace:
  lower: [-9.0, -3.0]
  upper: [2.0, 3.0]
start:
  position: [0.0, 0.0]
  yaw: 0.0
goal:
  position: [-7.0, 0.3]
  tolerance: 0.25
obstacles:
  - name: pillar
    center: [-3.5, 0.0]
    radius: 0.6
