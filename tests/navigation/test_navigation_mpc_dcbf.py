"""MPC-DCBF: barrier inequality along plans, obstacle avoidance, failures without exceptions."""

import numpy as np
import pytest

from drake_cassie.navigation.global_planner import GlobalPath, plan_global_path
from drake_cassie.navigation.local_planner_system import path_reference
from drake_cassie.navigation.mpc_dcbf import MpcConfigError, MpcDcbfConfig, MpcDcbfPlanner
from drake_cassie.navigation.scenario import load_scenario, load_scenario_from_string
from drake_cassie.sysid.model import load_paper_cnn_model

MODEL = load_paper_cnn_model()
NOMINAL = np.array([0.0, 0.0, 0.98, 0.0])

ONE_OBSTACLE = """
name: head_on
robot_radius: 0.3
workspace: {lower: [-1.0, -3.0], upper: [8.0, 3.0]}
start: {position: [0.0, 0.0], yaw: 0.0}
goal: {position: [7.0, 0.0], tolerance: 0.2}
obstacles:
  - {name: post, center: [3.0, 0.0], radius: 0.5}
"""


def closed_loop(planner, path, position, num_steps, yaw=0.0):
    """Apply each plan's first step to the prediction model; return (solutions, s, p)."""
    config = planner.config
    command = NOMINAL.copy()
    state = planner.prediction.steady_state(command, yaw)
    position = np.asarray(position, dtype=float)
    previous, solutions = None, []
    for _ in range(num_steps):
        reference = path_reference(path, position, state[-1], config.cruise_speed,
                                   config.time_step, config.horizon_steps)
        solution = planner.solve(state, position, reference, previous, command)
        solutions.append(solution)
        assert solution.success, solution.status
        previous = solution.plan
        command = previous.inputs[0]
        state, position = previous.states[1], previous.positions[1]
    return solutions, state, position


@pytest.mark.parametrize("solver, num_steps", [("clarabel", 40), ("snopt", 12)],
                         ids=["convex-qp-clarabel", "nonlinear-snopt"])
def test_dcbf_inequality_holds_along_returned_plans(solver, num_steps):
    """DCBF keeps d(p_{k+1}) >= omega_k alpha d(p_k) at every step of every returned plan."""
    scenario = load_scenario()
    planner = MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig(solver=solver))
    path = plan_global_path(scenario, [3.0, 0.3])
    solutions, _, position = closed_loop(planner, path, [3.0, 0.3], num_steps)
    assert position[0] > 3.1  # it moved towards the gap
    for solution in solutions:
        residual = planner.dcbf_residuals(solution.plan)
        assert residual.min() >= -1e-5, residual.min()
        assert np.all(solution.plan.omega >= -1e-7)


def test_plan_never_enters_an_obstacle_even_when_the_path_goes_through_it():
    """With a reference straight through a post, no plan position enters the buffered post."""
    scenario = load_scenario_from_string(ONE_OBSTACLE)
    planner = MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig())
    straight = GlobalPath([[0.0, 0.0], [7.0, 0.0]])
    solutions, _, position = closed_loop(planner, straight, [0.0, 0.0], 60)
    assert position[0] > 1.5  # it made progress before the post stopped it
    buffer = planner.config.safety_buffer
    for solution in solutions:
        assert planner.barrier_values(solution.plan.positions).min() >= -1e-6
        clearance = scenario.obstacle_clearances(solution.plan.positions)
        assert clearance.min() >= buffer - 1e-6


def test_convex_plan_kinematics_match_the_exact_rollout_of_its_commands():
    """The QP's linearised kinematics stay within 5 cm of the exact rollout over 2 s."""
    scenario = load_scenario()
    planner = MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig())
    path = plan_global_path(scenario, [3.0, 0.3])
    solutions, _, _ = closed_loop(planner, path, [3.0, 0.3], 30)
    worst = 0.0
    for solution in solutions[5:]:
        plan = solution.plan
        _, positions = planner.prediction.rollout(plan.states[0], plan.positions[0], plan.inputs)
        worst = max(worst, np.abs(positions - plan.positions).max())
    assert worst < 0.05


def test_arch_height_limit_holds_in_plans_under_the_arch():
    """Plan steps whose robot disc overlaps the arch footprint keep the settled height below
    the planned limit and the predicted height below the arch's own limit (the margin covers
    the transient)."""
    scenario = load_scenario()
    config = MpcDcbfConfig()
    planner = MpcDcbfPlanner(MODEL, scenario, config)
    path = plan_global_path(scenario, [2.0, 0.3])
    solutions, _, position = closed_loop(planner, path, [2.0, 0.3], 45)
    arch = scenario.arches[0]
    assert position[0] > arch.center[0]  # walked under the arch
    under_steps = 0
    for solution in solutions:
        plan = solution.plan
        under = arch.overlaps(plan.positions[1:], scenario.robot_radius)
        under_steps += under.sum()
        settled = (plan.states[1:] @ planner.prediction.settled_height_row
                   + planner.prediction.settled_height_offset)[under]
        assert np.all(settled <= arch.max_walking_height - config.arch_height_margin + 1e-6)
        assert np.all(plan.outputs[1:, 2][under] <= arch.max_walking_height)
    assert under_steps > 20


def test_infeasible_problem_returns_a_failed_solution_not_an_exception():
    """Heading into a pillar at 3 m/s from its clearance's edge yields success=False."""
    scenario = load_scenario()
    planner = MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig())
    too_fast = planner.prediction.steady_state([3.0, 0.0, 0.98, 0.0])  # vx ~ 3.2 m/s > 1.2
    pillar = scenario.obstacles[1]
    edge = [pillar.center[0] - pillar.radius - scenario.robot_radius
            - planner.config.safety_buffer - 0.01, pillar.center[1]]
    reference = path_reference(plan_global_path(scenario), edge, 0.0, 1.0, 0.1, 20)
    solution = planner.solve(too_fast, edge, reference)
    assert not solution.success
    assert solution.plan is None
    assert "Infeasible" in solution.status


def test_invalid_config_names_the_problem():
    """An unknown solver lists the valid ones; a bad alpha names its range."""
    scenario = load_scenario()
    with pytest.raises(MpcConfigError, match=r"Valid solvers are: \['clarabel', 'osqp'"):
        MpcDcbfPlanner(MODEL, scenario, MpcDcbfConfig(solver="gurobi_magic"))
    with pytest.raises(MpcConfigError, match=r"dcbf_alpha must be in \[0, 1\]"):
        MpcDcbfConfig(dcbf_alpha=1.5).validate()


def test_arch_below_the_walkers_height_range_is_refused():
    """An arch whose limit minus margin the walker cannot crouch to is a MpcConfigError."""
    from drake_cassie.navigation.scenario import load_scenario_from_string
    from drake_cassie.paths import SCENARIOS_DIR
    text = (SCENARIOS_DIR / "paper_arch.yaml").read_text()
    low = load_scenario_from_string(text.replace("max_walking_height: 0.86",
                                                 "max_walking_height: 0.80"))
    with pytest.raises(MpcConfigError, match="arch 'arch': planned height limit 0.770 m.*"
                                             "no plan can pass under it"):
        MpcDcbfPlanner(MODEL, low, MpcDcbfConfig())
