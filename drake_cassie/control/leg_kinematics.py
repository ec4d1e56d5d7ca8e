"""Inverse kinematics of one Cassie leg, on the plant, with measured springs.

Unknowns (rad): hip roll, hip yaw, hip pitch, knee, tarsus (passive) and
foot of one leg. Equations (6): the sole centre at a target point in the
world (3, m), the sole line level (1), the sole's heading equal to a target
yaw (1, rad), and the achilles rod closed (1, m). The pelvis pose and the
two spring deflections (shin, heel spring) are given, so the solution
accounts for the measured spring angles; Cassie has no ankle roll, so the
foot's roll follows from the rest. Solved by Newton's method, warm-started
from the previous solution, with the equations' Jacobian taken from the
plant's kinematic Jacobians (the sole's spatial velocity and the rod ends'
translational velocities per joint rate, ``MultibodyPlant.CalcJacobian*``):
one kinematics pass per iteration instead of one per unknown.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_cassie import names
from drake_cassie.robot import cassie_description as facts
from drake_cassie.robot.write_model import loop_closures

IK_JOINTS = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "tarsus", "foot")
SPRING_JOINTS = ("shin", "heel_spring")


@dataclasses.dataclass
class LegIkResult:
    angles: np.ndarray  # rad, IK_JOINTS order
    residual: float  # max |equation error| (m or rad)
    iterations: int


def wrap_angle(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


class LegInverseKinematics:
    """Per-leg IK solver owning a scratch plant context."""

    def __init__(self, plant: MultibodyPlant, side: str, *, tolerance: float = 1e-6,
                 max_iterations: int = 8):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._side = side
        self._pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._foot = plant.GetBodyByName(names.leg_name(side, "foot"))
        self._joints = [plant.GetJointByName(names.leg_name(side, j)) for j in IK_JOINTS]
        foot_joint = self._joints[IK_JOINTS.index("foot")]
        # The foot joint's axis in the foot body's frame.
        self._foot_axis_F = (foot_joint.frame_on_child().GetFixedPoseInBodyFrame().rotation()
                             .matrix() @ foot_joint.revolute_axis())
        self._springs = [plant.GetJointByName(names.leg_name(side, j)) for j in SPRING_JOINTS]
        self._lower = np.array([j.position_lower_limits()[0] for j in self._joints])
        self._upper = np.array([j.position_upper_limits()[0] for j in self._joints])
        rod = next(l for l in loop_closures()
                   if l.name == names.leg_name(side, "achilles_rod"))
        self._rod = rod
        self._rod_A = plant.GetBodyByName(rod.body_A)
        self._rod_B = plant.GetBodyByName(rod.body_B)
        self._rod_p_AP = np.asarray(rod.p_AP, dtype=float)
        self._rod_p_BQ = np.asarray(rod.p_BQ, dtype=float)
        self._heel = np.asarray(facts.FOOT_SOLE_HEEL)
        self._sole_center = 0.5 * (self._heel + np.asarray(facts.FOOT_SOLE_TOE))
        self._sole_direction = np.asarray(facts.FOOT_SOLE_TOE) - self._heel
        self._tolerance = tolerance
        self._max_iterations = max_iterations
        self.position_indices = np.array([j.position_start() for j in self._joints])
        self._velocity_indices = np.array([j.velocity_start() for j in self._joints])

    def set_pelvis_and_springs(self, X_WP: RigidTransform, spring_angles) -> None:
        self._plant.SetFreeBodyPose(self._context, self._pelvis, X_WP)
        for joint, a in zip(self._springs, spring_angles):
            joint.set_angle(self._context, a)

    def _set_angles(self, angles) -> None:
        for joint, a in zip(self._joints, angles):
            joint.set_angle(self._context, a)

    def sole_pose(self, angles):
        """Sole centre (m, world) and sole direction heel to toe (m, world) for ``angles``."""
        self._set_angles(angles)
        X_WF = self._plant.EvalBodyPoseInWorld(self._context, self._foot)
        R_WF = X_WF.rotation().matrix()
        return X_WF.translation() + R_WF @ self._sole_center, R_WF @ self._sole_direction

    def _rod_ends(self):
        """World positions (m) of the achilles rod's two ends at the context's angles."""
        ends = []
        for body, point in ((self._rod_A, self._rod_p_AP), (self._rod_B, self._rod_p_BQ)):
            X = self._plant.EvalBodyPoseInWorld(self._context, body)
            ends.append(X.translation() + X.rotation().matrix() @ point)
        return ends

    def _residual(self, angles, p_target, yaw_target):
        """Equation errors at ``angles``, and the sole direction and rod vector they used."""
        center, d = self.sole_pose(angles)
        pA, pB = self._rod_ends()
        rod = pB - pA
        r = np.concatenate([
            center - p_target,
            [d[2] / np.linalg.norm(d),
             wrap_angle(np.arctan2(d[1], d[0]) - yaw_target),
             np.linalg.norm(rod) - self._rod.length]])
        return r, d, rod

    def residual(self, angles, p_target_W, yaw_target: float) -> np.ndarray:
        """Equation errors (6: sole centre m, level, heading rad, rod length m) at ``angles``."""
        return self._residual(angles, np.asarray(p_target_W, dtype=float), yaw_target)[0]

    def residual_jacobian(self, angles) -> np.ndarray:
        """d(residual)/d(angles) (6 x 6), rows as the equations, columns IK_JOINTS.

        From the plant's Jacobians at ``angles`` (the pelvis and springs as
        set): the sole centre's spatial velocity gives the position rows and,
        through d' = w x d for the sole direction d, the level and heading
        rows; the rod ends' velocities give the rod-length row.
        """
        _, d, rod = self._residual(angles, np.zeros(3), 0.0)
        return self._jacobian(d, rod)

    def _jacobian(self, d, rod) -> np.ndarray:
        # At the angles last set in the context (kinematics cached there).
        plant, context, world = self._plant, self._context, self._plant.world_frame()
        kV = JacobianWrtVariable.kV
        J_sole = plant.CalcJacobianSpatialVelocity(
            context, kV, self._foot.body_frame(), self._sole_center, world,
            world)[:, self._velocity_indices]
        J_rod = (plant.CalcJacobianTranslationalVelocity(
                     context, kV, self._rod_B.body_frame(), self._rod_p_BQ, world, world)
                 - plant.CalcJacobianTranslationalVelocity(
                     context, kV, self._rod_A.body_frame(), self._rod_p_AP, world,
                     world))[:, self._velocity_indices]
        d_dot = np.cross(J_sole[:3].T, d).T  # (3, 6): dd/dq_i = w_i x d
        J = np.empty((6, 6))
        J[:3] = J_sole[3:]
        J[3] = d_dot[2] / np.linalg.norm(d)
        J[4] = (d[0] * d_dot[1] - d[1] * d_dot[0]) / (d[0] ** 2 + d[1] ** 2)
        J[5] = rod @ J_rod / np.linalg.norm(rod)
        return J

    def level_sole_foot_angle(self, angles) -> float:
        """Foot-joint angle (rad) that levels the sole, the other angles fixed.

        Call :meth:`set_pelvis_and_springs` with the *measured* pelvis pose
        first: this keeps a stance foot flat on the ground whatever the
        pelvis does. In closed form: turning the foot by t about its joint
        axis a (world) turns the sole direction d about a, and its vertical
        component A cos t + B sin t + C vanishes at the root nearest t = 0
        (A = d_z - a_z (a.d), B = (a x d)_z, C = a_z (a.d)).
        """
        q = np.asarray(angles, dtype=float)
        foot = IK_JOINTS.index("foot")
        _, d = self.sole_pose(q)
        a = self._plant.EvalBodyPoseInWorld(self._context, self._foot).rotation().matrix() \
            @ self._foot_axis_F
        along = float(a @ d)
        A, B, C = d[2] - a[2] * along, float(np.cross(a, d)[2]), a[2] * along
        radius = np.hypot(A, B)
        if radius < 1e-12:  # the axis is vertical: turning the foot cannot level the sole
            return float(q[foot])
        phase = np.arctan2(B, A)
        spread = np.arccos(np.clip(-C / radius, -1.0, 1.0))
        turn = min((wrap_angle(phase + spread), wrap_angle(phase - spread)), key=abs)
        return float(np.clip(q[foot] + turn, self._lower[foot], self._upper[foot]))

    def solve(self, p_target_W, yaw_target: float, initial_angles) -> LegIkResult:
        """Joint angles putting the sole centre at ``p_target_W`` with heading ``yaw_target``.

        Call :meth:`set_pelvis_and_springs` first. Angles are clipped to the
        joint limits at each step; the result reports the residual left.
        """
        q = np.clip(np.asarray(initial_angles, dtype=float), self._lower, self._upper)
        p_target_W = np.asarray(p_target_W, dtype=float)
        r, d, rod = self._residual(q, p_target_W, yaw_target)
        iterations = 0
        for iterations in range(1, self._max_iterations + 1):
            if np.max(np.abs(r)) < self._tolerance:
                break
            J = self._jacobian(d, rod)
            try:
                step = np.linalg.solve(J, -r)
            except np.linalg.LinAlgError:  # a singular leg (knee at a limit): least squares
                step = np.linalg.lstsq(J, -r, rcond=1e-8)[0]
            # Limit the step so a far target does not throw the leg around.
            scale = min(1.0, 0.5 / max(np.max(np.abs(step)), 1e-12))
            q = np.clip(q + scale * step, self._lower, self._upper)
            r, d, rod = self._residual(q, p_target_W, yaw_target)
        return LegIkResult(q, float(np.max(np.abs(r))), iterations)
