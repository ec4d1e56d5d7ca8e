"""Physical facts of the Cassie biped, one table per leg body, in SI units.

Source of every number: Agility Robotics' published MuJoCo description of
Cassie (MuJoCo menagerie ``agility_cassie``, MIT licence). Numbers only are
taken from it; the Drake model (``models/cassie/cassie.urdf``) is written
from this table by :mod:`drake_cassie.robot.write_model`.

Conventions
-----------
* Each body frame B is placed in its parent frame P by ``p_PB`` (m) and the
  rotation ``R_PB`` given by the columns x_B, y_B (expressed in P) as in the
  source's ``xyaxes``.
* Every hinge turns about the child's z axis. A joint with a reference angle
  ``ref`` (rad) reaches the tabulated frame placement at q = ref, so joint
  coordinates equal the source's joint coordinates.
* Inertias are about the body's centre of mass, in the body frame
  (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), kg*m^2.
* The table is for the left leg; the right leg is its mirror image in the
  pelvis's sagittal (x-z) plane. The lateral axis of the pelvis, hip-roll
  and hip-yaw frames is y; of the hip-pitch frame and everything below it,
  z. :func:`mirror_body` applies that reflection.
* The achilles rod (ball joint at the thigh, connected to the heel spring)
  and the plantar rod (hinge at the foot crank, connected to the foot) are
  modelled as massless rigid rods, i.e. distance constraints; half of each
  rod's mass is lumped at each end.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class JointFacts:
    """A hinge between a body and its parent. Angles in rad, damping N*m*s/rad."""

    lower: float | None = None
    upper: float | None = None
    reference_angle: float = 0.0
    damping: float = 0.0
    spring_stiffness: float | None = None  # N*m/rad about the zero angle
    motor: str | None = None  # key into MOTORS


@dataclasses.dataclass(frozen=True)
class BodyFacts:
    name: str
    parent: str
    p_PB: tuple[float, float, float]
    x_axis_in_parent: tuple[float, float, float] = (1.0, 0.0, 0.0)
    y_axis_in_parent: tuple[float, float, float] = (0.0, 1.0, 0.0)
    joint: JointFacts | None = None  # None: welded to the parent
    mass: float = 0.0  # kg
    p_BCm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, in B
    inertia: tuple[float, float, float, float, float, float] = (0,) * 6
    lateral_axis: int = 2  # index of B's axis normal to the sagittal plane

    def rotation_PB(self) -> np.ndarray:
        x = np.asarray(self.x_axis_in_parent, dtype=float)
        y = np.asarray(self.y_axis_in_parent, dtype=float)
        x /= np.linalg.norm(x)
        y -= x * (x @ y)
        y /= np.linalg.norm(y)
        return np.column_stack([x, y, np.cross(x, y)])


@dataclasses.dataclass(frozen=True)
class MotorFacts:
    """Motor and gearbox. Torques are motor side; joint side = gear x motor."""

    gear_ratio: float
    motor_torque_limit: float  # N*m, motor side
    max_no_load_speed_rpm: float
    reflected_inertia: float  # kg*m^2 at the joint (rotor inertia x gear^2)

    @property
    def joint_torque_limit(self) -> float:
        """Joint-side torque limit (N*m)."""
        return self.gear_ratio * self.motor_torque_limit

    @property
    def rotor_inertia(self) -> float:
        """Rotor inertia on the motor side (kg*m^2)."""
        return self.reflected_inertia / self.gear_ratio**2


MOTORS = {
    "hip_roll": MotorFacts(25.0, 4.5, 2900.0, 0.038125),
    "hip_yaw": MotorFacts(25.0, 4.5, 2900.0, 0.038125),
    "hip_pitch": MotorFacts(16.0, 12.2, 1300.0, 0.09344),
    "knee": MotorFacts(16.0, 12.2, 1300.0, 0.09344),
    "foot": MotorFacts(50.0, 0.9, 5500.0, 0.01225),
}

KNEE_SPRING_STIFFNESS = 1500.0  # N*m/rad (shin joint), Agility's model
HEEL_SPRING_STIFFNESS = 1250.0  # N*m/rad (heel-spring joint), Agility's model

PELVIS = BodyFacts(
    name="pelvis",
    parent="world",
    p_PB=(0.0, 0.0, 0.0),
    mass=10.33,
    p_BCm=(0.05066, 0.000346, 0.02841),
    inertia=(0.085821, 0.049222, 0.08626, 1.276e-05, -0.00016022, -0.000414),
    lateral_axis=1,
)

# Left leg, root to tip.
LEFT_LEG = (
    BodyFacts(
        "hip_roll", "pelvis", (0.021, 0.135, 0.0), (0, 0, -1), (0, 1, 0),
        JointFacts(-15 * DEG, 22.5 * DEG, damping=1.0, motor="hip_roll"),
        1.82, (-0.01793, 0.0001, -0.04428),
        (0.003431, 0.003793, 0.002135, -6.65e-07, -0.00084, 3.99e-06),
        lateral_axis=1,
    ),
    BodyFacts(
        "hip_yaw", "hip_roll", (0.0, 0.0, -0.07), (0, 0, 1), (0, 1, 0),
        JointFacts(-22.5 * DEG, 22.5 * DEG, damping=1.0, motor="hip_yaw"),
        1.171, (0.0, -1e-05, -0.034277),
        (0.002443, 0.002803, 0.000842, -4e-08, 2.462e-07, -2.71e-08),
        lateral_axis=1,
    ),
    BodyFacts(
        "hip_pitch", "hip_yaw", (0.0, 0.0, -0.09), (0, 0, -1), (1, 0, 0),
        JointFacts(-50 * DEG, 80 * DEG, damping=1.0, motor="hip_pitch"),
        5.52, (0.05946, 5e-05, -0.03581),
        (0.010898, 0.029714, 0.030257, -0.0002669, -5.721e-05, 9.17e-06),
    ),
    BodyFacts(
        "knee", "hip_pitch", (0.12, 0.0, 0.0045),
        (0.70711, -0.70711, 0), (0.70711, 0.70711, 0),
        JointFacts(-164 * DEG, -37 * DEG, reference_angle=-45 * DEG,
                   damping=1.0, motor="knee"),
        0.7578, (0.023, 0.03207, -0.002181),
        (0.001376, 0.0010335, 0.0021637, -0.00039744, -4.085e-05, -5.374e-05),
    ),
    BodyFacts(
        "knee_spring", "knee", (0.06068, 0.08241, 0.0), joint=None,
        mass=0.186, p_BCm=(0.0836, 0.0034, 0.0),
        inertia=(5.215e-05, 0.00041205, 0.0003669, 6.87e-06, 0.0, 0.0),
    ),
    BodyFacts(
        "shin", "knee", (0.06068, 0.04741, 0.0),
        joint=JointFacts(-20 * DEG, 20 * DEG, damping=0.1,
                         spring_stiffness=KNEE_SPRING_STIFFNESS),
        mass=0.577, p_BCm=(0.18338, 0.001169, 0.0002123),
        inertia=(0.00035939, 0.014728, 0.014707, -0.00020981, 2.266e-05, -1.2e-07),
    ),
    BodyFacts(
        "tarsus", "shin", (0.43476, 0.02, 0.0),
        (0.52992, 0.84805, 0), (-0.84805, 0.52992, 0),
        JointFacts(50 * DEG, 170 * DEG, reference_angle=58 * DEG, damping=0.1),
        0.782, (0.11046, -0.03058, -0.00131),
        (0.00039238, 0.013595, 0.013674, 0.00023651, -4.987e-05, -4.82e-06),
    ),
    BodyFacts(
        "heel_spring", "tarsus", (-0.01269, -0.03059, 0.00092),
        (-0.91211, 0.40829, 0.036948), (-0.40992, -0.90952, -0.068841),
        JointFacts(spring_stiffness=HEEL_SPRING_STIFFNESS),
        0.126, (0.081, 0.0022, 0.0),
        (2.959e-05, 0.00022231, 0.0002007, 7.15e-06, -6e-07, 1e-07),
    ),
    BodyFacts(
        "foot_crank", "tarsus", (0.058, -0.034, 0.02275),
        joint=JointFacts(-140 * DEG, -30 * DEG, damping=1.0),
        mass=0.1261, p_BCm=(0.00493, 2e-05, -0.00215),
        inertia=(2.6941e-05, 4.9621e-05, 6.3362e-05, -2.1e-09, -3.9623e-06, -1.09e-08),
    ),
    BodyFacts(
        "foot", "tarsus", (0.408, -0.04, 0.0),
        joint=JointFacts(-140 * DEG, -30 * DEG, damping=1.0, motor="foot"),
        mass=0.1498, p_BCm=(0.00474, 0.02748, -0.00014),
        inertia=(0.00017388, 0.00016793, 0.00033261, 0.00011814, 1.36e-06, -4e-07),
    ),
)


@dataclasses.dataclass(frozen=True)
class RodFacts:
    """A rigid rod closing a kinematic loop, modelled as a distance constraint.

    The rod's root is a point on ``root_body``; the rod frame there has the
    orientation ``R_root_rod`` (x axis along the rod) at the reference
    configuration, and its far end is ``length`` along x, where it attaches
    to ``tip_body``. ``mass`` (kg) is lumped half at each end.
    """

    name: str
    root_body: str
    p_root: tuple[float, float, float]
    x_axis_in_root: tuple[float, float, float]
    y_axis_in_root: tuple[float, float, float]
    tip_body: str
    length: float
    mass: float


LEFT_RODS = (
    RodFacts("achilles_rod", "hip_pitch", (0.0, 0.0, 0.045),
             (0.7922, -0.60599, -0.072096), (0.60349, 0.79547, -0.054922),
             "heel_spring", 0.5012, 0.1567),
    RodFacts("plantar_rod", "foot_crank", (0.055, 0.0, -0.00791),
             (1, 0, 0), (0, 1, 0), "foot", 0.35012, 0.1186),
)

# Foot sole: the segment along the bottom of the foot (in the foot frame) and
# the radius of the source's contact capsule, m.
FOOT_SOLE_TOE = (-0.052821, 0.092622, 0.0)  # the front end (points along +x world at rest)
FOOT_SOLE_HEEL = (0.069746, -0.010224, 0.0)
FOOT_SOLE_RADIUS = 0.02

# A standing configuration of the source ("home" keyframe), for tests and as
# the fixed-point solver's first guess: pelvis height (m) and left-leg joint
# angles (rad); the right leg mirrors them (hip roll and yaw negated).
HOME_PELVIS_HEIGHT = 1.0059301
HOME_LEFT_LEG = {
    "hip_roll": 0.00449956,
    "hip_yaw": 0.0,
    "hip_pitch": 0.497301,
    "knee": -1.1997,
    "shin": 0.0,
    "tarsus": 1.42671,
    "heel_spring": 0.0,
    "foot_crank": -1.52439,
    "foot": -1.59681,
}

# Joints whose angle changes sign in the mirror image (rotation about an axis
# lying in the sagittal plane).
MIRROR_NEGATED_JOINTS = ("hip_roll", "hip_yaw")


def _mirror_matrix(axis: int) -> np.ndarray:
    m = np.eye(3)
    m[axis, axis] = -1.0
    return m


def lateral_axis_of(name: str) -> int:
    if name in ("world", PELVIS.name):
        return 1
    for body in LEFT_LEG:
        if body.name == name:
            return body.lateral_axis
    raise KeyError(f"Unknown body '{name}'")


def mirror_body(body: BodyFacts) -> BodyFacts:
    """The right-leg body that mirrors a left-leg one in the sagittal plane.

    Placement is reflected in the parent's lateral axis, inertia in the
    body's own; a hinge about an in-plane axis has its range negated.
    """
    Mp = _mirror_matrix(lateral_axis_of(body.parent))
    Mc = _mirror_matrix(body.lateral_axis)
    R = Mp @ body.rotation_PB() @ Mc
    com = Mc @ np.asarray(body.p_BCm)
    ixx, iyy, izz, ixy, ixz, iyz = body.inertia
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    Im = Mc @ I @ Mc
    joint = body.joint
    if joint is not None and body.name in MIRROR_NEGATED_JOINTS:
        joint = dataclasses.replace(
            joint,
            lower=None if joint.upper is None else -joint.upper,
            upper=None if joint.lower is None else -joint.lower,
            reference_angle=-joint.reference_angle,
        )
    return dataclasses.replace(
        body,
        p_PB=tuple(Mp @ np.asarray(body.p_PB)),
        x_axis_in_parent=tuple(R[:, 0]),
        y_axis_in_parent=tuple(R[:, 1]),
        joint=joint,
        p_BCm=tuple(com),
        inertia=(Im[0, 0], Im[1, 1], Im[2, 2], Im[0, 1], Im[0, 2], Im[1, 2]),
    )


def mirror_rod(rod: RodFacts) -> RodFacts:
    Mp = _mirror_matrix(lateral_axis_of(rod.root_body))
    x = Mp @ np.asarray(rod.x_axis_in_root, dtype=float)
    y = Mp @ np.asarray(rod.y_axis_in_root, dtype=float)
    return dataclasses.replace(
        rod,
        p_root=tuple(Mp @ np.asarray(rod.p_root)),
        x_axis_in_root=tuple(x),
        y_axis_in_root=tuple(y),
    )


def leg_bodies(side: str) -> tuple[BodyFacts, ...]:
    """The leg bodies of one side, with side-prefixed names."""
    bodies = LEFT_LEG if side == "left" else tuple(mirror_body(b) for b in LEFT_LEG)
    return tuple(_prefixed(b, side) for b in bodies)


def leg_rods(side: str) -> tuple[RodFacts, ...]:
    rods = LEFT_RODS if side == "left" else tuple(mirror_rod(r) for r in LEFT_RODS)
    return tuple(
        dataclasses.replace(
            r, name=f"{side}_{r.name}", root_body=f"{side}_{r.root_body}",
            tip_body=f"{side}_{r.tip_body}")
        for r in rods
    )


def home_joint_angles(side: str) -> dict[str, float]:
    """Home-keyframe joint angles of one leg (rad), keyed by full joint name."""
    sign = {j: (-1.0 if side == "right" and j in MIRROR_NEGATED_JOINTS else 1.0)
            for j in HOME_LEFT_LEG}
    return {f"{side}_{j}": sign[j] * q for j, q in HOME_LEFT_LEG.items()}


def _prefixed(body: BodyFacts, side: str) -> BodyFacts:
    parent = body.parent if body.parent == PELVIS.name else f"{side}_{body.parent}"
    return dataclasses.replace(body, name=f"{side}_{body.name}", parent=parent)
