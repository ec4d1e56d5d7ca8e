"""Command low-pass filter and the Kalman filter on the surrogate."""

import dataclasses
import math

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.estimators import DiscreteTimeSteadyStateKalmanFilter
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize, LogVectorOutput, Sine

from drake_cassie.navigation.command_filter import (PAPER_COMMAND_CUTOFF_FREQUENCY_HZ,
                                                    AddCommandFilter, MakeCommandFilter,
                                                    low_pass_time_constant)
from drake_cassie.navigation.mpc_dcbf import PredictionModel
from drake_cassie.navigation.state_estimator import (KalmanFilterConfig,
                                                     MakeSurrogateKalmanFilter,
                                                     kalman_noise_covariances,
                                                     steady_state_kalman_gain, steady_state_of)
from drake_cassie.surrogate.walker import AddSurrogateWalker
from drake_cassie.sysid.model import load_paper_cnn_model


def _magnitude(A, B, C, D, frequency_hz):
    s = 2j * math.pi * frequency_hz
    return abs((C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D)[0, 0])


def test_command_filter_corner_is_at_the_paper_half_hertz():
    """The Drake filter's |H(j 2 pi f_c)| = 1/sqrt(2) at f_c = 0.5 Hz (linearised system)."""
    assert PAPER_COMMAND_CUTOFF_FREQUENCY_HZ == 0.5
    command_filter = MakeCommandFilter(PAPER_COMMAND_CUTOFF_FREQUENCY_HZ, size=1)
    context = command_filter.CreateDefaultContext()
    command_filter.get_input_port().FixValue(context, [0.0])
    linear = Linearize(command_filter, context)
    A, B, C, D = linear.A(), linear.B(), linear.C(), linear.D()
    assert _magnitude(A, B, C, D, 0.5) == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-9)
    assert _magnitude(A, B, C, D, 0.05) > 0.99
    assert _magnitude(A, B, C, D, 5.0) < 0.11
    assert low_pass_time_constant(0.5) == pytest.approx(1.0 / math.pi)


def test_command_filter_attenuates_a_corner_frequency_sine_by_3_db():
    """A 0.5 Hz sine through the simulated filter comes out at 1/sqrt(2) amplitude (1 %)."""
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(amplitude=1.0, frequency=2 * math.pi * 0.5, phase=0.0,
                                  size=4))
    command_filter = AddCommandFilter(builder, 0.5, size=4)
    builder.Connect(sine.get_output_port(0), command_filter.get_input_port())
    logger = LogVectorOutput(command_filter.get_output_port(), builder, 0.001)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(12.0)
    log = logger.FindLog(simulator.get_context())
    steady = log.data()[:, log.sample_times() > 6.0]
    amplitude = 0.5 * (steady.max(axis=1) - steady.min(axis=1))
    np.testing.assert_allclose(amplitude, 1.0 / math.sqrt(2.0), rtol=0.01)


def test_kalman_gain_matches_drakes_steady_state_kalman_filter():
    """The measurement-update gain M gives Drake's predictor gain L = Ad M to 1e-9."""
    model, config = load_paper_cnn_model(), KalmanFilterConfig()
    Ad, _, Cd, M, _ = steady_state_kalman_gain(model, config)
    W, V = kalman_noise_covariances(model, config)
    L = DiscreteTimeSteadyStateKalmanFilter(Ad, Cd, W, V)
    np.testing.assert_allclose(Ad @ M, L, rtol=0.0, atol=1e-9 * np.max(np.abs(L)))


def test_kalman_filter_converges_on_noisy_surrogate_data():
    """From a zero estimate, the Kalman filter tracks the surrogate's true states within 5 %."""
    model = load_paper_cnn_model()
    config = KalmanFilterConfig(period=0.01, measurement_noise_std=[0.02, 0.02, 0.005, 0.02])
    builder = DiagramBuilder()
    walker = AddSurrogateWalker(builder, model, measurement_noise_std=config.measurement_noise_std,
                                measurement_period=config.period,
                                generator=np.random.default_rng(7))
    estimator = builder.AddSystem(MakeSurrogateKalmanFilter(model, config))
    offset = builder.AddSystem(ConstantVectorSource([0.6, 0.2, 0.9, 0.3]))
    builder.Connect(offset.get_output_port(), walker.GetInputPort("command"))
    builder.Connect(offset.get_output_port(), estimator.GetInputPort("observed_system_input"))
    builder.Connect(walker.GetOutputPort("measured_outputs"),
                    estimator.GetInputPort("observed_system_output"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    walker.SetInitialConditions(walker.GetMyMutableContextFromRoot(context), [0, 0, 0],
                                [0.0, 0.0, 0.98, 0.0])
    linear = walker.GetSubsystemByName("identified_model")

    C = model.to_state_space()[2]

    def true_and_estimate():
        true_state = linear.GetMyContextFromRoot(context).get_continuous_state_vector() \
            .CopyToVector()
        estimate = estimator.GetOutputPort("estimated_state").Eval(
            estimator.GetMyContextFromRoot(context))
        return true_state, estimate

    simulator.Initialize()
    true_state, estimate = true_and_estimate()
    assert np.linalg.norm(estimate - true_state) == pytest.approx(np.linalg.norm(true_state))
    output_errors, relative_errors = [], []
    for t in np.arange(0.01, 10.0, 0.01):
        simulator.AdvanceTo(t)
        true_state, estimate = true_and_estimate()
        output_errors.append(C @ (estimate - true_state))
        relative_errors.append(np.linalg.norm(estimate - true_state) / np.linalg.norm(true_state))
    output_errors = np.array(output_errors)
    # Outputs: after 2 s the estimate is closer to the truth than the sensors are.
    rms = np.sqrt(np.mean(output_errors[200:] ** 2, axis=0))
    assert np.all(rms < np.asarray(config.measurement_noise_std)), rms
    assert np.all(rms[[0, 1, 3]] < 0.3 * np.asarray(config.measurement_noise_std)[[0, 1, 3]]), rms
    # States (including the z channel's slow, nearly cancelled mode): within 5 % by 8 s.
    assert max(relative_errors[800:]) < 0.05, max(relative_errors[800:])
    # Reached the new steady state: estimate ~ steady state of the constant command.
    estimate = estimator.GetOutputPort("estimated_state").Eval(
        estimator.GetMyContextFromRoot(context))
    expected = steady_state_of(model, [0.6, 0.2, 0.9, 0.3])
    assert np.linalg.norm(estimate - expected) < 0.05 * np.linalg.norm(expected)


def _with_output_offsets(model, offsets):
    """``model`` with provenance["output_offset"] set per channel (y = G(s) u + c)."""
    channels = [dataclasses.replace(c, provenance={**c.provenance, "output_offset": o})
                for c, o in zip(model.channels, offsets)]
    return dataclasses.replace(model, channels=channels)


def test_output_offsets_reach_the_walker_the_filter_and_the_planner():
    """With offsets c, the surrogate walks at G(0) u + c; the Kalman filter fed those
    outputs stays at the steady state of u (no transient read into c); the planner's
    prediction outputs G(0) u + c at rest and keeps c through a rollout (1e-9)."""
    offsets = np.array([0.01, -0.02, 0.07, 0.005])
    model = _with_output_offsets(load_paper_cnn_model(), offsets)
    np.testing.assert_array_equal(model.output_offsets, offsets)
    command = np.array([0.4, 0.1, 0.85, 0.2])
    expected_outputs = np.diag(model.dc_gain) * command + offsets

    builder = DiagramBuilder()
    walker = AddSurrogateWalker(builder, model)
    estimator = builder.AddSystem(MakeSurrogateKalmanFilter(model, KalmanFilterConfig()))
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), walker.GetInputPort("command"))
    builder.Connect(source.get_output_port(), estimator.GetInputPort("observed_system_input"))
    builder.Connect(walker.GetOutputPort("measured_outputs"),
                    estimator.GetInputPort("observed_system_output"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    walker.SetInitialConditions(walker.GetMyMutableContextFromRoot(context), [0, 0, 0], command)
    steady = steady_state_of(model, command)
    estimator.SetEstimate(estimator.GetMyMutableContextFromRoot(context), steady, command)
    simulator.AdvanceTo(2.0)
    outputs = walker.GetOutputPort("measured_outputs").Eval(walker.GetMyContextFromRoot(context))
    np.testing.assert_allclose(outputs, expected_outputs, atol=1e-9)
    estimate = estimator.GetOutputPort("estimated_state").Eval(
        estimator.GetMyContextFromRoot(context))
    np.testing.assert_allclose(estimate, steady, atol=1e-9)

    prediction = PredictionModel(model, 0.1, PAPER_COMMAND_CUTOFF_FREQUENCY_HZ)
    s0 = prediction.steady_state(command)
    np.testing.assert_allclose(prediction.outputs(s0), expected_outputs, atol=1e-9)
    states, positions = prediction.rollout(s0, [0.0, 0.0], np.tile(command, (20, 1)))
    np.testing.assert_allclose(prediction.outputs(states), np.tile(expected_outputs, (21, 1)),
                               atol=1e-9)
    # The yaw integrates the offset yaw rate too: 2 s at expected_outputs[3] rad/s.
    assert states[-1, prediction.yaw_index] == pytest.approx(2.0 * expected_outputs[3], abs=1e-9)
