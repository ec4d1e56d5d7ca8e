"""Kalman filter estimating the identified surrogate's states.

The local planner predicts with the identified model, whose internal states
(control canonical form) are not measured: only the outputs
[vx, vy, z, yaw_rate] are. A steady-state discrete-time Kalman filter on the
ZOH-discretised model recovers them, as in the paper::

    observed_system_input  (the walker's command; same units as the command)
    observed_system_output (measured [vx m/s, vy m/s, z m, yaw_rate rad/s])
        -> SurrogateKalmanFilter (period T)
        -> estimated_state (the model's states, model.state_slices order)

Every T seconds: predict with the input held over the last period, then
correct with the new measurement,

    x_prior = Ad x_post + Bd u_previous,
    x_post  = x_prior + M (y - c - Cd x_prior),   M = P Cd' (Cd P Cd' + V)^-1,

with P the steady-state prior covariance (scipy ``solve_discrete_are``), so
the output is the filtered estimate x[n|n].

Noise model: the model mismatch is treated as white noise on the commands
(process covariance W = Bd diag(command_noise^2) Bd' + small * I) and the
sensors as white noise of ``measurement_noise_std`` per output.

(Drake's ``SteadyStateKalmanFilter(LinearSystem)`` was tried first: with a
discrete model, Drake 1.51's LuenbergerObserver still runs its
continuous-time derivative and crashes the simulator as soon as the diagram
has continuous state, e.g. the surrogate walker.)
"""

import dataclasses
from dataclasses import field

import numpy as np
import scipy.linalg

from pydrake.systems.framework import BasicVector, LeafSystem

from drake_cassie.sysid.model import IdentifiedMimoModel


@dataclasses.dataclass
class KalmanFilterConfig:
    """Steady-state Kalman filter tuning.

    Attributes:
        period: filter update period (s).
        command_noise_std: std of the equivalent input disturbance per channel
            (m/s, m/s, m, rad/s).
        measurement_noise_std: std of the output sensor noise per channel
            (m/s, m/s, m, rad/s).
        state_noise_floor: variance added to every state (keeps W > 0).
    """

    period: float = 0.01
    command_noise_std: list[float] = field(default_factory=lambda: [0.05, 0.05, 0.01, 0.05])
    measurement_noise_std: list[float] = field(default_factory=lambda: [0.02, 0.02, 0.005, 0.02])
    state_noise_floor: float = 1e-8


def kalman_noise_covariances(model: IdentifiedMimoModel, config: KalmanFilterConfig):
    """(W, V): process and measurement covariances of the discretised model."""
    _, Bd, _, _ = model.discretize(config.period)
    command_std = np.asarray(config.command_noise_std, dtype=float)
    measurement_std = np.asarray(config.measurement_noise_std, dtype=float)
    for what, values in (("command_noise_std", command_std),
                         ("measurement_noise_std", measurement_std)):
        if values.shape != (model.num_inputs,):
            raise ValueError(f"{what}: expected {model.num_inputs} values; "
                             f"received shape {values.shape}")
    if np.any(measurement_std <= 0.0):
        raise ValueError(f"measurement_noise_std must be > 0; received {measurement_std}")
    W = Bd @ np.diag(command_std**2) @ Bd.T + config.state_noise_floor * np.eye(model.num_states)
    V = np.diag(measurement_std**2)
    return W, V


def steady_state_kalman_gain(model: IdentifiedMimoModel, config: "KalmanFilterConfig"):
    """(Ad, Bd, Cd, M, P): discretised model, measurement-update gain and prior covariance."""
    Ad, Bd, Cd, Dd = model.discretize(config.period)
    if np.any(Dd != 0.0):
        raise ValueError("the Kalman filter needs strictly proper channels (D = 0)")
    W, V = kalman_noise_covariances(model, config)
    # Drake's DiscreteTimeSteadyStateKalmanFilter(Ad, Cd, W, V) returns only the
    # predictor gain L = Ad M (it agrees to 2e-12, measured); the filtered
    # estimate needs M and P, so P comes from scipy's Riccati solver.
    P = scipy.linalg.solve_discrete_are(Ad.T, Cd.T, W, V)
    M = P @ Cd.T @ np.linalg.inv(Cd @ P @ Cd.T + V)
    return Ad, Bd, Cd, M, P


class SurrogateKalmanFilter(LeafSystem):
    """Steady-state discrete Kalman filter of an identified model (see module docstring).

    observed_system_input [4], observed_system_output [4] -> estimated_state [n]

    Discrete state: [x_post (n), u_previous (4)].
    """

    def __init__(self, model: IdentifiedMimoModel, config: "KalmanFilterConfig" = None):
        super().__init__()
        config = config or KalmanFilterConfig()
        if not config.period > 0.0:
            raise ValueError(f"period must be > 0 s; received {config.period}")
        self._Ad, self._Bd, self._Cd, self._M, self._P = steady_state_kalman_gain(model, config)
        self._model = model
        self._output_offsets = model.output_offsets
        self._num_states = n = model.num_states
        self._num_inputs = m = model.num_inputs
        self.period = config.period
        self._input_port = self.DeclareVectorInputPort(name="observed_system_input", size=m)
        self._output_port_in = self.DeclareVectorInputPort(name="observed_system_output",
                                                           size=model.num_outputs)
        self._state_index = self.DeclareDiscreteState(n + m)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=config.period, offset_sec=0.0,
                                                update=self._Update)
        self._estimated_state_port = self.DeclareVectorOutputPort(
            name="estimated_state", size=n, calc=self._CalcEstimatedState)

    @property
    def measurement_gain(self) -> np.ndarray:
        """M (n x outputs), the steady-state measurement-update gain."""
        return self._M.copy()

    @property
    def prior_covariance(self) -> np.ndarray:
        """P, the steady-state prior error covariance."""
        return self._P.copy()

    def get_observed_system_input_input_port(self):
        return self._input_port

    def get_observed_system_output_input_port(self):
        return self._output_port_in

    def get_estimated_state_output_port(self):
        return self._estimated_state_port

    def SetEstimate(self, context, estimate, previous_input) -> None:
        """Set x_post and the held input in this system's context."""
        context.SetDiscreteState(self._state_index, np.concatenate(
            [np.asarray(estimate, dtype=float), np.asarray(previous_input, dtype=float)]))

    def _Update(self, context, discrete_state):
        value = context.get_discrete_state(self._state_index).get_value()
        n = self._num_states
        x_post, u_previous = value[:n], value[n:]
        x_prior = self._Ad @ x_post + self._Bd @ u_previous
        y = self._output_port_in.Eval(context) - self._output_offsets
        x_post = x_prior + self._M @ (y - self._Cd @ x_prior)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            np.concatenate([x_post, self._input_port.Eval(context)]))

    def _CalcEstimatedState(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._state_index).get_value()
                             [:self._num_states])


def MakeSurrogateKalmanFilter(model: IdentifiedMimoModel,
                              config: KalmanFilterConfig = None) -> SurrogateKalmanFilter:
    """A :class:`SurrogateKalmanFilter` for ``model`` (ports observed_system_input,
    observed_system_output -> estimated_state)."""
    return SurrogateKalmanFilter(model, config)


def steady_state_of(model: IdentifiedMimoModel, command) -> np.ndarray:
    """Model state at rest under a constant ``command`` (x = -A^-1 B u)."""
    A, B, _, _ = model.to_state_space()
    return -np.linalg.solve(A, B @ np.asarray(command, dtype=float))
