"""The surrogate walker contract, the navigation diagram, and one scenario run."""

import math

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from drake_cassie.navigation.diagram import (NavigationConfig, MakeNavigationDiagram,
                                             SetNavigationInitialConditions)
from drake_cassie.navigation.scenario import ScenarioError, load_scenario
from drake_cassie.navigation.simulation import simulate_navigation
from drake_cassie.surrogate.walker import MakeSurrogateWalker
from drake_cassie.sysid.model import load_paper_cnn_model

MODEL = load_paper_cnn_model()
NOMINAL = [0.0, 0.0, 0.98, 0.0]


def test_surrogate_walker_exports_the_walker_contract():
    """The surrogate has command (4) in, measured_outputs (4) and pose_world (3) out."""
    walker = MakeSurrogateWalker(MODEL)
    assert walker.GetInputPort("command").size() == 4
    assert walker.GetOutputPort("measured_outputs").size() == 4
    assert walker.GetOutputPort("pose_world").size() == 3


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, -2.0], ids=["yaw0", "yaw90", "yaw-2"])
def test_surrogate_kinematics_rotate_heading_velocity_into_world(yaw):
    """Steady [vx, vy] moves the pose by R(yaw) [vx, vy] t (yaw rate zero)."""
    builder = DiagramBuilder()
    walker = builder.AddSystem(MakeSurrogateWalker(MODEL))
    command = np.array([0.5, 0.3, 0.98, 0.0])
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), walker.GetInputPort("command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    walker.SetInitialConditions(walker.GetMyMutableContextFromRoot(context), [1.0, 2.0, yaw],
                                command)
    simulator.AdvanceTo(2.0)
    pose = walker.GetOutputPort("pose_world").Eval(walker.GetMyContextFromRoot(context))
    velocity = np.diag(MODEL.dc_gain)[:2] * command[:2]
    rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    np.testing.assert_allclose(pose[:2], np.array([1.0, 2.0]) + 2.0 * rotation @ velocity,
                               atol=1e-5)
    assert pose[2] == pytest.approx(yaw, abs=1e-9)


def test_navigation_diagram_ports_and_smoke_simulation():
    """The diagram exports its named signals and simulates 1 s without NaN."""
    scenario = load_scenario()
    diagram = MakeNavigationDiagram(scenario, MODEL, NavigationConfig(),
                                    generator=np.random.default_rng(0))
    for name in ("pose_world", "measured_outputs", "command", "filtered_command",
                 "estimated_state", "true_outputs"):
        assert diagram.HasOutputPort(name)
    for name in ("walker", "local_planner", "command_filter", "state_estimator"):
        assert diagram.HasSubsystemNamed(name)
    assert "local_planner" in diagram.GetGraphvizString(max_depth=1)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    SetNavigationInitialConditions(diagram, context, MODEL, [0.0, 0.0, 0.0], NOMINAL)
    simulator.AdvanceTo(1.0)
    for name in ("pose_world", "measured_outputs", "command", "estimated_state"):
        assert np.all(np.isfinite(diagram.GetOutputPort(name).Eval(context)))
    assert diagram.GetOutputPort("pose_world").Eval(context)[0] > 0.05  # walking forward


def test_walker_without_the_contract_ports_is_rejected():
    """A walker factory whose system lacks pose_world raises a TypeError naming the port."""
    def factory(builder):
        return builder.AddNamedSystem("walker", PassThrough(4))

    with pytest.raises(TypeError, match="no input port 'command'"):
        MakeNavigationDiagram(load_scenario(), MODEL, walker_factory=factory)


def test_start_in_collision_fails_before_simulating():
    """A start pose overlapping a pillar raises ScenarioError when building the run."""
    scenario = load_scenario()
    inside = [scenario.obstacles[1].center[0], scenario.obstacles[1].center[1] + 0.9, 0.0]
    with pytest.raises(ScenarioError, match="in collision with obstacle 'right_pillar'"):
        simulate_navigation(scenario, MODEL, start_pose=inside,
                            generator=np.random.default_rng(0))


@pytest.mark.slow
def test_paper_scenario_run_reaches_goal_without_collision():
    """One noisy run of the paper scenario reaches the goal, clear of pillars and arch."""
    scenario = load_scenario()
    run = simulate_navigation(scenario, MODEL, NavigationConfig(), start_pose=[0.2, -0.3, 0.2],
                              generator=np.random.default_rng(3), max_time=30.0)
    assert run.reached_goal, run.fallback_reasons
    assert run.completion_time < 20.0
    assert run.min_obstacle_clearance > 0.0
    assert run.min_arch_clearance is not None and run.min_arch_clearance > 0.0
    assert run.time_under_arch > 0.5
    assert np.all(np.isfinite(run.logs["pose_world"]))
