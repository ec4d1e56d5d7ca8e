"""IdentifiedTransferFunction / IdentifiedMimoModel: structure, conversions, JSON, Drake."""

import numpy as np
import pytest
import scipy.signal

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_cassie.sysid.model import (IdentifiedMimoModel, IdentifiedTransferFunction,
                                      ModelFormatError, load_paper_cnn_model)

# Published CNN-policy coefficients (Li et al., RSS 2022; shared/reference/paper_figures.md).
PAPER_VX = ([0.4694, 6.089, 8.697], [1, 6.432, 11.03, 8.274])
PAPER_Z = ([145.9, 37.55], [1, 46.43, 161, 38.38])


def make_tf(numerator, denominator, name="x"):
    return IdentifiedTransferFunction(np.array(numerator, float), np.array(denominator, float),
                                      f"{name}_desired", name)


def test_denominator_is_normalised_to_monic():
    """A non-monic denominator is scaled to monic with the numerator scaled alike."""
    model = make_tf([2.0, 4.0], [2.0, 6.0, 8.0])
    np.testing.assert_allclose(model.denominator, [1.0, 3.0, 4.0])
    np.testing.assert_allclose(model.numerator, [1.0, 2.0])
    assert model.dc_gain == pytest.approx(0.5)


def test_structure_properties_of_paper_vx():
    """Poles, zeros, counts, stability, minimum phase and DC gain of the paper's vx model."""
    model = make_tf(*PAPER_VX, name="vx")
    assert (model.num_poles, model.num_zeros) == (3, 2)
    np.testing.assert_allclose(np.sort_complex(model.poles),
                               np.sort_complex(np.roots(PAPER_VX[1])), rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(model.zeros),
                               np.sort_complex(np.roots(PAPER_VX[0])), rtol=1e-12)
    assert model.is_stable and model.is_minimum_phase
    assert model.dc_gain == pytest.approx(8.697 / 8.274)


def test_non_minimum_phase_and_unstable_flags():
    """A right-half-plane zero clears is_minimum_phase; a RHP pole clears is_stable."""
    assert not make_tf([-1.0, 2.0], [1.0, 3.0, 2.0]).is_minimum_phase
    assert not make_tf([1.0], [1.0, -0.5]).is_stable


def test_improper_transfer_function_is_rejected():
    """More zeros than poles raises a ValueError naming both degrees."""
    with pytest.raises(ValueError, match="proper"):
        make_tf([1.0, 2.0, 3.0], [1.0, 1.0])


def test_control_canonical_form():
    """to_state_space is the controller canonical form and reproduces G(s)."""
    model = make_tf(*PAPER_VX)
    A, B, C, D = model.to_state_space()
    np.testing.assert_allclose(A[0], -np.array(PAPER_VX[1][1:]))
    np.testing.assert_allclose(A[1:, :-1], np.eye(2))
    np.testing.assert_allclose(B[:, 0], [1.0, 0.0, 0.0])
    numerator, denominator = scipy.signal.ss2tf(A, B, C, D)
    np.testing.assert_allclose(denominator, PAPER_VX[1], atol=1e-12)
    np.testing.assert_allclose(numerator[0, 1:], PAPER_VX[0], atol=1e-12)


def test_mimo_stack_is_block_diagonal():
    """The MIMO model stacks channels block-diagonally with matching state slices."""
    mimo = load_paper_cnn_model()
    A, B, C, D = mimo.to_state_space()
    assert A.shape == (12, 12) and B.shape == (12, 4) and C.shape == (4, 12) and D.shape == (4, 4)
    for index, (channel, rows) in enumerate(zip(mimo.channels, mimo.state_slices)):
        A_i, B_i, C_i, _ = channel.to_state_space()
        np.testing.assert_allclose(A[rows, rows], A_i)
        np.testing.assert_allclose(B[rows, index], B_i[:, 0])
        np.testing.assert_allclose(C[index, rows], C_i[0])
        off_block = np.ones(12, dtype=bool)
        off_block[rows] = False
        assert np.all(A[rows][:, off_block] == 0.0) and np.all(B[rows][:, np.arange(4) != index] == 0.0)
    np.testing.assert_allclose(mimo.dc_gain, np.diag([c.dc_gain for c in mimo.channels]))


def test_discretize_matches_scipy_zoh():
    """discretize() equals scipy.signal.cont2discrete with zero-order hold."""
    mimo = load_paper_cnn_model()
    Ad, Bd, Cd, Dd = mimo.discretize(0.1)
    expected = scipy.signal.cont2discrete(mimo.to_state_space(), 0.1, method="zoh")
    for actual, reference in zip((Ad, Bd, Cd, Dd), expected[:4]):
        np.testing.assert_allclose(actual, reference)


def test_json_round_trip(tmp_path):
    """save_json / load_json reproduce coefficients, names, fit % and provenance."""
    first = make_tf(*PAPER_VX, name="vx")
    first.fit_percent = 91.5
    first.provenance = {"seed": 7, "sample_rate_hz": 2000.0, "channels": ["vx_desired", "vx"]}
    mimo = IdentifiedMimoModel([first, make_tf(*PAPER_Z, name="z")])
    path = mimo.save_json(tmp_path / "model.json")
    loaded = IdentifiedMimoModel.load_json(path)
    assert loaded.input_names == mimo.input_names and loaded.output_names == mimo.output_names
    for a, b in zip(mimo.channels, loaded.channels):
        np.testing.assert_array_equal(a.numerator, b.numerator)
        np.testing.assert_array_equal(a.denominator, b.denominator)
        assert a.fit_percent == b.fit_percent and a.provenance == b.provenance


def test_bad_model_file_gives_clear_error(tmp_path):
    """A file of the wrong format or missing keys raises ModelFormatError."""
    path = tmp_path / "bad.json"
    path.write_text('{"format": "something else"}')
    with pytest.raises(ModelFormatError, match="expected format"):
        IdentifiedMimoModel.load_json(path)
    with pytest.raises(ModelFormatError, match="missing keys"):
        IdentifiedTransferFunction.from_dict({"numerator": [1.0]})


def test_paper_model_file_holds_published_coefficients():
    """models/identified/paper_cnn_policy.json: four channels in port order, the published numbers."""
    mimo = load_paper_cnn_model()
    assert mimo.input_names == ["vx_desired", "vy_desired", "z_desired", "yaw_rate_desired"]
    assert mimo.output_names == ["vx", "vy", "z", "yaw_rate"]
    np.testing.assert_allclose(mimo.channel("vx").denominator, PAPER_VX[1])
    np.testing.assert_allclose(mimo.channel("z").numerator, PAPER_Z[0])
    assert [c.fit_percent for c in mimo.channels] == [79.67, 55.87, 85.67, 65.58]
    # The paper: CNN policy is stable and minimum phase in every channel.
    assert all(c.is_stable and c.is_minimum_phase for c in mimo.channels)


def _drake_step_response(system, duration, period=None):
    builder = DiagramBuilder()
    plant = builder.AddSystem(system)
    source = builder.AddSystem(ConstantVectorSource(np.ones(system.get_input_port().size())))
    builder.Connect(source.get_output_port(), plant.get_input_port())
    logger = builder.AddSystem(VectorLogSink(system.get_output_port().size(), publish_period=period or 0.0))
    builder.Connect(plant.get_output_port(), logger.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    simulator.AdvanceTo(duration)
    log = logger.FindLog(simulator.get_context())
    return log.sample_times(), log.data()


def test_drake_continuous_step_response_matches_scipy():
    """The continuous Drake LinearSystem's unit step response equals scipy.signal.step."""
    model = make_tf(*PAPER_VX)
    times, data = _drake_step_response(model.to_linear_system(), 6.0, period=0.05)
    _, expected = scipy.signal.step((model.numerator, model.denominator), T=times)
    np.testing.assert_allclose(data[0], expected, atol=1e-5)


def test_drake_discrete_step_response_matches_scipy():
    """The ZOH-discretised Drake LinearSystem's step response equals scipy.signal.dstep."""
    model = make_tf(*PAPER_Z)
    period = 0.01
    system = model.to_linear_system(time_period=period)
    assert system.time_period() == period
    times, data = _drake_step_response(system, 3.0, period=period)
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete(model.to_state_space(), period, method="zoh")
    _, (expected,) = scipy.signal.dstep((Ad, Bd, Cd, Dd, period), n=times.size)
    # Drake publishes the output before each update; compare on the shared grid.
    np.testing.assert_allclose(data[0], expected[:, 0], atol=1e-9)
