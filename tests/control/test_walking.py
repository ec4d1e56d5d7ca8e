"""The model-based walking controller: walks, turns, crouches, clips, rejects NaN."""

import logging

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.control.walking import WalkingController, walking_cassie_config
from drake_cassie.experiments.walking_runs import run_walking
from drake_cassie.robot.cassie_plant import AddCassie


def constant(command, duration):
    return np.array([0.0, duration]), np.array([command, command])


@pytest.fixture(scope="module")
def controller():
    builder = DiagramBuilder()
    cassie = AddCassie(builder, walking_cassie_config())
    return WalkingController(cassie.plant)


@pytest.mark.slow
def test_short_walk_forward_stays_upright():
    """Commanded 0.5 m/s for 4 s: no fall, the pelvis moves forward more than 0.8 m."""
    run = run_walking("expert", *constant([0.5, 0.0, 0.95, 0.0], 4.0))
    assert run.fell_at is None, run.fall_reason
    assert run.pose_world[-1, 0] - run.pose_world[0, 0] > 0.8
    assert abs(run.pose_world[-1, 1]) < 0.3


@pytest.mark.slow
def test_turning_changes_heading_with_the_commanded_sign():
    """Yaw-rate command +0.4 rad/s for 4 s turns the pelvis left by more than 0.7 rad."""
    run = run_walking("expert", *constant([0.0, 0.0, 0.95, 0.4], 4.0))
    assert run.fell_at is None, run.fall_reason
    heading = np.unwrap(run.pose_world[:, 2])
    assert heading[-1] - heading[0] > 0.7


@pytest.mark.slow
def test_turning_while_walking_keeps_the_velocity_along_the_heading():
    """0.6 m/s turning left at 0.5 rad/s: turn_velocity_lead turns the walked velocity toward
    the inside of the turn (measured +0.074 m/s for the 0.107 m/s it asks; without it the gait,
    turning at the commanded rate with the yaw-rate integral, drifts -0.096 m/s) and keeps the
    drift off the heading under 0.04 m/s (measured -0.022)."""
    vy = {}
    for name, spec in (("no lead", 'expert:{"turn_velocity_lead": 0.0}'), ("default", "expert")):
        run = run_walking(spec, *constant([0.6, 0.0, 0.95, 0.5], 8.0))
        assert run.fell_at is None, run.fall_reason
        vy[name] = run.measured_outputs[run.time > 3.0, 1].mean()
    assert vy["default"] - vy["no lead"] > 0.03
    assert abs(vy["default"]) < 0.04


@pytest.mark.slow
def test_yaw_rate_integral_makes_a_turn_in_place_reach_the_commanded_rate():
    """Turning in place at 0.6 rad/s for 6 s: with the yaw-rate integral (default) the pelvis
    turns within 0.05 rad/s of the command over the last 3 s; without it the stance hip's lag
    leaves it more than 0.1 rad/s short (measured 0.44 rad/s)."""
    rate = {}
    for name, spec in (("off", 'expert:{"yaw_rate_integral_gain": 0.0}'), ("default", "expert")):
        run = run_walking(spec, *constant([0.0, 0.0, 0.95, 0.6], 6.0))
        assert run.fell_at is None, run.fall_reason
        rate[name] = run.measured_outputs[run.time > 3.0, 3].mean()
    assert abs(rate["default"] - 0.6) < 0.05, rate
    assert rate["off"] < 0.5, rate


@pytest.mark.slow
def test_lower_height_command_lowers_the_pelvis():
    """Height command 0.82 m: after 3 s the pelvis is within 2 cm of it, walking in place."""
    run = run_walking("expert", *constant([0.0, 0.0, 0.82, 0.0], 3.0))
    assert run.fell_at is None, run.fall_reason
    settled = run.time > 2.0
    assert abs(run.measured_outputs[settled, 2].mean() - 0.82) < 0.02


@pytest.mark.slow
def test_fall_detection_fires_on_a_large_push():
    """A 600 N sideways shove at the pelvis makes Cassie fall and the run stops early."""
    run = run_walking("expert", *constant([0.0, 0.0, 0.95, 0.0], 4.0),
                      push=([0.0, 600.0, 0.0], 1.0, 0.3))
    assert run.fell_at is not None and run.fell_at < 4.0
    assert run.fall_reason
    assert run.time[-1] <= run.fell_at + 0.011


def test_out_of_range_command_is_clipped_with_a_warning(controller, caplog):
    """vx = 2 m/s is clipped to the box's 1.0 m/s and a warning names the channel."""
    with caplog.at_level(logging.WARNING):
        clipped = controller.clip_command([2.0, 0.0, 0.9, 0.0])
    assert clipped[0] == pytest.approx(1.0)
    assert "vx_desired" in caplog.text


def test_nan_command_is_rejected(controller):
    """A NaN in the command raises a ValueError that says so."""
    with pytest.raises(ValueError, match="finite"):
        controller.clip_command([0.0, np.nan, 0.9, 0.0])


def test_tracked_command_is_the_shared_slew_limited_command():
    """The expert tracks exactly what command_shaping computes offline (what policies observe)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_cassie.control.command_shaping import WALKING_SLEW_LIMITS, slew_limited_commands
    from drake_cassie.diagrams import AddActuatedCassie
    from drake_cassie.robot.fixed_point import SolveStandingFixedPoint

    builder = DiagramBuilder()
    actuated = AddActuatedCassie(builder, walking_cassie_config(), WalkingController)
    command = [0.8, -0.2, 0.85, 0.5]  # a step from rest: every channel ramps
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), actuated.actor.GetInputPort("command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant = actuated.cassie.plant
    plant_context = plant.GetMyContextFromRoot(root)
    plant.SetPositions(plant_context, SolveStandingFixedPoint(plant, 0.95).positions)
    height = plant.GetPositions(plant_context)[6]
    expert = actuated.actor
    period = expert._config.policy_period
    assert list(expert._config.command_slew_limits) == list(WALKING_SLEW_LIMITS)
    tracked = []
    for k in range(8):
        simulator.AdvanceTo(k * period + 1e-6)
        tracked.append(expert.tracked_command(expert.GetMyContextFromRoot(root)))
    offline = slew_limited_commands(np.tile(command, (8, 1)), np.zeros(8, int),
                                    np.full(8, height), WALKING_SLEW_LIMITS, period)
    tracked = np.array(tracked)
    np.testing.assert_allclose(tracked[:, [0, 1, 3]], offline[:, [0, 1, 3]], rtol=0, atol=1e-12)
    # z starts from the height the first tick saw (the plant settles by ~1 um at t = 0).
    np.testing.assert_allclose(tracked[:, 2], offline[:, 2], rtol=0, atol=1e-5)
    assert 0.0 < tracked[-1, 0] < command[0]  # still ramping after 8 ticks


def _speed_integral_while_ramping(config):
    """Speed integral (m/s) and tracked vx at each tick of 1.2 s from rest toward 0.9 m/s."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_cassie.diagrams import AddActuatedCassie
    from drake_cassie.robot.fixed_point import SolveStandingFixedPoint

    builder = DiagramBuilder()
    actuated = AddActuatedCassie(builder, walking_cassie_config(),
                                 lambda plant: WalkingController(plant, config))
    source = builder.AddSystem(ConstantVectorSource([0.9, 0.0, 0.95, 0.0]))
    builder.Connect(source.get_output_port(), actuated.actor.GetInputPort("command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant = actuated.cassie.plant
    plant.SetPositions(plant.GetMyContextFromRoot(root),
                       SolveStandingFixedPoint(plant, 0.95).positions)
    expert = actuated.actor
    rows = []
    for k in range(40):
        simulator.AdvanceTo(k * config.policy_period + 1e-6)
        context = expert.GetMyContextFromRoot(root)
        rows.append((expert.swing_plan(context)["speed_integral"],
                     expert.tracked_command(context)[0]))
    return np.array(rows)


def test_speed_integral_can_wait_for_the_ramp_to_end():
    """speed_integral_during_slew=False: the integral stays 0 while the tracked vx ramps (1 m/s^2,
    0.9 s) and starts once it has reached the command; the default integrates throughout."""
    from drake_cassie.control.walking import WalkingControllerConfig

    paused = _speed_integral_while_ramping(WalkingControllerConfig(speed_integral_during_slew=False))
    ramping = paused[:, 1] < 0.9 - 1e-9
    assert ramping[:20].all() and not ramping[-5:].any()
    assert np.all(paused[ramping, 0] == 0.0)
    assert abs(paused[-1, 0]) > 1e-3
    default = _speed_integral_while_ramping(WalkingControllerConfig())
    assert np.abs(default[ramping, 0]).max() > 1e-2


def test_speed_feedforward_interpolates_its_table_and_clamps_at_the_edges():
    """Bilinear in (z_d, vx_d) over the grid, held at the grid's edges; no table: 0."""
    from drake_cassie.control.walking import WalkingControllerConfig

    plant = AddCassie(DiagramBuilder(), walking_cassie_config()).plant
    config = WalkingControllerConfig(speed_feedforward_vx=[0.0, 1.0],
                                     speed_feedforward_z=[0.8, 1.0],
                                     speed_feedforward=[[0.0, 0.4], [0.2, 1.0]])
    expert = WalkingController(plant, config)
    assert expert.speed_feedforward(0.5, 0.8) == pytest.approx(0.2)
    assert expert.speed_feedforward(0.5, 0.9) == pytest.approx(0.4)  # corners 0, 0.4, 0.2, 1.0
    assert expert.speed_feedforward(2.0, 1.2) == pytest.approx(1.0)
    assert expert.speed_feedforward(-1.0, 0.8) == pytest.approx(0.0)
    assert WalkingController(plant, WalkingControllerConfig(speed_feedforward=[])
                             ).speed_feedforward(0.5, 0.9) == 0.0
    with pytest.raises(ValueError, match="2 heights x 2 speeds"):
        WalkingController(plant, WalkingControllerConfig(
            speed_feedforward_vx=[0.0, 1.0], speed_feedforward_z=[0.8, 1.0],
            speed_feedforward=[[0.0, 0.4, 0.5], [0.2, 1.0, 1.0]]))
