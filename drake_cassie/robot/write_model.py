"""Write the project's Drake model of Cassie (URDF) from the facts table.

    python -m drake_cassie.robot.write_model [--output models/cassie/cassie.urdf]

The URDF holds bodies (mass, centre of mass, inertia about the centre of
mass), joints (frames, axes, limits, damping), the ten motor transmissions
(gear ratio, rotor inertia, joint-side effort limit), primitive visual
shapes and collision geometry. Three things URDF cannot say are added in
code by :func:`drake_cassie.robot.cassie_plant.AddCassie` from
:func:`loop_closures` and the facts table: the knee and heel springs
(``RevoluteSpring``; Drake's URDF parser drops ``<torsional_spring>``), and the
achilles- and plantar-rod loops (distance constraints).

A test checks that the committed URDF equals what this script writes.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_cassie import names
from drake_cassie.paths import CASSIE_MODEL_FILE
from drake_cassie.robot import cassie_description as facts

# Contact spheres per foot: heel and toe ends of the sole segment, each at
# +-FOOT_HALF_WIDTH along the foot's lateral (z) axis, so the foot resists
# roll as well as pitch. Radius = the sole capsule's radius.
FOOT_HALF_WIDTH = 0.01  # m
FOOT_FRICTION = 1.0
# Leg collision capsules slide on each other: Agility's model gives every
# geom condim 1 (frictionless contact; only its floor, which the file
# lacks, would add friction).
LEG_CAPSULE_FRICTION = 0.0


@dataclasses.dataclass
class Transform:
    R: np.ndarray
    p: np.ndarray

    def __matmul__(self, other: "Transform") -> "Transform":
        return Transform(self.R @ other.R, self.R @ other.p + self.p)

    def apply(self, p) -> np.ndarray:
        return self.R @ np.asarray(p, dtype=float) + self.p

    def inverse(self) -> "Transform":
        return Transform(self.R.T, -self.R.T @ self.p)


def _all_bodies() -> list[facts.BodyFacts]:
    bodies = [facts.PELVIS]
    for side in names.SIDES:
        bodies.extend(facts.leg_bodies(side))
    return bodies


def _reference_poses(bodies) -> dict[str, Transform]:
    """X_WB of every body at the reference configuration (joints at ref)."""
    poses = {"world": Transform(np.eye(3), np.zeros(3))}
    for b in bodies:
        X_PB = Transform(b.rotation_PB(), np.asarray(b.p_PB, dtype=float))
        poses[b.name] = poses[b.parent] @ X_PB if b.parent != "world" else X_PB
    return poses


@dataclasses.dataclass(frozen=True)
class LoopClosure:
    """A rigid rod between point p_AP on body A and p_BQ on body B (m)."""

    name: str
    body_A: str
    p_AP: tuple[float, float, float]
    body_B: str
    p_BQ: tuple[float, float, float]
    length: float
    mass: float


def loop_closures() -> list[LoopClosure]:
    """Achilles- and plantar-rod loops, with tip points found at the reference pose."""
    poses = _reference_poses(_all_bodies())
    closures = []
    for side in names.SIDES:
        for rod in facts.leg_rods(side):
            R_rod = facts.BodyFacts("", "", (0, 0, 0), rod.x_axis_in_root,
                                    rod.y_axis_in_root).rotation_PB()
            p_tip_root = np.asarray(rod.p_root) + R_rod @ np.array([rod.length, 0, 0])
            p_tip_W = poses[rod.root_body].apply(p_tip_root)
            p_tip_B = poses[rod.tip_body].inverse().apply(p_tip_W)
            closures.append(LoopClosure(rod.name, rod.root_body, tuple(rod.p_root),
                                        rod.tip_body, tuple(p_tip_B), rod.length,
                                        rod.mass))
    return closures


def _lumped_inertia(body: facts.BodyFacts, point_masses):
    """Mass, centre of mass and inertia about it after adding point masses."""
    m = body.mass
    c = np.asarray(body.p_BCm, dtype=float)
    ixx, iyy, izz, ixy, ixz, iyz = body.inertia
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if not point_masses:
        return m, c, I
    total = m + sum(mp for mp, _ in point_masses)
    c_new = (m * c + sum(mp * np.asarray(p) for mp, p in point_masses)) / total

    def shift(mass, d):
        d = np.asarray(d, dtype=float)
        return mass * (d @ d * np.eye(3) - np.outer(d, d))

    I_new = I + shift(m, c - c_new)
    for mp, p in point_masses:
        I_new += shift(mp, np.asarray(p) - c_new)
    return total, c_new, I_new


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _rpy(R: np.ndarray) -> np.ndarray:
    return RollPitchYaw(RotationMatrix(R)).vector()


def _origin(p, R) -> str:
    return f'<origin xyz="{_fmt(p)}" rpy="{_fmt(_rpy(R))}"/>'


def _segment_origin(a, b) -> tuple[str, float]:
    """Origin of a z-aligned capsule/cylinder spanning a -> b, and its length."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return _origin((a + b) / 2, R), length


# Primitive shapes (visual, and collision where noted) per body, in the body
# frame: capsules as (radius, start, end). The shin, tarsus and foot carry
# Agility's leg collision capsules (its classes collision-left/-right, which
# collide only with the other leg); other bodies get a thin link along the body.
_LEFT_SHAPES = {
    "hip_roll": [(0.045, (0, 0, 0), (0, 0, -0.07))],
    "hip_yaw": [(0.04, (0, 0, 0), (0, 0, -0.09))],
    "hip_pitch": [(0.08, (0, 0, -0.05), (0.12, 0, -0.05))],
    "knee": [(0.03, (0, 0, 0), (0.06068, 0.04741, 0))],
    "knee_spring": [(0.012, (0, 0, 0), (0.16, 0.004, 0))],
    "shin": [(0.04, (-0.06, 0, 0), (0.17, -0.01, 0)),
             (0.027, (0.17, -0.023, 0), (0.38, 0, 0)),
             (0.025, (-0.045, 0.045, 0), (0.43476, 0, 0))],
    "tarsus": [(0.028, (0.01, -0.03059, 0.00092), (0.23, -0.04, 0)),
               (0.033, (0.04, -0.07, 0.00092), (0.208, -0.04, 0)),
               (0.02, (0.208, -0.04, 0), (0.43, -0.04, 0))],
    "heel_spring": [(0.01, (0, 0, 0), (0.11, 0.004, 0))],
    "foot_crank": [(0.012, (0, 0, 0), (0.055, 0, -0.00791))],
    "foot": [(facts.FOOT_SOLE_RADIUS, facts.FOOT_SOLE_HEEL, facts.FOOT_SOLE_TOE)],
}
# Bodies whose shapes are collision geometry too. The shin and tarsus
# capsules touch the ground only in a fall and the other leg when the legs
# meet; the foot's sole capsule is for the other leg only (the foot meets
# the ground through its contact spheres), which AddCassie's collision
# filters arrange by the geometry's name (names.LEG_CONTACT_SUFFIX).
_COLLIDING = {"hip_pitch", "shin", "tarsus", "foot"}


def collision_name(body_name: str, index: int) -> str:
    """Name of a body's collision capsule; the foot's is a leg-contact-only capsule."""
    if body_name.endswith("_foot"):
        return f"{body_name}_{names.LEG_CONTACT_SUFFIX}_{index}"
    return f"{body_name}_collision_{index}"


def _shapes(body: facts.BodyFacts):
    if body.name == names.PELVIS_BODY:
        return []
    part = body.name.split("_", 1)[1]
    shapes = _LEFT_SHAPES[part]
    if body.name.startswith("right_"):
        M = np.eye(3)
        M[body.lateral_axis, body.lateral_axis] = -1.0
        shapes = [(r, tuple(M @ np.asarray(a, float)), tuple(M @ np.asarray(b, float)))
                  for r, a, b in shapes]
    return shapes


def _foot_contact_points(side: str) -> list[np.ndarray]:
    lateral = np.array([0.0, 0.0, FOOT_HALF_WIDTH])
    points = []
    for end in (facts.FOOT_SOLE_HEEL, facts.FOOT_SOLE_TOE):
        end = np.asarray(end, dtype=float)
        points += [end + lateral, end - lateral]
    return points


def _link_xml(body, point_masses) -> str:
    m, c, I = _lumped_inertia(body, point_masses)
    color = "0.8 0.8 0.85 1" if body.name == names.PELVIS_BODY else "0.25 0.3 0.4 1"
    lines = [f'  <link name="{body.name}">',
             "    <inertial>",
             f'      <origin xyz="{_fmt(c)}" rpy="0 0 0"/>',
             f'      <mass value="{m:.9g}"/>',
             f'      <inertia ixx="{I[0,0]:.9g}" iyy="{I[1,1]:.9g}" izz="{I[2,2]:.9g}" '
             f'ixy="{I[0,1]:.9g}" ixz="{I[0,2]:.9g}" iyz="{I[1,2]:.9g}"/>',
             "    </inertial>"]
    if body.name == names.PELVIS_BODY:
        ellipsoid = ('<drake:ellipsoid a="0.15" b="0.12" c="0.13"/>')
        for kind in ("visual", "collision"):
            lines += [f'    <{kind} name="pelvis_{kind}">',
                      '      <origin xyz="0.03 0 0.03" rpy="0 0 0"/>',
                      f"      <geometry>{ellipsoid}</geometry>"]
            if kind == "visual":
                lines.append(f'      <material name="pelvis_color"><color rgba="{color}"/></material>')
            lines.append(f"    </{kind}>")
    part = body.name.split("_", 1)[-1]
    for i, (r, a, b) in enumerate(_shapes(body)):
        origin, length = _segment_origin(a, b)
        kinds = ["visual"] + (["collision"] if part in _COLLIDING else [])
        for kind in kinds:
            name = collision_name(body.name, i) if kind == "collision" else f"{body.name}_{kind}_{i}"
            lines += [f'    <{kind} name="{name}">',
                      f"      {origin}",
                      f'      <geometry><capsule radius="{r:.6g}" length="{length:.9g}"/></geometry>']
            if kind == "collision" and part in names.LEG_CONTACT_PARTS:
                lines += ["      <drake:proximity_properties>",
                          f'        <drake:mu_dynamic value="{LEG_CAPSULE_FRICTION}"/>',
                          f'        <drake:mu_static value="{LEG_CAPSULE_FRICTION}"/>',
                          "      </drake:proximity_properties>"]
            if kind == "visual":
                lines.append(f'      <material name="{body.name}_color"><color rgba="{color}"/></material>')
            lines.append(f"    </{kind}>")
    if part == "foot":
        side = body.name.split("_", 1)[0]
        for i, p in enumerate(_foot_contact_points(side)):
            lines += [f'    <collision name="{body.name}_contact_{i}">',
                      f'      <origin xyz="{_fmt(p)}" rpy="0 0 0"/>',
                      f'      <geometry><sphere radius="{facts.FOOT_SOLE_RADIUS:.6g}"/></geometry>',
                      "      <drake:proximity_properties>",
                      f'        <drake:mu_dynamic value="{FOOT_FRICTION}"/>',
                      f'        <drake:mu_static value="{FOOT_FRICTION}"/>',
                      "      </drake:proximity_properties>",
                      "    </collision>"]
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_xml(body) -> str:
    R = body.rotation_PB()
    joint = body.joint
    if joint is None:
        return "\n".join([f'  <joint name="{body.name}_weld" type="fixed">',
                          f'    <parent link="{body.parent}"/>',
                          f'    <child link="{body.name}"/>',
                          f"    {_origin(body.p_PB, R)}",
                          "  </joint>"])
    ref = joint.reference_angle
    Rz = np.array([[np.cos(-ref), -np.sin(-ref), 0], [np.sin(-ref), np.cos(-ref), 0], [0, 0, 1]])
    lower = -np.pi if joint.lower is None else joint.lower
    upper = np.pi if joint.upper is None else joint.upper
    effort = facts.MOTORS[joint.motor].joint_torque_limit if joint.motor else 0.0
    velocity = (facts.MOTORS[joint.motor].max_no_load_speed_rpm * 2 * np.pi / 60
                / facts.MOTORS[joint.motor].gear_ratio) if joint.motor else 100.0
    lines = [f'  <joint name="{body.name}" type="revolute">',
             f'    <parent link="{body.parent}"/>',
             f'    <child link="{body.name}"/>',
             f"    {_origin(body.p_PB, R @ Rz)}",
             '    <axis xyz="0 0 1"/>',
             f'    <limit lower="{lower:.9g}" upper="{upper:.9g}" effort="{effort:.9g}" '
             f'velocity="{velocity:.9g}"/>',
             f'    <dynamics damping="{joint.damping:.9g}"/>',
             "  </joint>"]
    if joint.motor:
        motor = facts.MOTORS[joint.motor]
        lines += [f'  <transmission type="SimpleTransmission" name="{body.name}_transmission">',
                  f'    <actuator name="{names.motor_name(body.name)}">',
                  f'      <drake:rotor_inertia value="{motor.rotor_inertia:.9g}"/>',
                  f'      <drake:gear_ratio value="{motor.gear_ratio:.9g}"/>',
                  "    </actuator>",
                  f'    <joint name="{body.name}"/>',
                  "  </transmission>"]
    return "\n".join(lines)


def cassie_urdf() -> str:
    """The Cassie URDF text."""
    bodies = _all_bodies()
    lumped: dict[str, list] = {b.name: [] for b in bodies}
    for loop in loop_closures():
        lumped[loop.body_A].append((loop.mass / 2, loop.p_AP))
        lumped[loop.body_B].append((loop.mass / 2, loop.p_BQ))
    parts = ['<?xml version="1.0"?>',
             "<!-- Cassie biped for Drake, written by drake_cassie.robot.write_model",
             "     from the physical facts of Agility Robotics' published model.",
             "     Springs and rod loop closures are added in code (AddCassie). -->",
             f'<robot name="{names.MODEL_INSTANCE}" xmlns:drake="http://drake.mit.edu">']
    for body in bodies:
        parts.append(_link_xml(body, lumped[body.name]))
        if body.parent != "world":
            parts.append(_joint_xml(body))
    parts.append("</robot>\n")
    return "\n".join(parts)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--output", type=Path, default=CASSIE_MODEL_FILE)
    args = parser.parse_args(argv)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(cassie_urdf())
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
