"""The surrogate comparison's bookkeeping: validation commands, fit % and 2 s drift, bad input."""

import numpy as np
import pytest

from drake_cassie import cli, excitation_protocol, names, paths
from drake_cassie.experiments import compare
from drake_cassie.sysid.model import IdentifiedMimoModel, IdentifiedTransferFunction

POLICY = f"policy:{paths.POLICIES_DIR / 'mlp_walking'}"
POLICY_MODEL = paths.IDENTIFIED_MODELS_DIR / "mlp_walking.json"
BOX = np.array(names.WALKING_COMMAND_BOX, dtype=float)


def _first_order_model(output_offsets=(0.0, 0.0, 0.0, 0.0)) -> IdentifiedMimoModel:
    """Four channels 2 / (s + 2) (unit DC gain, 0.5 s time constant) with given output offsets."""
    return IdentifiedMimoModel([
        IdentifiedTransferFunction([2.0], [1.0, 2.0], u, y,
                                   provenance={"output_offset": offset})
        for u, y, offset in zip(names.COMMAND_CHANNELS, names.OUTPUT_CHANNELS, output_offsets)])


@pytest.mark.parametrize("channel", range(4), ids=names.OUTPUT_CHANNELS)
def test_validation_commands_are_fresh_and_inside_the_box(channel):
    """Validation draws differ from identification's (even at its seed), excite one channel,
    stay in the command box and chirp below 0.5 Hz."""
    times, values, chirp = compare.validation_commands(channel, 60.0, compare.DEFAULT_SEED, BOX)
    assert np.all(values >= BOX[:, 0]) and np.all(values <= BOX[:, 1])
    others = [c for c in range(4) if c != channel]
    np.testing.assert_array_equal(values[:, others],
                                  np.broadcast_to(excitation_protocol.NOMINAL_COMMAND[others],
                                                  (len(times), 3)))
    assert np.ptp(values[:, channel]) > 0.5 * np.ptp(excitation_protocol.AMPLITUDE_RANGES[channel])
    assert times[-1] == pytest.approx(60.0) and chirp.end_time == pytest.approx(60.0, abs=0.02)
    assert chirp.end_frequency_hz == 0.5 and chirp.start_frequency_hz == 0.0
    # The identification's own seed through the validation stream is still a different signal.
    _, at_identification_seed, _ = compare.validation_commands(channel, 60.0, 0, BOX)
    _, id_values, _ = excitation_protocol.excitation_commands(channel, 55.0, 0)
    count = min(len(id_values), len(at_identification_seed))
    assert not np.allclose(id_values[:count, channel], at_identification_seed[:count, channel])


def test_identification_and_training_seeds_are_refused():
    """The seeds the model file and the policy sidecar record are refused; 100 is not one."""
    used = compare.forbidden_seeds(POLICY_MODEL, POLICY)
    assert 0 in used and compare.DEFAULT_SEED not in used
    with pytest.raises(compare.CompareError, match="--seed 0 was used"):
        compare.check_arguments(POLICY, None, 0, 60.0)


def test_fit_of_a_known_offset():
    """A sinusoid of amplitude a against itself shifted by c: fit = 100 (1 - sqrt(2) c / a),
    unchanged by the 5 Hz low-pass on a 0.2 Hz signal (rtol 1e-3)."""
    timepts = np.arange(0.0, 50.0, 0.005)
    measured = 0.9 + 0.3 * np.sin(2 * np.pi * 0.2 * timepts)
    fits = compare.channel_fits(timepts, measured, measured + 0.03)
    expected = 100.0 * (1.0 - np.sqrt(2.0) * 0.03 / 0.3)
    assert fits["fit_percent"] == pytest.approx(expected, rel=1e-3)
    assert fits["fit_percent_lowpassed"] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("case", ["position", "yaw", "offset"])
def test_drift_of_a_known_offset(case):
    """Cassie 0.1 m/s faster than its outputs say -> 0.2 m after 2 s; turning 0.05 rad/s more
    -> 0.1 rad; a velocity the model's output offset explains -> no drift (atol 1e-9)."""
    dt = 0.005
    timepts = np.arange(0.0, 12.0 + dt / 2, dt)
    command = np.tile([0.5, 0.0, 0.9, 0.0], (timepts.size, 1))
    outputs = command.copy()  # Cassie's measured outputs: the model's steady state
    pose = np.zeros((timepts.size, 3))
    model = _first_order_model()
    if case == "position":
        pose[:, 0] = (0.5 + 0.1) * timepts
        expected_position, expected_yaw = 0.2, 0.0
    elif case == "yaw":
        command[:, 0] = outputs[:, 0] = 0.0
        pose[:, 2] = 0.05 * timepts
        expected_position, expected_yaw = 0.0, 0.1
    else:
        model = _first_order_model([0.1, 0.0, 0.0, 0.0])
        outputs[:, 0] += 0.1
        pose[:, 0] = 0.6 * timepts
        expected_position, expected_yaw = 0.0, 0.0
    states = compare.kalman_state_estimates(model, dt, command, outputs)
    np.testing.assert_allclose(states, np.tile(states[0], (timepts.size, 1)), atol=1e-12)
    starts, position, yaw = compare.window_drifts(model, timepts, command, states, pose)
    np.testing.assert_allclose(starts, np.arange(compare.FIT_START, 10.0 + 1e-9, 0.25))
    np.testing.assert_allclose(position, expected_position, atol=1e-9)
    np.testing.assert_allclose(yaw, expected_yaw, atol=1e-9)
    summary = compare.drift_summary(position)
    assert summary["windows"] == starts.size
    assert summary["max"] == pytest.approx(expected_position, abs=1e-9)


def test_drift_windows_end_before_a_fall():
    """No window reaches past the end given (the fall time)."""
    dt = 0.01
    timepts = np.arange(0.0, 10.0 + dt / 2, dt)
    command = np.tile([0.5, 0.0, 0.9, 0.0], (timepts.size, 1))
    model = _first_order_model()
    states = compare.kalman_state_estimates(model, dt, command, command)
    starts, _, _ = compare.window_drifts(model, timepts, command, states,
                                         np.zeros((timepts.size, 3)), end=7.0)
    assert starts[-1] + compare.DRIFT_WINDOW <= 7.0 + 1e-9
    assert compare.scored_mask(timepts, 7.0)[timepts > 7.0].sum() == 0


@pytest.mark.parametrize("argv, message", [
    (["compare", "--actor", "robot:models/policies/mlp_walking"], "Unknown walker kind 'robot'"),
    (["compare", "--model", "no_such_model.json"], "'no_such_model.json' does not exist"),
    (["compare", "--actor", f"surrogate:{POLICY_MODEL}"], "must be a Cassie walker"),
    (["compare", "--seed", "0"], "--seed 0 was used"),
    (["compare", "--duration", "3"], "--duration must be at least"),
], ids=["unknown_kind", "missing_model", "surrogate_actor", "identification_seed",
        "short_duration"])
def test_bad_input_gets_one_line(argv, message, capsys):
    """The verb exits 2 before simulating, with one error line naming the problem."""
    status = cli.main(argv)
    error = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(error) == 1 and message in error[0]
