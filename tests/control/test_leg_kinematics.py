"""Leg inverse kinematics: its Jacobian is the equations' derivative, and it solves."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.control.leg_kinematics import IK_JOINTS, LegInverseKinematics
from drake_cassie.control.walking import walking_cassie_config
from drake_cassie.robot.cassie_plant import AddCassie
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint


@pytest.fixture(scope="module")
def standing():
    builder = DiagramBuilder()
    plant = AddCassie(builder, walking_cassie_config()).plant
    return plant, SolveStandingFixedPoint(plant, 0.95).positions


def leg_at_rest(plant, q, side):
    ik = LegInverseKinematics(plant, side)
    pelvis = RigidTransform(RollPitchYaw(0.03, -0.02, 0.4), [0.1, -0.2, 0.95])
    springs = [q[plant.GetJointByName(names.leg_name(side, j)).position_start()]
               for j in ("shin", "heel_spring")]
    ik.set_pelvis_and_springs(pelvis, springs)
    return ik, q[ik.position_indices].copy()


@pytest.mark.parametrize("side", names.SIDES)
def test_residual_jacobian_matches_central_differences(standing, side):
    """At a bent, turned leg the analytic Jacobian matches central differences to 1e-6."""
    plant, q = standing
    ik, angles = leg_at_rest(plant, q, side)
    angles += np.array([0.05, -0.1, 0.2, -0.15, 0.1, -0.2])
    target, yaw = np.array([0.2, -0.1, 0.1]), 0.3
    J = ik.residual_jacobian(angles)
    eps = 1e-6
    J_fd = np.column_stack([
        (ik.residual(angles + eps * e, target, yaw) - ik.residual(angles - eps * e, target, yaw))
        / (2 * eps) for e in np.eye(len(IK_JOINTS))])
    np.testing.assert_allclose(J, J_fd, atol=1e-6)
    assert np.linalg.matrix_rank(J) == 6


@pytest.mark.parametrize("side", names.SIDES)
def test_solve_reaches_a_moved_sole_target(standing, side):
    """Sole centre moved 5 / 3 / 4 cm and turned 0.1 rad from the standing leg's: the solve
    from the standing angles meets all six equations to 1e-6 within 6 Newton steps."""
    plant, q = standing
    ik, rest = leg_at_rest(plant, q, side)
    center, d = ik.sole_pose(rest)
    target = center + np.array([0.05, 0.03, 0.04])
    yaw = float(np.arctan2(d[1], d[0])) + 0.1
    result = ik.solve(target, yaw, rest)
    assert result.residual < 1e-6, result
    assert result.iterations <= 6
    np.testing.assert_allclose(ik.sole_pose(result.angles)[0], target, atol=1e-6)
    assert np.max(np.abs(ik.residual(result.angles, target, yaw))) < 1e-6


@pytest.mark.parametrize("side", names.SIDES)
def test_level_sole_foot_angle_levels_the_sole_in_closed_form(standing, side):
    """From a sole tilted 0.3 rad by the foot joint (pelvis pitched and rolled), the closed-form
    foot angle leaves a slope under 1e-9, and is the root nearest the current angle."""
    plant, q = standing
    ik, rest = leg_at_rest(plant, q, side)
    foot = IK_JOINTS.index("foot")
    level = ik.level_sole_foot_angle(rest)
    for tilt in (-0.3, 0.3):
        tilted = rest.copy()
        tilted[foot] = level + tilt
        angle = ik.level_sole_foot_angle(tilted)
        tilted[foot] = angle
        _, d = ik.sole_pose(tilted)
        assert abs(d[2] / np.linalg.norm(d)) < 1e-9
        assert angle == pytest.approx(level, abs=1e-9)
