# The safe-navigation case study of Li et al. (RSS 2022), Sec. "Case Study":
# two obstacles with a height-constrained arch between them on the way to the
# goal; the robot must crouch to walk under the arch. The paper gives no
# coordinates, so this layout is ours: the straight line start -> goal does
# not pass through the gap, so the robot turns into it, crouches under the
# arch, and turns out of it close past the right pillar towards the goal. The
# workspace is a hallway (the global planner's bounds) too narrow to walk
# round the pillars below, and going round above is ~3 m longer.
# Units: m, rad; positions [x, y] in the world frame.
name: paper_arch
description: >-
  Two cylindrical pillars with an arch between them (Li et al., RSS 2022,
  case study); pelvis height must stay below 0.86 m under the arch
  (nominal walking height 0.98 m).
robot_radius: 0.3          # m, cylinder over-approximating Cassie's legs
nominal_walking_height: 0.98  # m, the paper's nominal height
workspace:
  lower: [-2.0, -1.8]
  upper: [12.0, 4.0]
start:
  position: [0.0, 0.0]
  yaw: 0.0
goal:
  position: [10.0, -1.2]
  tolerance: 0.25
obstacles:
  - name: left_pillar
    center: [5.0, 2.2]
    radius: 0.8
  - name: right_pillar
    center: [5.0, -0.6]
    radius: 0.8
arches:
  - name: arch
    center: [5.0, 0.8]
    length: 1.6            # along the walking direction (+x)
    width: 1.2             # spans the 1.2 m gap between the pillar surfaces
    yaw: 0.0
    # m. The paper's 0.80 m minus the planner's 0.03 m height margin (0.77 m)
    # lies below the walkers' command box (z in [0.80, 1.00] m), so no
    # walker could obey it; 0.86 m puts the planned crouch at 0.83 m, inside
    # the box and 0.15 m below the nominal walking height.
    max_walking_height: 0.86
