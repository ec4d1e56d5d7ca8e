"""Cassie's names in one place: joints, actuators, bodies, frames, channels.

Every other module asks this one for a name, so no string literal naming a
part of Cassie is scattered through the project. Joint and body names follow
Agility Robotics' published model (MuJoCo menagerie ``agility_cassie``) with
hyphens replaced by underscores; the leg joints of one side are prefixed
``left_`` / ``right_``.
"""

SIDES = ("left", "right")

PELVIS_BODY = "pelvis"
# The pelvis floating joint is added by the parser; the world frame is Drake's.

# Motor joints, in the order of the 10-D action / desired motor position
# vector (left leg first, then right), and the actuator that drives each one.
LEG_MOTOR_JOINTS = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "foot")
# Passive joints of one leg: knee (shin) spring, tarsus (ankle, closed by the
# achilles rod), heel spring, foot crank (closed by the plantar rod).
LEG_PASSIVE_JOINTS = ("shin", "tarsus", "heel_spring", "foot_crank")
LEG_SPRING_JOINTS = ("shin", "heel_spring")

# Bodies of one leg, root to tip. The achilles and plantar rods are massless
# distance constraints in this model (their mass is lumped at their ends).
LEG_BODIES = (
    "hip_roll",
    "hip_yaw",
    "hip_pitch",
    "knee",
    "knee_spring",
    "shin",
    "tarsus",
    "heel_spring",
    "foot_crank",
    "foot",
)


def leg_name(side: str, part: str) -> str:
    """Full name of a leg joint/body/actuator part, e.g. ("left", "knee") -> "left_knee"."""
    if side not in SIDES:
        raise ValueError(f"Unknown side '{side}'. Valid sides are: {list(SIDES)}")
    return f"{side}_{part}"


def motor_name(joint_name: str) -> str:
    """Name of the actuator that drives a motor joint ("left_knee" -> "left_knee_motor")."""
    return f"{joint_name}_motor"


MOTOR_JOINTS = tuple(leg_name(s, j) for s in SIDES for j in LEG_MOTOR_JOINTS)
ACTUATORS = tuple(motor_name(j) for j in MOTOR_JOINTS)
SPRING_JOINTS = tuple(leg_name(s, j) for s in SIDES for j in LEG_SPRING_JOINTS)
PASSIVE_JOINTS = tuple(leg_name(s, j) for s in SIDES for j in LEG_PASSIVE_JOINTS)
FOOT_BODIES = tuple(leg_name(s, "foot") for s in SIDES)

# Leg bodies whose collision capsules meet the other leg's (Agility's
# collision-left/-right classes: shin, tarsus, foot). Their collision
# geometries collide across the legs, never within one leg or with the
# pelvis; a foot's capsule whose name carries LEG_CONTACT_SUFFIX is for the
# other leg only (the foot meets the ground through its contact spheres).
LEG_CONTACT_PARTS = ("shin", "tarsus", "foot")
LEG_CONTACT_SUFFIX = "leg_contact"

# Bodies allowed to touch the ground while walking; contact of any other
# body with the ground is a fall.
FOOT_CONTACT_BODIES = FOOT_BODIES

# The 4-D walking command and measured outputs (the "walker" contract).
COMMAND_CHANNELS = ("vx_desired", "vy_desired", "z_desired", "yaw_rate_desired")
OUTPUT_CHANNELS = ("vx", "vy", "z", "yaw_rate")
OUTPUT_UNITS = ("m/s", "m/s", "m", "rad/s")

MODEL_INSTANCE = "cassie"

# The walking command box [[low, high]] per COMMAND_CHANNELS entry (m/s,
# m/s, m, rad/s): where the walking expert is tuned and a learned walking
# policy is trained unless its checkpoint sidecar records its own box
# (training.command_distribution.command_box). Walkers clip commands to
# their box and planners plan inside it.
WALKING_COMMAND_BOX = ((-0.5, 1.0), (-0.3, 0.3), (0.80, 1.00), (-0.6, 0.6))
