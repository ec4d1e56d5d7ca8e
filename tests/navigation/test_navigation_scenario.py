"""Scenario loading and validation, and the global planner."""

import numpy as np
import pytest

from drake_cassie.navigation.global_planner import (GlobalPlannerConfig, NoPathError,
                                                    plan_global_path)
from drake_cassie.navigation.scenario import (ScenarioError, check_start_position,
                                              load_scenario, load_scenario_from_string)

VALID = """
name: tiny
robot_radius: 0.3
workspace: {lower: [-1.0, -2.0], upper: [6.0, 2.0]}
start: {position: [0.0, 0.0], yaw: 0.0}
goal: {position: [5.0, 0.0], tolerance: 0.2}
obstacles:
  - {name: post, center: [2.5, 0.2], radius: 0.4}
arches:
  - {name: gate, center: [4.0, 0.0], length: 0.5, width: 1.0, yaw: 0.0, max_walking_height: 0.8}
"""


def test_paper_scenario_has_two_obstacles_with_the_arch_between_them():
    """The shipped paper scenario: two pillars, an arch in the gap, goal beyond."""
    scenario = load_scenario()
    assert len(scenario.obstacles) == 2
    assert len(scenario.arches) == 1
    arch = scenario.arches[0]
    centers = scenario.obstacle_centers
    # The arch centre lies on the segment joining the pillar centres.
    direction = centers[1] - centers[0]
    t = np.dot(np.array(arch.center) - centers[0], direction) / (direction @ direction)
    assert 0.0 < t < 1.0
    assert np.linalg.norm(centers[0] + t * direction - arch.center) < 1e-9
    assert arch.max_walking_height < scenario.nominal_walking_height
    assert np.linalg.norm(np.array(scenario.goal.position) - scenario.start.position) > 5.0


def test_valid_string_loads():
    """A well-formed scenario string loads into typed fields."""
    scenario = load_scenario_from_string(VALID)
    assert scenario.obstacles[0].radius == pytest.approx(0.4)
    assert scenario.arches[0].name == "gate"


@pytest.mark.parametrize("edit, message", [
    (("robot_radius: 0.3", "robot_radius: 0.3\nbogus_key: 1"), "bogus_key"),
    (("radius: 0.4", "radius: -0.4"), "radius must be > 0"),
    (("position: [5.0, 0.0]", "position: [2.5, 0.2]"), "goal [2.5, 0.2] is inside obstacle 'post'"),
    (("position: [0.0, 0.0]", "position: [2.4, 0.0]"), "in collision with obstacle 'post'"),
    (("max_walking_height: 0.8", "max_walking_height: 0.0"), "max_walking_height must be > 0"),
    (("position: [5.0, 0.0]", "position: [9.0, 0.0]"), "outside the workspace"),
    (("name: gate", "name: post"), "duplicated: ['post']"),
    (("center: [2.5, 0.2]", "center: [2.5]"), "two finite numbers"),
], ids=["unknown-key", "negative-radius", "goal-in-obstacle", "start-in-collision",
        "zero-arch-height", "goal-outside-workspace", "duplicate-name", "bad-center"])
def test_malformed_scenarios_raise_clear_errors(edit, message):
    """Each malformed scenario raises ScenarioError naming the problem."""
    old, new = edit
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")
                       .replace("(", r"\(").replace(")", r"\)")):
        load_scenario_from_string(VALID.replace(old, new, 1))


def test_scenario_without_a_goal_is_an_error():
    """No goal (or a goal without a position) is a ScenarioError, not a goal at [0, 0]."""
    no_goal = VALID.replace("goal: {position: [5.0, 0.0], tolerance: 0.2}\n", "")
    with pytest.raises(ScenarioError, match="has no goal"):
        load_scenario_from_string(no_goal)
    with pytest.raises(ScenarioError, match="goal.position is missing"):
        load_scenario_from_string(VALID.replace("goal: {position: [5.0, 0.0], tolerance: 0.2}",
                                                "goal: {tolerance: 0.2}"))


def test_paper_arch_limit_is_inside_the_walkers_height_range():
    """The arch's limit minus the planner's margin is in [0.80, 1.00] m, 0.1 m below nominal."""
    from drake_cassie import names
    from drake_cassie.navigation.mpc_dcbf import MpcDcbfConfig
    scenario = load_scenario()
    planned = scenario.arches[0].max_walking_height - MpcDcbfConfig().arch_height_margin
    low, high = names.WALKING_COMMAND_BOX[2]
    assert low < planned <= high
    assert planned <= scenario.nominal_walking_height - 0.1


def test_missing_file_is_a_scenario_error(tmp_path):
    """A missing scenario file raises ScenarioError with its path."""
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "nope.yaml")


def test_randomised_start_in_collision_is_rejected():
    """check_start_position rejects a start overlapping an obstacle."""
    scenario = load_scenario()
    inside = np.array(scenario.obstacles[0].center) + [0.0, -0.5]
    with pytest.raises(ScenarioError, match="in collision"):
        check_start_position(scenario, inside)


def test_global_path_is_collision_free_and_connects_start_to_goal():
    """The A* path starts at the start, ends at the goal, and clears every inflated obstacle."""
    scenario = load_scenario()
    config = GlobalPlannerConfig(resolution=0.05, clearance=0.25)
    path = plan_global_path(scenario, [0.2, -0.4], config)
    assert np.allclose(path.waypoints[0], [0.2, -0.4])
    assert np.allclose(path.waypoints[-1], scenario.goal.position)
    samples = path.point_at(np.linspace(0.0, path.length, 2000))
    clearance = scenario.obstacle_clearances(samples)
    assert clearance.min() > config.clearance - 1e-6
    # It goes through the gap under the arch, the shorter way round.
    arch = scenario.arches[0]
    assert np.any(arch.overlaps(samples, scenario.robot_radius))


def test_unreachable_goal_raises_no_path():
    """A goal walled off by obstacles raises NoPathError."""
    ring = "\n".join(
        f"  - {{name: o{i}, center: [{5.0 + 1.2 * np.cos(a):.3f}, {1.2 * np.sin(a):.3f}], "
        f"radius: 0.5}}" for i, a in enumerate(np.linspace(0, 2 * np.pi, 12, endpoint=False)))
    text = VALID.split("obstacles:")[0] + "obstacles:\n" + ring + "\n"
    text = text.replace("upper: [6.0, 2.0]", "upper: [8.0, 3.0]").replace(
        "lower: [-1.0, -2.0]", "lower: [-1.0, -3.0]")
    scenario = load_scenario_from_string(text)
    with pytest.raises(NoPathError):
        plan_global_path(scenario, config=GlobalPlannerConfig(clearance=0.0))
