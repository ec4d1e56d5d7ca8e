"""LocalPlannerSystem: infeasible or failing solves fall back instead of raising."""

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from drake_cassie.navigation.global_planner import plan_global_path
from drake_cassie.navigation.local_planner_system import LocalPlannerSystem
from drake_cassie.navigation.mpc_dcbf import MpcDcbfConfig, MpcDcbfPlanner
from drake_cassie.navigation.scenario import load_scenario
from drake_cassie.navigation.state_estimator import steady_state_of
from drake_cassie.sysid.model import load_paper_cnn_model

MODEL = load_paper_cnn_model()
NOMINAL = np.array([0.0, 0.0, 0.98, 0.0])


@pytest.fixture
def planner_and_context():
    scenario = load_scenario()
    planner = MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig())
    system = LocalPlannerSystem(planner, plan_global_path(scenario), NOMINAL)
    context = system.CreateDefaultContext()
    system.get_pose_world_input_port().FixValue(context, [0.0, 0.0, 0.0])
    system.get_estimated_state_input_port().FixValue(context, steady_state_of(MODEL, NOMINAL))
    system.get_filtered_command_input_port().FixValue(context, NOMINAL)
    simulator = Simulator(system, context)
    return system, simulator


def update(system, simulator, time):
    """Simulate through the periodic planner update at ``time``; return the new command."""
    simulator.AdvanceTo(time + 1e-6)
    assert system.records[-1].time == pytest.approx(time)
    return system.get_command_output_port().Eval(simulator.get_context()).copy()


def test_forced_infeasible_problem_triggers_fallback_not_exception(planner_and_context):
    """A failed MPC falls back to the previous plan's next command, then to a safe stop."""
    system, simulator = planner_and_context
    context = simulator.get_mutable_context()
    first = update(system, simulator, 0.0)
    assert system.records[-1].success and system.records[-1].fallback is None
    plan = context.get_abstract_state(0).get_value().plan
    np.testing.assert_allclose(first, plan.inputs[0])

    # An estimate the planner cannot use (lost): walk along the last plan.
    nominal_state = steady_state_of(MODEL, NOMINAL)
    system.get_estimated_state_input_port().FixValue(context, np.full(nominal_state.size, np.nan))
    second = update(system, simulator, 0.1)
    record = system.records[-1]
    assert not record.success
    assert record.fallback == "previous_plan"
    assert "non-finite planner inputs" in record.status
    np.testing.assert_allclose(second, plan.inputs[1])

    horizon = system.planner.config.horizon_steps
    for step in range(2, horizon + 2):
        command = update(system, simulator, 0.1 * step)
    assert system.records[-1].fallback == "safe_stop"
    np.testing.assert_allclose(command, [0.0, 0.0, NOMINAL[2], 0.0])
    assert sum(r.fallback == "previous_plan" for r in system.records) == horizon - 1

    # Recovery: a feasible state gives a fresh plan again.
    system.get_estimated_state_input_port().FixValue(context, nominal_state)
    update(system, simulator, 0.1 * (horizon + 2))
    assert system.records[-1].success


def test_infeasible_step_next_to_an_obstacle_brakes_instead_of_following_the_old_plan(
        planner_and_context):
    """Heading into a pillar at 3 m/s from its clearance's edge is infeasible; the old plan,
    rolled out from there, would enter the pillar, so the planner stops instead."""
    system, simulator = planner_and_context
    context = simulator.get_mutable_context()
    update(system, simulator, 0.0)
    assert system.records[-1].success
    pillar = system.planner.scenario.obstacles[1]
    clearance = pillar.radius + system.planner.scenario.robot_radius + \
        system.planner.config.safety_buffer
    system.get_estimated_state_input_port().FixValue(
        context, steady_state_of(MODEL, [3.0, 0.0, 0.98, 0.0]))
    system.get_pose_world_input_port().FixValue(
        context, [pillar.center[0] - clearance - 0.01, pillar.center[1], 0.0])
    command = update(system, simulator, 0.1)
    record = system.records[-1]
    assert not record.success and "Infeasible" in record.status
    assert record.fallback == "safe_stop"
    np.testing.assert_allclose(command, [0.0, 0.0, NOMINAL[2], 0.0])


def test_safe_stop_never_stays_inside_an_obstacles_clearance(planner_and_context):
    """Failing inside a pillar's buffered clearance, the fallback steps out, away from it."""
    system, simulator = planner_and_context
    context = simulator.get_mutable_context()
    pillar = system.planner.scenario.obstacles[1]
    inside = np.array([pillar.center[0] - 0.8 - 0.3 + 0.05, pillar.center[1], 0.3])
    system.get_pose_world_input_port().FixValue(context, inside)
    system.get_estimated_state_input_port().FixValue(context, np.full(
        system.get_estimated_state_input_port().size(), np.nan))  # forces a failure
    command = update(system, simulator, 0.0)
    record = system.records[-1]
    assert record.fallback == "recover"
    yaw = inside[2]
    away_W = np.array([np.cos(yaw) * command[0] - np.sin(yaw) * command[1],
                       np.sin(yaw) * command[0] + np.cos(yaw) * command[1]])
    np.testing.assert_allclose(away_W, [-system.planner.config.recovery_speed, 0.0], atol=1e-9)
    assert command[3] == 0.0 and command[2] == pytest.approx(NOMINAL[2])


def test_solver_exception_is_recorded_and_falls_back(planner_and_context, monkeypatch):
    """An exception inside the MPC is caught, recorded, and answered with a safe stop."""
    system, simulator = planner_and_context

    def broken_solve(*args, **kwargs):
        raise RuntimeError("solver crashed")

    monkeypatch.setattr(system.planner, "solve", broken_solve)
    command = update(system, simulator, 0.0)
    record = system.records[-1]
    assert record.fallback == "safe_stop"
    assert record.status == "exception: solver crashed"
    np.testing.assert_allclose(command, [0.0, 0.0, NOMINAL[2], 0.0])


def test_non_finite_inputs_fall_back(planner_and_context):
    """A NaN pose is refused before the MPC and recorded as a fallback."""
    system, simulator = planner_and_context
    context = simulator.get_mutable_context()
    system.get_pose_world_input_port().FixValue(context, [np.nan, 0.0, 0.0])
    command = update(system, simulator, 0.0)
    assert np.all(np.isfinite(command))
    assert "non-finite" in system.records[-1].status
