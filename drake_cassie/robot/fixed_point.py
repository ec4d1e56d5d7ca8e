"""Static equilibrium (fixed point) of Cassie standing on both feet.

For a pelvis height h (m) it finds joint positions, joint-side motor
torques, the rod (loop-closure) tensions and one contact wrench per foot
such that, at zero velocity,

    tau_gravity(q) + tau_springs(q) + B u + sum_f J_f(q)^T W_f
        + sum_l lambda_l (J_P,l - J_Q,l)^T u_PQ,l = 0          (24 equations)
    |p_Q,l - p_P,l| = rod length                              (4 loops)

with the pelvis level (zero roll, pitch and yaw) at height h above the
ground, pelvis y = 0, both soles flat on the ground (sole contact spheres
touching z = 0) with their centres at world x = 0, the whole-body centre of
mass above them, neither horizontal force nor yaw moment at the feet, and
the same load and pitch moment on both feet (the two-foot stance is
statically indeterminate). The 47 equations in 45 unknowns (18 joint
angles, pelvis x, 10 torques, 4 rod tensions, 2 foot wrenches) are
consistent but of rank 44: an internal squeeze (the hip-roll motors pushing
the legs apart, held by opposite foot roll moments) costs nothing. They are
solved by Gauss-Newton with minimum-norm steps, which from the squeeze-free
first guess add none (hip-roll torques mirror to 0.04 N*m; tested); the
result satisfies every equation to ~1e-10.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ForceElementIndex, JacobianWrtVariable, RevoluteSpring

from drake_cassie import names
from drake_cassie.robot import cassie_description as facts
from drake_cassie.robot.write_model import loop_closures

PELVIS_HEIGHT_RANGE = (0.80, 1.02)  # m, heights the solver is tested on


class FixedPointError(RuntimeError):
    """The fixed-point solver did not converge."""


@dataclasses.dataclass
class StandingFixedPoint:
    """A static standing equilibrium.

    Attributes:
      pelvis_height: m above the ground.
      positions: plant positions q (25).
      motor_torques: joint-side torques (N*m), ACTUATORS order.
      rod_tensions: loop-closure force along each rod (N, + = tension), in
        ``loop_closures()`` order.
      foot_wrenches: per foot [moment (N*m); force (N)] at the sole centre,
        expressed in the world frame, FOOT_BODIES order.
      statics_residual: max |generalized force imbalance| (N or N*m).
      loop_closure_error: max |rod length error| (m).
      constraint_residual: max |kinematic task error| (m or rad).
    """

    pelvis_height: float
    positions: np.ndarray
    motor_torques: np.ndarray
    rod_tensions: np.ndarray
    foot_wrenches: np.ndarray
    statics_residual: float
    loop_closure_error: float
    constraint_residual: float

    def motor_positions(self, plant: MultibodyPlant) -> np.ndarray:
        """Motor joint angles (rad), MOTOR_JOINTS order."""
        return np.array([self.positions[plant.GetJointByName(j).position_start()]
                         for j in names.MOTOR_JOINTS])


def sole_center() -> np.ndarray:
    """Centre of the sole segment in the foot frame (m)."""
    return 0.5 * (np.asarray(facts.FOOT_SOLE_HEEL) + np.asarray(facts.FOOT_SOLE_TOE))


def plant_springs(plant: MultibodyPlant) -> list[RevoluteSpring]:
    springs = []
    for i in range(plant.num_force_elements()):
        element = plant.get_force_element(ForceElementIndex(i))
        if isinstance(element, RevoluteSpring):
            springs.append(element)
    return springs


class _Problem:
    """Residual of the fixed-point equations in scaled unknowns."""

    FORCE_SCALE = 100.0  # N or N*m per unit of the scaled force unknowns

    def __init__(self, plant: MultibodyPlant, pelvis_height: float):
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.h = pelvis_height
        self.world = plant.world_frame()
        self.pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self.joints = [plant.GetJointByName(names.leg_name(s, j))
                       for s in names.SIDES
                       for j in names.LEG_MOTOR_JOINTS + names.LEG_PASSIVE_JOINTS]
        self.feet = [plant.GetBodyByName(f) for f in names.FOOT_BODIES]
        self.loops = loop_closures()
        self.loop_bodies = [(plant.GetBodyByName(l.body_A), plant.GetBodyByName(l.body_B))
                            for l in self.loops]
        self.springs = plant_springs(plant)
        self.B = plant.MakeActuationMatrix()
        self.nj = len(self.joints)
        self.nu = plant.num_actuators()
        self.nl = len(self.loops)
        self.n = self.nj + 1 + self.nu + self.nl + 12
        c = sole_center()
        self.p_F_center = c
        self.p_F_heel = np.asarray(facts.FOOT_SOLE_HEEL)
        self.toe_minus_heel = np.asarray(facts.FOOT_SOLE_TOE) - self.p_F_heel
        # sole contact spheres touch the ground when their centres are at r
        self.sole_height = facts.FOOT_SOLE_RADIUS

    def unpack(self, z):
        i = 0
        angles = z[i:i + self.nj]; i += self.nj
        pelvis_x = z[i]; i += 1
        u = z[i:i + self.nu] * self.FORCE_SCALE; i += self.nu
        lam = z[i:i + self.nl] * self.FORCE_SCALE; i += self.nl
        W = z[i:i + 12].reshape(2, 6) * self.FORCE_SCALE
        return angles, pelvis_x, u, lam, W

    def set_configuration(self, angles, pelvis_x):
        self.plant.SetFreeBodyPose(self.context, self.pelvis,
                                   RigidTransform([pelvis_x, 0.0, self.h]))
        for joint, a in zip(self.joints, angles):
            joint.set_angle(self.context, a)

    def residual(self, z, parts=False):
        plant, ctx, W_frame = self.plant, self.context, self.world
        angles, pelvis_x, u, lam, W = self.unpack(z)
        self.set_configuration(angles, pelvis_x)
        tau = plant.CalcGravityGeneralizedForces(ctx) + self.B @ u
        for spring in self.springs:
            joint = spring.joint()
            tau[joint.velocity_start()] -= spring.GetStiffness(ctx) * (
                joint.get_angle(ctx) - spring.GetNominalAngle(ctx))
        kinematic = []
        for foot, wrench in zip(self.feet, W):
            frame = foot.body_frame()
            J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, frame,
                                                  self.p_F_center, W_frame, W_frame)
            tau += J.T @ wrench
            X = plant.EvalBodyPoseInWorld(ctx, foot)
            R = X.rotation().matrix()
            d = R @ self.toe_minus_heel
            lateral = R[:, 2]
            heel = X.multiply(self.p_F_heel)
            center = X.multiply(self.p_F_center)
            kinematic += [d[2], d[1], lateral[2], heel[2] - self.sole_height, center[0]]
        loop_errors = []
        for (A, B), loop, tension in zip(self.loop_bodies, self.loops, lam):
            pP = plant.EvalBodyPoseInWorld(ctx, A).multiply(np.asarray(loop.p_AP))
            pQ = plant.EvalBodyPoseInWorld(ctx, B).multiply(np.asarray(loop.p_BQ))
            r = pQ - pP
            dist = np.linalg.norm(r)
            loop_errors.append(dist - loop.length)
            JP = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, A.body_frame(), np.asarray(loop.p_AP), W_frame, W_frame)
            JQ = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, B.body_frame(), np.asarray(loop.p_BQ), W_frame, W_frame)
            e = r / dist
            tau += tension * (JP - JQ).T @ e
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        kinematic.append(com[0])
        # Internal wrenches of the two-foot stance are statically indeterminate:
        # choose no horizontal force or yaw moment, equal load and pitch moment.
        horizontal_force_and_yaw_moment = [W[0, 3], W[0, 4], W[1, 3], W[1, 4], W[0, 2], W[1, 2],
                                           W[0, 5] - W[1, 5], W[0, 1] - W[1, 1]]
        if parts:
            return tau, np.array(loop_errors), np.array(kinematic)
        return np.concatenate([tau / self.FORCE_SCALE, loop_errors, kinematic,
                               np.array(horizontal_force_and_yaw_moment) / self.FORCE_SCALE])

    def jacobian(self, z, eps=1e-7):
        r0 = self.residual(z)
        J = np.empty((r0.size, z.size))
        for i in range(z.size):
            dz = np.zeros_like(z)
            dz[i] = eps
            J[:, i] = (self.residual(z + dz) - self.residual(z - dz)) / (2 * eps)
        return r0, J


def SolveStandingFixedPoint(plant: MultibodyPlant, pelvis_height: float, *,
                            max_iterations: int = 50, tolerance: float = 1e-10
                            ) -> StandingFixedPoint:
    """Static standing equilibrium at ``pelvis_height`` (m); see the module doc."""
    lo, hi = PELVIS_HEIGHT_RANGE
    if not lo <= pelvis_height <= hi:
        raise ValueError(f"pelvis_height {pelvis_height} m is outside the standing "
                         f"range [{lo}, {hi}] m")
    problem = _Problem(plant, pelvis_height)
    home = {}
    for side in names.SIDES:
        home.update(facts.home_joint_angles(side))
    z = np.zeros(problem.n)
    z[:problem.nj] = [home[j.name()] for j in problem.joints]
    # First guess for the forces: half the weight on each foot.
    weight = plant.CalcTotalMass(problem.context) * 9.81
    W0 = z[problem.nj + 1 + problem.nu + problem.nl:].reshape(2, 6)
    W0[:, 5] = 0.5 * weight / problem.FORCE_SCALE
    norm = np.inf
    # Kept instead of scipy.optimize.least_squares: measured at 0.80-1.02 m, its
    # "lm" and "trf" reach |r| ~ 1e-16 and the same joint angles (1e-12 rad) but
    # drift along the squeeze to motor torques 90-2900 N*m away, in 0.3-2.6 s
    # against 0.15 s here.
    for _ in range(max_iterations):
        r, J = problem.jacobian(z)
        norm = np.max(np.abs(r))
        if norm < tolerance:
            break
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        # Backtracking on the residual norm keeps large height changes stable.
        alpha = 1.0
        while alpha > 1e-3:
            if np.max(np.abs(problem.residual(z + alpha * step))) < norm:
                break
            alpha *= 0.5
        z = z + alpha * step
    tau, loop_errors, kinematic = problem.residual(z, parts=True)
    statics = float(np.max(np.abs(tau)))
    if norm > 1e-6:
        raise FixedPointError(f"Standing fixed point at pelvis height {pelvis_height} m "
                              f"did not converge (residual {norm:.2e})")
    angles, pelvis_x, u, lam, W = problem.unpack(z)
    problem.set_configuration(angles, pelvis_x)
    return StandingFixedPoint(
        pelvis_height=pelvis_height,
        positions=plant.GetPositions(problem.context).copy(),
        motor_torques=u.copy(),
        rod_tensions=lam.copy(),
        foot_wrenches=W.copy(),
        statics_residual=statics,
        loop_closure_error=float(np.max(np.abs(loop_errors))),
        constraint_residual=float(np.max(np.abs(kinematic))),
    )
