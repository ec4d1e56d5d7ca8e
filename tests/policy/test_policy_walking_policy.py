"""WalkingPolicy as a Drake actor: ports, periodic update, history in state, reproducibility."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.diagrams import MakeCassieWalker
from drake_cassie.policy.checkpoint import (CheckpointError, make_policy, save_policy,
                                            spec_for_plant)
from drake_cassie.policy.networks import NetworkConfig
from drake_cassie.policy.observation import PAIR_SIZE, STATE_SIZE
from drake_cassie.policy.walking_policy import WalkingPolicy, policy_actor
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, JointPdGains

TINY = dict(hidden_sizes=[16, 16], encoder_channels=[4, 4])
COMMAND = [0.2, 0.0, 0.9, 0.1]


@pytest.fixture(scope="module")
def plant():
    return AddCassie(DiagramBuilder()).plant


def _model(plant, architecture="mlp", **spec_kwargs):
    spec = spec_for_plant(plant, architecture,
                          network=NetworkConfig(architecture=architecture, **TINY), **spec_kwargs)
    return make_policy(spec, seed=3)


def _simulate(model, duration, on_tick=None):
    walker = MakeCassieWalker(None, policy_actor(model))
    simulator = Simulator(walker.diagram)
    root = simulator.get_mutable_context()
    walker.diagram.GetInputPort("command").FixValue(root, COMMAND)
    policy_context = walker.actor.GetMyContextFromRoot(root)
    outputs = []
    for t in np.arange(0.0, duration + 1e-9, model.spec.policy_period):
        simulator.AdvanceTo(t + 1e-4)  # just past tick t
        outputs.append(walker.actor.get_output_port().Eval(policy_context).copy())
        if on_tick is not None:
            on_tick(walker.actor, policy_context)
    return walker, simulator, np.array(outputs)


@pytest.mark.parametrize("architecture", ["mlp", "cnn"])
def test_random_policy_runs_in_a_walker_diagram(plant, architecture):
    """A tiny random-weight policy drives Cassie 0.3 s: right port sizes, one update per tick."""
    walker, simulator, outputs = _simulate(_model(plant, architecture), 0.3)
    policy = walker.actor
    assert policy.GetInputPort("command").size() == 4
    assert policy.GetInputPort("cassie_state").size() == 49
    assert policy.GetOutputPort("motor_position_targets").size() == 10
    assert policy.ticks(policy.GetMyContextFromRoot(simulator.get_context())) == 11
    assert np.all(np.isfinite(outputs)) and outputs.shape == (11, 10)
    assert not np.allclose(outputs[0], outputs[-1])  # the network acts, not a constant


def test_history_in_state_shifts_one_pair_per_tick(plant):
    """After each tick, history row 0 is [s_k, a_k] (a_k: the output), the rest moved down one."""
    buffers = []
    _, _, outputs = _simulate(_model(plant), 0.24,
                              on_tick=lambda p, c: buffers.append(p.history(c).copy()))
    assert buffers[0].shape == (4, PAIR_SIZE)
    nominal = _model(plant).spec.nominal_motor_positions
    np.testing.assert_allclose(buffers[0][1:, STATE_SIZE:], np.tile(nominal, (3, 1)))
    for k in range(len(buffers)):
        np.testing.assert_allclose(buffers[k][0, STATE_SIZE:], outputs[k], atol=1e-12)
        if k > 0:
            np.testing.assert_array_equal(buffers[k][1:], buffers[k - 1][:-1])


def test_reinitialised_run_repeats_exactly(plant):
    """Two runs from Initialize on one diagram give identical targets (state holds all memory)."""
    model = _model(plant, "cnn")
    walker, simulator, first = _simulate(model, 0.15)
    simulator.get_mutable_context().SetTimeStateAndParametersFrom(
        walker.diagram.CreateDefaultContext())
    walker.diagram.GetInputPort("command").FixValue(simulator.get_mutable_context(), COMMAND)
    simulator.Initialize()
    context = walker.actor.GetMyContextFromRoot(simulator.get_context())
    second = []
    for t in np.arange(0.0, 0.15 + 1e-9, model.spec.policy_period):
        simulator.AdvanceTo(t + 1e-4)
        second.append(walker.actor.get_output_port().Eval(context).copy())
    np.testing.assert_array_equal(np.array(second), first)


def test_plant_with_other_pd_gains_is_rejected(plant):
    """A policy trained with one set of PD gains refuses a plant with others, naming the joint."""
    builder = DiagramBuilder()
    other = AddCassie(builder, CassieConfig(pd_gains={"left_knee": JointPdGains(480.0, 19.2)}))
    with pytest.raises(CheckpointError, match="PD gains on 'left_knee' differ"):
        WalkingPolicy(other.plant, _model(plant))
    WalkingPolicy(other.plant, _model(plant), check_plant_gains=False)


def test_policy_period_must_be_whole_plant_steps(plant):
    """A policy period that is not a whole number of plant time steps is an error."""
    with pytest.raises(CheckpointError, match="not a whole number of plant time steps"):
        WalkingPolicy(plant, _model(plant, policy_period=0.03025))


def test_non_finite_command_is_rejected(plant, tmp_path):
    """A NaN command stops the simulation with an error that says the command is not finite."""
    sidecar = save_policy(_model(plant), tmp_path / "tiny")
    walker = MakeCassieWalker(None, policy_actor(sidecar))
    simulator = Simulator(walker.diagram)
    walker.diagram.GetInputPort("command").FixValue(simulator.get_mutable_context(),
                                                    [np.nan, 0.0, 0.9, 0.0])
    with pytest.raises(Exception, match="command is not finite"):
        simulator.AdvanceTo(0.05)


@pytest.mark.slow
def test_shipped_default_policy_walks_forward():
    """The main job's default walker (the shipped MLP) walks 0.4 m/s for 4 s: upright, > 0.8 m on."""
    from drake_cassie.cli import DEFAULT_ACTOR
    from drake_cassie.experiments.walking_runs import run_walking
    from drake_cassie.paths import POLICIES_DIR
    assert DEFAULT_ACTOR == f"policy:{POLICIES_DIR / 'mlp_walking'}"
    command = [0.4, 0.0, 0.92, 0.0]
    run = run_walking(DEFAULT_ACTOR, [0.0, 4.0], [command, command])
    assert run.fell_at is None, run.fall_reason
    assert run.pose_world[-1, 0] - run.pose_world[0, 0] > 0.8


def test_policy_with_slew_limits_observes_the_shaped_command(plant):
    """With command_slew_limits the policy's command ramps as the expert's does, from rest."""
    from drake_cassie.control.command_shaping import WALKING_SLEW_LIMITS, slew_limited_commands

    model = _model(plant, command_slew_limits=WALKING_SLEW_LIMITS)
    observed = []
    walker, simulator, _ = _simulate(
        model, 0.3, lambda policy, context: observed.append(policy.observed_command(context)))
    observed = np.array(observed)
    period = model.spec.policy_period
    offline = slew_limited_commands(np.tile(COMMAND, (len(observed), 1)),
                                    np.zeros(len(observed), int), np.zeros(len(observed)),
                                    WALKING_SLEW_LIMITS, period)
    for i in (0, 1, 3):  # vx, vy, yaw rate ramp from 0 at their limits
        np.testing.assert_allclose(observed[:, i], offline[:, i], rtol=0, atol=1e-12)
    assert observed[0, 0] < COMMAND[0]  # the first tick moved 0.03 m/s toward 0.2 m/s
    # z starts at the first tick's pelvis height and moves toward z_d at most 0.3 m/s.
    step = np.diff(np.r_[observed[:, 2], COMMAND[2]])
    assert np.all(np.abs(step[:-1]) <= WALKING_SLEW_LIMITS[2] * period + 1e-12)
    assert np.all(step * (COMMAND[2] - observed[0, 2]) >= 0)
    raw_walker, raw_simulator, _ = _simulate(_model(plant), 0.06)
    assert raw_walker.actor.observed_command(
        raw_walker.actor.GetMyContextFromRoot(raw_simulator.get_context())) is None


def test_commands_outside_the_training_box_are_clipped_with_one_warning_per_channel(
        plant, caplog):
    """vx 2.0 m/s and z 0.65 m are clipped to the walking box, each warned about once."""
    import logging
    from drake_cassie import names
    policy = WalkingPolicy(plant, _model(plant))
    box = np.array(names.WALKING_COMMAND_BOX)
    np.testing.assert_array_equal(policy.command_box, box)
    with caplog.at_level(logging.WARNING, logger="drake_cassie.policy.walking_policy"):
        for _ in range(3):
            clipped = policy.clip_command([2.0, 0.0, 0.65, 0.1])
    np.testing.assert_allclose(clipped, [box[0, 1], 0.0, box[2, 0], 0.1])
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 2, warnings
    assert "vx_desired = 2.000 outside the training box [-0.50, 1.00]" in warnings[0]
    assert "z_desired" in warnings[1]
    np.testing.assert_array_equal(policy.clip_command(COMMAND), COMMAND)  # inside: untouched


def test_the_sidecar_training_box_is_the_policy_box(plant):
    """A checkpoint whose sidecar records training.command_distribution.command_box uses it."""
    model = _model(plant)
    model.spec.training = {"command_distribution": {"command_box": {
        "low": [-0.2, -0.1, 0.85, -0.3], "high": [0.8, 0.1, 1.0, 0.3], "edge_share": 0.1}}}
    policy = WalkingPolicy(plant, model)
    np.testing.assert_allclose(policy.command_box[:, 0], [-0.2, -0.1, 0.85, -0.3])
    np.testing.assert_allclose(policy.clip_command([1.0, 0.0, 0.9, 0.0]), [0.8, 0.0, 0.9, 0.0])
    model.spec.training = {"command_distribution": {"command_box": {"low": [0.0], "high": [1]}}}
    with pytest.raises(CheckpointError, match="command_box should be 4"):
        WalkingPolicy(plant, model)
