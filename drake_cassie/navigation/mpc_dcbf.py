"""Local planner: MPC with discrete-time control barrier functions (MPC-DCBF).

The paper's NMPC-DCBF over a 2 s horizon, as a Drake ``MathematicalProgram``
on the identified linear surrogate. Decision variables over k = 0..N:

    s_k    linear prediction state (see :class:`PredictionModel`): the
           surrogate's states, the command filter's states, and yaw (rad)
    p_k    world-frame position [x, y] (m)
    u_k    planner command [vx_d, vy_d, z_d, yawrate_d] (k < N), the input
           of the command low-pass filter
    omega  DCBF relaxation omega_{k,i} >= 0 per step k < N and obstacle i
    delta  terminal slack on [x_N, y_N, yaw_N] - target

Constraints:

    s_0 = s_init, p_0 = p_init
    s_{k+1} = Ad s_k + Bd u_k + ed                (ZOH, exact for the linear part)
    p_{k+1} = p_k + dt R(yaw_mid) v_mid           (midpoint rule; v = [vx, vy] outputs)
    d_i(p_{k+1}) >= omega_{k,i} alpha d_i(p_k)    (DCBF, 0 <= alpha <= 1)
    d_i(p) = |p - o_i|^2 - (R_robot + R_i + buffer)^2
    u_min <= u_k <= u_max, y_min <= C s_k <= y_max (k >= 1; widened to the
                                  reference rollout where it lies outside)
    z_k <= arch height - margin while the plan is near an arch footprint
    [p_N, yaw_N] = target + delta

Cost: path tracking of the global path, input deviation from the nominal
command, input and output rates, rho (1 - omega)^2 and |delta|_K^2 (the
paper's J with a path reference in place of |x|_Q).

Two formulations share the layout, bounds, costs and the arch rows:

* ``"clarabel"`` / ``"osqp"``: one convex QP per control step. Kinematics
  and barriers are linearised about a reference trajectory (the previous
  plan's inputs, shifted by one step and rolled out from the current
  state) inside trust regions |p_k - p_ref_k|_inf <= r and
  |omega_k - omega_ref_k| <= r_omega. Because d_i is a quadratic with
  Hessian 2 I, its linearisation is a lower bound on the left-hand side,
  and the bilinear right-hand side omega d_i(p_k) is bounded above by a
  linear function plus the constants 2 r^2 and r_omega |grad d_i|_1 r (see
  ``_dcbf_rows``), so every QP row implies the exact DCBF inequality on the
  returned plan's positions.
* ``"snopt"`` / ``"ipopt"``: the nonlinear program with exact (symbolic)
  kinematics and DCBF, warm-started from the same reference.

Arch rows (both): for each step whose reference position is within
``robot_radius + arch_approach_distance`` of a footprint the height is
limited -- the height the walker settles at under the filtered command,
``G_z(0) u_filtered_z + c_z`` (``PredictionModel.settled_height_row`` and
``settled_height_offset``), not the
predicted instantaneous height: that one carries the stride's sway through
the Kalman estimate, and a plan bound to it chases the sway at the step
frequency (measured on Cassie + ``mlp_walking``: the pelvis rose to 0.87 m
under a 0.86 m arch, against at most 0.85 m so); the arch height margin
covers the sway and the transient. Otherwise the plan's position must stay
on the far side of the footprint's supporting line through the point
nearest the reference, at a distance >= robot_radius (so the robot cannot
slip under the arch at a height that was not constrained).
"""

import dataclasses
import time
from dataclasses import field

import numpy as np
import scipy.signal
import scipy.sparse

from pydrake.solvers import (ClarabelSolver, IpoptSolver, MathematicalProgram, OsqpSolver,
                             SnoptSolver, SolverOptions)
from pydrake.symbolic import cos as symbolic_cos, sin as symbolic_sin

from drake_cassie import names
from drake_cassie.navigation.command_filter import low_pass_time_constant
from drake_cassie.navigation.scenario import Scenario
from drake_cassie.sysid.model import IdentifiedMimoModel

CONVEX_SOLVERS = ("clarabel", "osqp")
NONLINEAR_SOLVERS = ("snopt", "ipopt")
VALID_SOLVERS = CONVEX_SOLVERS + NONLINEAR_SOLVERS


class MpcConfigError(ValueError):
    """An MPC-DCBF configuration value is invalid."""


@dataclasses.dataclass
class MpcDcbfConfig:
    """MPC-DCBF parameters. Vectors are ordered [vx, vy, z, yaw_rate] unless noted.

    Attributes:
        horizon_steps: N, number of steps (the paper's 2 s = 20 x 0.1 s).
        time_step: dt between plan steps (s); equal to the planner period.
        solver: one of "clarabel", "osqp" (convex QP per step) or "snopt",
            "ipopt" (nonlinear program).
        dcbf_alpha: alpha in d_{k+1} >= omega alpha d_k, in [0, 1].
        omega_weight: rho in rho (1 - omega)^2 (large: do not over-relax).
        safety_buffer: distance added to every obstacle radius (m).
        step_margins: None, or N distances (m) added to every obstacle radius
            at plan steps k = 1..N in place of safety_buffer (a margin that
            grows along the horizon, e.g. measured drift; step 0 uses the
            first). The fallbacks keep using safety_buffer.
        cruise_speed: speed of the path reference (m/s).
        path_position_weight: stage weight on |p_k - p_ref_k|^2 (1/m^2).
        path_yaw_weight: stage weight on (yaw_k - yaw_ref_k)^2 (1/rad^2).
        terminal_weights: K on delta = [x_N, y_N, yaw_N] - target.
        input_weights: R on u_k - u_nominal; u_nominal = [0, 0, nominal
            height, 0].
        input_rate_weights: on u_k - u_{k-1} (u_{-1} = last command sent).
        output_rate_weights: dQ on y_{k+1} - y_k.
        input_lower, input_upper: command bounds (m/s, m/s, m, rad/s); by
            default the walking command box (``names.WALKING_COMMAND_BOX``),
            so the planner never asks the walker for a command it clips.
        output_lower, output_upper: bounds on predicted outputs, k >= 1.
        trust_region: |p_k - p_ref_k|_inf bound of the convex QP (m).
        yaw_trust_region: |yaw_k - yaw_ref_k| bound of the convex QP (rad).
        omega_trust_region: |omega_k - omega_ref_k| bound of the convex QP.
        arch_height_margin: height kept below an arch's limit (m).
        arch_approach_distance: distance from a footprint within which the
            height limit starts to apply (m).
        recovery_speed: speed (m/s) at which the planner's fallback steps out
            of an obstacle's buffered clearance instead of stopping in it.
        snopt_major_iterations: SNOPT major iteration limit.
        clarabel_tolerance: Clarabel gap / feasibility tolerances.
    """

    horizon_steps: int = 20
    time_step: float = 0.1
    solver: str = "clarabel"
    dcbf_alpha: float = 0.8
    omega_weight: float = 1.0e3
    safety_buffer: float = 0.15
    step_margins: list[float] | None = None
    cruise_speed: float = 1.0
    path_position_weight: float = 2.0
    path_yaw_weight: float = 0.2
    terminal_weights: list[float] = field(default_factory=lambda: [50.0, 50.0, 2.0])
    input_weights: list[float] = field(default_factory=lambda: [0.1, 1.0, 20.0, 0.1])
    input_rate_weights: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0])
    output_rate_weights: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0])
    input_lower: list[float] = field(
        default_factory=lambda: [low for low, _ in names.WALKING_COMMAND_BOX])
    input_upper: list[float] = field(
        default_factory=lambda: [high for _, high in names.WALKING_COMMAND_BOX])
    output_lower: list[float] = field(default_factory=lambda: [-0.5, -0.5, 0.6, -1.2])
    output_upper: list[float] = field(default_factory=lambda: [1.2, 0.5, 1.05, 1.2])
    trust_region: float = 0.1
    yaw_trust_region: float = 0.5
    omega_trust_region: float = 0.1
    arch_height_margin: float = 0.03
    arch_approach_distance: float = 0.5
    recovery_speed: float = 0.3
    snopt_major_iterations: int = 100
    clarabel_tolerance: float = 1e-6

    def validate(self) -> None:
        """Raise MpcConfigError naming the first invalid value."""
        if self.horizon_steps < 1:
            raise MpcConfigError(f"horizon_steps must be >= 1; received {self.horizon_steps}")
        if not self.time_step > 0.0:
            raise MpcConfigError(f"time_step must be > 0 s; received {self.time_step}")
        if self.solver not in VALID_SOLVERS:
            raise MpcConfigError(f"solver '{self.solver}' not found. Valid solvers are: "
                                 f"{list(VALID_SOLVERS)}")
        if not 0.0 <= self.dcbf_alpha <= 1.0:
            raise MpcConfigError(f"dcbf_alpha must be in [0, 1]; received {self.dcbf_alpha}")
        if self.safety_buffer < 0.0:
            raise MpcConfigError(f"safety_buffer must be >= 0 m; received {self.safety_buffer}")
        if self.step_margins is not None:
            margins = np.asarray(self.step_margins, dtype=float)
            if margins.shape != (self.horizon_steps,) or not np.all(np.isfinite(margins)) \
                    or np.any(margins < 0.0):
                raise MpcConfigError(f"step_margins: expected {self.horizon_steps} finite values "
                                     f">= 0 m (one per plan step); received {self.step_margins}")
        for name in ("terminal_weights",):
            if len(getattr(self, name)) != 3:
                raise MpcConfigError(f"{name}: expected 3 values [x, y, yaw]; "
                                     f"received {getattr(self, name)}")
        for name in ("input_weights", "input_rate_weights", "output_rate_weights",
                     "input_lower", "input_upper", "output_lower", "output_upper"):
            if len(getattr(self, name)) != 4:
                raise MpcConfigError(f"{name}: expected 4 values [vx, vy, z, yaw_rate]; "
                                     f"received {getattr(self, name)}")
        for lower, upper in (("input_lower", "input_upper"), ("output_lower", "output_upper")):
            lo, hi = np.array(getattr(self, lower)), np.array(getattr(self, upper))
            if np.any(lo > hi):
                raise MpcConfigError(f"{lower} {lo.tolist()} exceeds {upper} {hi.tolist()}")
        if not (self.trust_region > 0.0 and self.yaw_trust_region > 0.0
                and self.omega_trust_region > 0.0):
            raise MpcConfigError("trust_region, yaw_trust_region and omega_trust_region "
                                 "must be > 0")


class PredictionModel:
    """The planner's linear model: surrogate + command filter + yaw integrator, ZOH.

    Continuous-time state s = [x_model (n), u_filtered (4, if filtered), yaw]:

        d/dt x_model    = A x_model + B u_filtered
        d/dt u_filtered = (u - u_filtered) / tau        (tau from the cutoff)
        d/dt yaw        = C_yaw_rate x_model + c_yaw_rate

    discretised with a zero-order hold on u at ``time_step``:
    s_{k+1} = Ad s_k + Bd u_k + ed, where ed is the yaw the constant yaw-rate
    offset adds in one step. Outputs y = [vx, vy, z, yaw_rate] = C s + c,
    with c the model's output offsets (``IdentifiedMimoModel.output_offsets``),
    kept as constants of the program (bounds, right-hand sides) rather than
    as a state, so the QP's rows stay as sparse as the model.

    Args:
        model: identified 4-channel model [vx, vy, z, yaw_rate], D = 0.
        time_step: ZOH period (s).
        filter_cutoff_hz: corner of the command filter, or None if the
            planner drives the walker directly.
    """

    def __init__(self, model: IdentifiedMimoModel, time_step: float,
                 filter_cutoff_hz: float | None):
        A, B, C, D = model.to_state_space()
        if np.any(D != 0.0):
            raise ValueError("the prediction model needs strictly proper channels (D = 0)")
        n, m = A.shape[0], B.shape[1]
        if m != 4:
            raise ValueError(f"expected a 4-input model; received {m} inputs")
        self.num_model_states = n
        self.num_filter_states = 4 if filter_cutoff_hz is not None else 0
        self.num_states = n + self.num_filter_states + 1
        self.yaw_index = self.num_states - 1
        self.model_slice = slice(0, n)
        self.filter_slice = slice(n, n + self.num_filter_states)
        self.output_offsets = np.asarray(model.output_offsets, dtype=float)
        ns = self.num_states
        # Discretised with the constant as a fifth input held at 1 (exact ZOH).
        Ac = np.zeros((ns, ns))
        Bc = np.zeros((ns, 5))
        Ac[:n, :n] = A
        if self.num_filter_states:
            tau = low_pass_time_constant(filter_cutoff_hz)
            Ac[:n, self.filter_slice] = B
            Ac[self.filter_slice, self.filter_slice] = -np.eye(4) / tau
            Bc[self.filter_slice, :4] = np.eye(4) / tau
        else:
            Bc[:n, :4] = B
        Ac[self.yaw_index, :n] = C[3]
        Bc[self.yaw_index, 4] = self.output_offsets[3]
        self.C = np.zeros((4, ns))
        self.C[:, :n] = C
        self.Ad, Bd, _, _, _ = scipy.signal.cont2discrete(
            (Ac, Bc, self.C, np.zeros((4, 5))), time_step, method="zoh")
        self.Bd, self.ed = Bd[:, :4], Bd[:, 4]
        self.time_step = time_step
        self._A, self._B = A, B
        # settled_height_row @ s + settled_height_offset: the height (m) the walker
        # settles at under the filtered command, G_z(0) u_filtered_z + c_z (the
        # predicted height without a filter).
        self.settled_height_row = self.C[2].copy()
        self.settled_height_offset = float(self.output_offsets[2])
        if self.num_filter_states:
            self.settled_height_row[:] = 0.0
            self.settled_height_row[self.filter_slice.start + 2] = float(model.dc_gain[2, 2])

    def outputs(self, states) -> np.ndarray:
        """Predicted outputs [vx, vy, z, yaw_rate] of states (..., ns): C s + c."""
        return np.asarray(states, dtype=float) @ self.C.T + self.output_offsets

    def initial_state(self, model_state, filtered_command, yaw) -> np.ndarray:
        """Stack [model state, filter state (if any), yaw] into s."""
        parts = [np.asarray(model_state, dtype=float).ravel()]
        if self.num_filter_states:
            parts.append(np.asarray(filtered_command, dtype=float).ravel())
        parts.append([float(yaw)])
        s = np.concatenate(parts)
        if s.size != self.num_states:
            raise ValueError(f"expected a state of size {self.num_states}; received {s.size}")
        return s

    def steady_state(self, command, yaw=0.0) -> np.ndarray:
        """s at rest under a constant ``command`` (filter state = command)."""
        x_model = -np.linalg.solve(self._A, self._B @ np.asarray(command, dtype=float))
        return self.initial_state(x_model, command, yaw)

    def rollout(self, s0, p0, inputs) -> tuple[np.ndarray, np.ndarray]:
        """Simulate the prediction model: states (N+1, ns) and positions (N+1, 2)."""
        inputs = np.asarray(inputs, dtype=float)
        N = inputs.shape[0]
        states = np.empty((N + 1, self.num_states))
        positions = np.empty((N + 1, 2))
        states[0], positions[0] = s0, p0
        for k in range(N):
            states[k + 1] = self.Ad @ states[k] + self.Bd @ inputs[k] + self.ed
        velocities = self.outputs(states)[:, :2]
        yaw = states[:, self.yaw_index]
        v_mid = 0.5 * (velocities[:-1] + velocities[1:])
        yaw_mid = 0.5 * (yaw[:-1] + yaw[1:])
        c, s = np.cos(yaw_mid), np.sin(yaw_mid)
        steps = self.time_step * np.stack([v_mid[:, 0] * c - v_mid[:, 1] * s,
                                           v_mid[:, 0] * s + v_mid[:, 1] * c], axis=1)
        positions[1:] = p0 + np.cumsum(steps, axis=0)
        return states, positions


@dataclasses.dataclass
class MpcPlan:
    """A plan over the horizon (arrays indexed by step k).

    Attributes:
        states: (N+1, ns) prediction states s_k.
        positions: (N+1, 2) world-frame positions p_k (m).
        inputs: (N, 4) commands u_k (filter input).
        omega: (N, num_obstacles) DCBF relaxations.
        delta: (3,) terminal slack.
        outputs: (N+1, 4) predicted [vx, vy, z, yaw_rate].
    """

    states: np.ndarray
    positions: np.ndarray
    inputs: np.ndarray
    omega: np.ndarray
    delta: np.ndarray
    outputs: np.ndarray

    @property
    def yaw(self) -> np.ndarray:
        return self.states[:, -1]

    def shifted(self) -> "MpcPlan":
        """The plan advanced one step (last input and state repeated)."""
        def shift(array):
            return np.concatenate([array[1:], array[-1:]], axis=0)
        return MpcPlan(shift(self.states), shift(self.positions), shift(self.inputs),
                       shift(self.omega), self.delta.copy(), shift(self.outputs))


@dataclasses.dataclass
class MpcSolution:
    """Outcome of one :meth:`MpcDcbfPlanner.solve` call.

    Attributes:
        success: the solver reported an optimal (or acceptable) solution.
        plan: the plan (None unless success).
        status: solver result code or exception text.
        solver: solver name.
        wall_time: duration of the whole call, assembly included (s).
        solver_time: duration of ``Solve`` alone (s).
        reference_positions: (N+1, 2) linearisation / warm-start positions.
    """

    success: bool
    plan: MpcPlan | None
    status: str
    solver: str
    wall_time: float
    solver_time: float
    reference_positions: np.ndarray | None = None


def barrier_values(positions, centers, inflated_radii) -> np.ndarray:
    """d_i(p) = |p - o_i|^2 - R_i^2 for positions (..., 2): shape (..., num_obstacles)."""
    positions = np.asarray(positions, dtype=float)[..., None, :]
    return np.sum((positions - centers) ** 2, axis=-1) - inflated_radii**2


def _arch_footprint_projection(arch, p_W):
    """Closest footprint points (W) and distances for points p_W (..., 2)."""
    p_A = arch.to_arch_frame(p_W)
    clamped = np.clip(p_A, -arch.half_extents, arch.half_extents)
    q_W = clamped @ arch.rotation_WA.T + np.asarray(arch.center)
    return q_W, np.linalg.norm(p_A - clamped, axis=-1)


class MpcDcbfPlanner:
    """The MPC-DCBF program, built once and updated in place at every solve.

    Args:
        model: identified 4-channel surrogate.
        scenario: obstacles, arches, robot radius, nominal walking height.
        config: MPC parameters (validated here).
        filter_cutoff_hz: command filter corner the plan predicts through
            (None: no filter between planner and walker).
    """

    def __init__(self, model: IdentifiedMimoModel, scenario: Scenario,
                 config: MpcDcbfConfig = None, filter_cutoff_hz: float | None = 0.5):
        self.config = config = config or MpcDcbfConfig()
        config.validate()
        self.scenario = scenario
        self.prediction = PredictionModel(model, config.time_step, filter_cutoff_hz)
        self._centers = scenario.obstacle_centers
        self._inflated_radii = (scenario.obstacle_radii + scenario.robot_radius
                                + config.safety_buffer)
        # (N+1, num_obstacles) radii of the DCBF at steps k = 0..N.
        if config.step_margins is None:
            margins = np.full(config.horizon_steps + 1, config.safety_buffer)
        else:
            margins = np.concatenate([config.step_margins[:1], config.step_margins])
        self._step_radii = (scenario.obstacle_radii + scenario.robot_radius)[None, :] + \
            margins[:, None]
        self.nominal_command = np.array([0.0, 0.0, scenario.nominal_walking_height, 0.0])
        self._check_arch_heights()
        self._build_layout()
        self._build_program()

    def _check_arch_heights(self) -> None:
        """Raise MpcConfigError if an arch asks for a height the walker cannot reach.

        The planned limit (``max_walking_height - arch_height_margin``) must
        lie above the steady height the model predicts for the lowest height
        command (``input_lower[2]``), else no plan may pass under the arch.
        """
        cfg = self.config
        lowest = self.nominal_command.copy()
        lowest[2] = cfg.input_lower[2]
        lowest_height = float(self.prediction.outputs(self.prediction.steady_state(lowest))[2])
        for arch in self.scenario.arches:
            limit = arch.max_walking_height - cfg.arch_height_margin
            if limit <= lowest_height:
                raise MpcConfigError(
                    f"arch '{arch.name}': planned height limit {limit:.3f} m "
                    f"(max_walking_height {arch.max_walking_height} m - arch_height_margin "
                    f"{cfg.arch_height_margin} m) is not above {lowest_height:.3f} m, the "
                    f"height the model walks at under the lowest height command "
                    f"{cfg.input_lower[2]} m: no plan can pass under it. Raise the arch or "
                    f"lower input_lower[2] within the walker's command box")

    # ----- layout ----------------------------------------------------------
    @property
    def horizon_steps(self) -> int:
        return self.config.horizon_steps

    @property
    def num_obstacles(self) -> int:
        return self._centers.shape[0]

    def _build_layout(self):
        N, ns, no = self.config.horizon_steps, self.prediction.num_states, self.num_obstacles
        offset = 0

        def block(*shape):
            nonlocal offset
            size = int(np.prod(shape))
            indices = np.arange(offset, offset + size).reshape(shape)
            offset += size
            return indices

        self._iS = block(N + 1, ns)
        self._iP = block(N + 1, 2)
        self._iU = block(N, 4)
        self._iW = block(N, no) if no else np.zeros((N, 0), dtype=int)
        self._iD = block(3)
        self._num_variables = offset
        self._iYaw = self._iS[:, self.prediction.yaw_index]

    # ----- program ---------------------------------------------------------
    def _build_program(self):
        cfg, pred = self.config, self.prediction
        N, ns, nv = cfg.horizon_steps, pred.num_states, self._num_variables
        prog = self.prog = MathematicalProgram()
        z = self._z = prog.NewContinuousVariables(nv, "z")

        # Dynamics s_{k+1} = Ad s_k + Bd u_k + ed.
        rows, cols, vals = [], [], []
        for k in range(N):
            r = k * ns + np.arange(ns)
            for block_rows, block_cols, matrix in (
                    (r, self._iS[k + 1], np.eye(ns)),
                    (r, self._iS[k], -pred.Ad),
                    (r, self._iU[k], -pred.Bd)):
                nz = np.nonzero(matrix)
                rows.append(block_rows[nz[0]])
                cols.append(block_cols[nz[1]])
                vals.append(matrix[nz])
        A_dyn = scipy.sparse.csc_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(N * ns, nv))
        prog.AddLinearEqualityConstraint(A_dyn, np.tile(pred.ed, N), z)

        # Terminal slack: delta - [x_N, y_N, yaw_N] = -target.
        A_term = np.zeros((3, nv))
        A_term[[0, 1, 2], self._iD] = 1.0
        A_term[[0, 1], self._iP[N]] = -1.0
        A_term[2, self._iYaw[N]] = -1.0
        self._terminal_indices = np.flatnonzero(np.any(A_term != 0.0, axis=0))
        self._terminal_constraint = prog.AddLinearEqualityConstraint(
            A_term[:, self._terminal_indices], np.zeros(3), z[self._terminal_indices])

        # Output bounds on k = 1..N: y_min - c <= C s_k <= y_max - c.
        out_rows, out_cols, out_vals = [], [], []
        nz = np.nonzero(pred.C)
        for k in range(1, N + 1):
            out_rows.append((k - 1) * 4 + nz[0])
            out_cols.append(self._iS[k][nz[1]])
            out_vals.append(pred.C[nz])
        A_out = scipy.sparse.csc_matrix(
            (np.concatenate(out_vals), (np.concatenate(out_rows), np.concatenate(out_cols))),
            shape=(N * 4, nv))
        self._output_bounds = prog.AddLinearConstraint(
            A_out, np.tile(np.asarray(cfg.output_lower) - pred.output_offsets, N),
            np.tile(np.asarray(cfg.output_upper) - pred.output_offsets, N), z)

        # Bounds: inputs, omega >= 0, initial condition and trust region (updated per solve).
        self._input_bounds = prog.AddBoundingBoxConstraint(
            np.tile(cfg.input_lower, N), np.tile(cfg.input_upper, N), z[self._iU.ravel()])
        self._omega_bounds = None
        if self.num_obstacles:
            self._omega_bounds = prog.AddBoundingBoxConstraint(0.0, np.inf, z[self._iW.ravel()])
        self._state_bound_indices = np.concatenate([self._iS.ravel(), self._iP.ravel()])
        self._state_bounds = prog.AddBoundingBoxConstraint(
            -np.inf * np.ones(self._state_bound_indices.size),
            np.inf * np.ones(self._state_bound_indices.size), z[self._state_bound_indices])

        # Cost 0.5 z'Hz + b'z + c, with H constant.
        H = np.zeros((nv, nv))
        self._cost_linear_constant = np.zeros(nv)
        constant = 0.0
        for k in range(1, N + 1):
            for j in range(2):
                H[self._iP[k, j], self._iP[k, j]] += 2.0 * cfg.path_position_weight
            H[self._iYaw[k], self._iYaw[k]] += 2.0 * cfg.path_yaw_weight
        R = np.asarray(cfg.input_weights)
        dR = np.asarray(cfg.input_rate_weights)
        for k in range(N):
            iu = self._iU[k]
            H[iu, iu] += 2.0 * R
            self._cost_linear_constant[iu] += -2.0 * R * self.nominal_command
            constant += float(np.sum(R * self.nominal_command**2))
            H[iu, iu] += 2.0 * dR
            if k > 0:
                ip = self._iU[k - 1]
                H[ip, ip] += 2.0 * dR
                H[iu, ip] += -2.0 * dR
                H[ip, iu] += -2.0 * dR
        dQ = np.diag(cfg.output_rate_weights)
        CtQC = pred.C.T @ dQ @ pred.C
        for k in range(N):
            a, b = self._iS[k + 1], self._iS[k]
            H[np.ix_(a, a)] += 2.0 * CtQC
            H[np.ix_(b, b)] += 2.0 * CtQC
            H[np.ix_(a, b)] += -2.0 * CtQC
            H[np.ix_(b, a)] += -2.0 * CtQC
        rho = cfg.omega_weight
        for index in self._iW.ravel():
            H[index, index] += 2.0 * rho
            self._cost_linear_constant[index] += -2.0 * rho
            constant += rho
        K = np.asarray(cfg.terminal_weights)
        H[self._iD, self._iD] += 2.0 * K

        self._cost_constant = constant
        # The Hessian is constant; only the linear part changes per solve, so
        # it is a separate cost (updating a dense nv x nv Hessian cost ~1 ms).
        prog.AddQuadraticCost(H, np.zeros(nv), 0.0, z, is_convex=True)
        self._cost = prog.AddLinearCost(self._cost_linear_constant.copy(), constant, z)

        self._convex = cfg.solver in CONVEX_SOLVERS
        num_arch_rows = N * len(self.scenario.arches)
        if self._convex:
            num_rows = 2 * N + N * self.num_obstacles + num_arch_rows
            self._changing_constraint = prog.AddLinearConstraint(
                scipy.sparse.csc_matrix((num_rows, nv)), -np.inf * np.ones(num_rows),
                np.inf * np.ones(num_rows), z)
        else:
            self._add_nonlinear_constraints()
            self._changing_constraint = prog.AddLinearConstraint(
                scipy.sparse.csc_matrix((max(num_arch_rows, 1), nv)),
                -np.inf * np.ones(max(num_arch_rows, 1)), np.inf * np.ones(max(num_arch_rows, 1)),
                z)

        self._solver = {"clarabel": ClarabelSolver, "osqp": OsqpSolver, "snopt": SnoptSolver,
                        "ipopt": IpoptSolver}[cfg.solver]()
        if not self._solver.available():
            raise MpcConfigError(f"solver '{cfg.solver}' is not available in this Drake build")
        self._options = SolverOptions()
        if cfg.solver == "snopt":
            sid = SnoptSolver().solver_id()
            self._options.SetOption(sid, "Major iterations limit", cfg.snopt_major_iterations)
            self._options.SetOption(sid, "Superbasics limit", nv)
            self._options.SetOption(sid, "Major optimality tolerance", 1e-4)
            self._options.SetOption(sid, "Major feasibility tolerance", 1e-6)
        elif cfg.solver == "clarabel":
            # Measured on the paper scenario: 1e-6 tolerances and no iterative
            # refinement cut the median call from 8.2 to 6.0 ms with the same plans.
            sid = ClarabelSolver().solver_id()
            for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
                self._options.SetOption(sid, name, cfg.clarabel_tolerance)
            self._options.SetOption(sid, "iterative_refinement_enable", False)
        elif cfg.solver == "osqp":
            sid = OsqpSolver().solver_id()
            self._options.SetOption(sid, "eps_abs", 1e-5)
            self._options.SetOption(sid, "eps_rel", 1e-5)
            self._options.SetOption(sid, "max_iter", 20000)
        elif cfg.solver == "ipopt":
            sid = IpoptSolver().solver_id()
            self._options.SetOption(sid, "print_level", 0)
            self._options.SetOption(sid, "max_iter", 500)

    def _add_nonlinear_constraints(self):
        """Exact midpoint kinematics and DCBF as symbolic constraints (NLP only)."""
        cfg, pred = self.config, self.prediction
        z, N, dt = self._z, cfg.horizon_steps, cfg.time_step
        S = z[self._iS]
        P = z[self._iP]
        cv_nz = [np.nonzero(pred.C[j])[0] for j in range(2)]

        def velocity(k, j):
            return pred.output_offsets[j] + sum(pred.C[j, i] * S[k, i] for i in cv_nz[j])

        for k in range(N):
            v_mid = [0.5 * (velocity(k, j) + velocity(k + 1, j)) for j in range(2)]
            yaw_mid = 0.5 * (S[k, pred.yaw_index] + S[k + 1, pred.yaw_index])
            c, s = symbolic_cos(yaw_mid), symbolic_sin(yaw_mid)
            residual = [P[k + 1, 0] - P[k, 0] - dt * (v_mid[0] * c - v_mid[1] * s),
                        P[k + 1, 1] - P[k, 1] - dt * (v_mid[0] * s + v_mid[1] * c)]
            self.prog.AddConstraint(residual[0] == 0.0)
            self.prog.AddConstraint(residual[1] == 0.0)
        W = z[self._iW]
        for i in range(self.num_obstacles):
            o = self._centers[i]
            for k in range(N):
                r_next, r_now = self._step_radii[k + 1, i], self._step_radii[k, i]
                d_next = (P[k + 1, 0] - o[0])**2 + (P[k + 1, 1] - o[1])**2 - r_next**2
                d_now = (P[k, 0] - o[0])**2 + (P[k, 1] - o[1])**2 - r_now**2
                self.prog.AddConstraint(d_next - cfg.dcbf_alpha * W[k, i] * d_now >= 0.0)

    # ----- per-solve -------------------------------------------------------
    def reference_from(self, s0, p0, previous_plan: MpcPlan | None, hold_command):
        """Reference inputs, states and positions for linearisation / warm start.

        The previous plan's inputs shifted by one step (or ``hold_command``
        repeated) rolled out from the current state with exact kinematics.
        """
        N = self.config.horizon_steps
        if previous_plan is not None:
            inputs = np.concatenate([previous_plan.inputs[1:], previous_plan.inputs[-1:]])
            omega = np.concatenate([previous_plan.omega[1:], previous_plan.omega[-1:]])
        else:
            inputs = np.tile(np.asarray(hold_command, dtype=float), (N, 1))
            omega = np.ones((N, self.num_obstacles))
        states, positions = self.prediction.rollout(s0, p0, inputs)
        return inputs, states, positions, omega

    def solve(self, s0, p0, path_reference, previous_plan: MpcPlan | None = None,
              previous_command=None) -> MpcSolution:
        """Solve one MPC-DCBF problem.

        Args:
            s0: prediction state (see PredictionModel.initial_state).
            p0: current position [x, y] in W (m).
            path_reference: (N+1, 3) [x, y, yaw] per step; the last row is
                the terminal target.
            previous_plan: last successful plan (warm start), or None.
            previous_command: last command sent (for the rate cost and the
                cold-start reference); defaults to the nominal command.
        """
        start = time.perf_counter()
        cfg, pred = self.config, self.prediction
        N = cfg.horizon_steps
        s0 = np.asarray(s0, dtype=float)
        p0 = np.asarray(p0, dtype=float)
        reference = np.asarray(path_reference, dtype=float)
        if reference.shape != (N + 1, 3):
            raise ValueError(f"path_reference: expected shape {(N + 1, 3)}; "
                             f"received {reference.shape}")
        if s0.shape != (pred.num_states,):
            raise ValueError(f"s0: expected shape {(pred.num_states,)}; received {s0.shape}")
        previous_command = (self.nominal_command if previous_command is None
                            else np.asarray(previous_command, dtype=float))
        ref_inputs, ref_states, ref_positions, ref_omega = self.reference_from(
            s0, p0, previous_plan, previous_command)

        # Linear cost terms: path reference and the rate term on u_0.
        b = self._cost_linear_constant.copy()
        c = self._cost_constant
        for k in range(1, N + 1):
            b[self._iP[k]] += -2.0 * cfg.path_position_weight * reference[k, :2]
            c += cfg.path_position_weight * float(reference[k, :2] @ reference[k, :2])
            b[self._iYaw[k]] += -2.0 * cfg.path_yaw_weight * reference[k, 2]
            c += cfg.path_yaw_weight * reference[k, 2]**2
        dR = np.asarray(cfg.input_rate_weights)
        b[self._iU[0]] += -2.0 * dR * previous_command
        c += float(np.sum(dR * previous_command**2))
        self._cost.evaluator().UpdateCoefficients(b, c)
        self._terminal_constraint.evaluator().UpdateCoefficients(
            self._terminal_constraint.evaluator().GetDenseA(), -reference[N])

        # Initial condition and (convex only) trust region.
        ns = pred.num_states
        lower = -np.inf * np.ones((N + 1, ns + 2))
        upper = np.inf * np.ones((N + 1, ns + 2))
        lower[0, :ns] = upper[0, :ns] = s0
        lower[0, ns:] = upper[0, ns:] = p0
        if self._convex:
            r, r_yaw = cfg.trust_region, cfg.yaw_trust_region
            lower[1:, ns:] = ref_positions[1:] - r
            upper[1:, ns:] = ref_positions[1:] + r
            lower[1:, pred.yaw_index] = ref_states[1:, pred.yaw_index] - r_yaw
            upper[1:, pred.yaw_index] = ref_states[1:, pred.yaw_index] + r_yaw
        if self._convex and self._omega_bounds is not None:
            omega_lower = np.maximum(ref_omega - cfg.omega_trust_region, 0.0)
            omega_upper = ref_omega + cfg.omega_trust_region
            omega_lower[0], omega_upper[0] = 0.0, np.inf
            self._omega_bounds.evaluator().set_bounds(omega_lower.ravel(), omega_upper.ravel())
        self._state_bounds.evaluator().set_bounds(
            np.concatenate([lower[:, :ns].ravel(), lower[:, ns:].ravel()]),
            np.concatenate([upper[:, :ns].ravel(), upper[:, ns:].ravel()]))

        # Output bounds, widened where the reference rollout (the previous
        # plan from the current estimate) already lies outside them: a
        # walker whose measured state is out of bounds (a stepping sway, a
        # push) leaves the program feasible and is brought back, not dropped.
        ref_outputs = pred.outputs(ref_states[1:])
        self._output_bounds.evaluator().set_bounds(
            (np.minimum(np.asarray(cfg.output_lower), ref_outputs) - pred.output_offsets).ravel(),
            (np.maximum(np.asarray(cfg.output_upper), ref_outputs) - pred.output_offsets).ravel())

        rows, cols, vals, row_lower, row_upper = [], [], [], [], []
        row_count = 0
        if self._convex:
            row_count = self._kinematics_rows(ref_states, ref_positions, rows, cols, vals,
                                              row_lower, row_upper, row_count)
            row_count = self._dcbf_rows(p0, ref_positions, ref_omega, rows, cols, vals, row_lower,
                                        row_upper, row_count)
        row_count = self._arch_rows(s0, ref_inputs, ref_positions, rows, cols, vals, row_lower, row_upper,
                                    row_count)
        if row_count == 0:
            rows, cols, vals = [np.array([0])], [np.array([0])], [np.array([0.0])]
            row_lower, row_upper, row_count = [np.array([-np.inf])], [np.array([np.inf])], 1
        A = scipy.sparse.csc_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(row_count, self._num_variables))
        self._changing_constraint.evaluator().UpdateCoefficients(
            A, np.concatenate(row_lower), np.concatenate(row_upper))

        guess = np.zeros(self._num_variables)
        guess[self._iS] = ref_states
        guess[self._iP] = ref_positions
        guess[self._iU] = ref_inputs
        guess[self._iW] = ref_omega
        guess[self._iD] = np.concatenate([ref_positions[N], ref_states[N, -1:]]) - reference[N]
        solver_start = time.perf_counter()
        try:
            result = self._solver.Solve(self.prog, guess, self._options)
        except (RuntimeError, ValueError) as error:
            now = time.perf_counter()
            return MpcSolution(False, None, f"exception: {error}", self.config.solver,
                               now - start, now - solver_start, ref_positions)
        solver_time = time.perf_counter() - solver_start
        status = result.get_solution_result().name
        if not result.is_success():
            return MpcSolution(False, None, status, cfg.solver,
                               time.perf_counter() - start, solver_time, ref_positions)
        solution = result.GetSolution(self._z)
        if not np.all(np.isfinite(solution)):
            return MpcSolution(False, None, "non-finite solution", cfg.solver,
                               time.perf_counter() - start, solver_time, ref_positions)
        states = solution[self._iS]
        plan = MpcPlan(states=states, positions=solution[self._iP], inputs=solution[self._iU],
                       omega=solution[self._iW], delta=solution[self._iD],
                       outputs=pred.outputs(states))
        return MpcSolution(True, plan, status, cfg.solver, time.perf_counter() - start,
                           solver_time, ref_positions)

    def _kinematics_rows(self, ref_states, ref_positions, rows, cols, vals, lo, hi, row):
        """Midpoint kinematics linearised about the reference (2 N equality rows)."""
        pred, N, dt = self.prediction, self.config.horizon_steps, self.config.time_step
        Cv, cv = pred.C[:2], pred.output_offsets[:2]
        v = pred.outputs(ref_states)[:, :2]
        yaw = ref_states[:, pred.yaw_index]
        v_mid = 0.5 * (v[:-1] + v[1:])
        yaw_mid = 0.5 * (yaw[:-1] + yaw[1:])
        c, s = np.cos(yaw_mid), np.sin(yaw_mid)
        # f = R(yaw) v with v = Cv S + cv; df/dv = R, df/dyaw = [-vx s - vy c, vx c - vy s].
        g = np.stack([-v_mid[:, 0] * s - v_mid[:, 1] * c, v_mid[:, 0] * c - v_mid[:, 1] * s], 1)
        # Row (k, axis): P_{k+1} - P_k - 0.5 dt [R_k Cv (S_k + S_{k+1}) + g_k (yaw_k + yaw_{k+1})]
        #              = dt (R_k cv - g_k yaw_mid_k), vectorised over k.
        R = np.stack([np.stack([c, -s], 1), np.stack([s, c], 1)], 1)            # (N, 2, 2)
        cv_nz = [np.nonzero(Cv[j])[0] for j in range(2)]
        k = np.arange(N)
        for axis in range(2):
            row_index = row + axis * N + k
            col_blocks = [self._iP[k + 1, axis][:, None], self._iP[k, axis][:, None]]
            val_blocks = [np.ones((N, 1)), -np.ones((N, 1))]
            for j in range(2):
                coefficient = (-0.5 * dt * R[:, axis, j])[:, None] * Cv[j, cv_nz[j]][None, :]
                for step in (k, k + 1):
                    col_blocks.append(self._iS[step][:, cv_nz[j]])
                    val_blocks.append(coefficient)
            for step in (k, k + 1):
                col_blocks.append(self._iYaw[step][:, None])
                val_blocks.append((-0.5 * dt * g[:, axis])[:, None])
            block_cols = np.concatenate(col_blocks, axis=1)
            rows.append(np.repeat(row_index, block_cols.shape[1]))
            cols.append(block_cols.ravel())
            vals.append(np.concatenate(val_blocks, axis=1).ravel())
            rhs = dt * (R[:, axis] @ cv - g[:, axis] * yaw_mid)
            lo.append(rhs)
            hi.append(rhs)
        return row + 2 * N

    def _dcbf_rows(self, p0, ref_positions, ref_omega, rows, cols, vals, lo, hi, row):
        """Convex DCBF rows that imply d_i(p_{k+1}) >= omega_{k,i} alpha d_i(p_k) exactly.

        With Delta_k = p_k - p_ref_k (|Delta_k|_inf <= r) and
        |omega - omega_ref| <= r_omega (both enforced as bounds):
        d(p_k) = d_ref + g'Delta + |Delta|^2 <= d_ref + g'Delta + 2 r^2 and
        omega g'Delta <= omega_ref g'Delta + r_omega |g|_1 r, so

            L(p_{k+1}) >= alpha [omega (d_ref_k + 2 r^2) + omega_ref g_k'Delta_k
                                 + r_omega |g_k|_1 r]

        is linear and implies the DCBF, because L(p_{k+1}) <= d(p_{k+1}).
        At k = 0, p_0 is fixed and the row is L(p_1) >= alpha omega d(p_0).
        """
        cfg, N, no = self.config, self.config.horizon_steps, self.num_obstacles
        if no == 0:
            return row
        alpha, r, r_omega = cfg.dcbf_alpha, cfg.trust_region, cfg.omega_trust_region
        d_ref = barrier_values(ref_positions, self._centers, self._step_radii)  # (N+1, no)
        d_ref[0] = barrier_values(p0, self._centers, self._step_radii[0])
        gradient = 2.0 * (ref_positions[:, None, :] - self._centers)              # (N+1, no, 2)
        g_next = gradient[1:]                                                     # (N, no, 2)
        # Lower bound per (k, i), rows ordered k-major.
        lower = -d_ref[1:] + np.einsum("kij,kj->ki", g_next, ref_positions[1:])
        row_index = row + np.arange(N * no).reshape(N, no)
        p_next_x = np.broadcast_to(self._iP[1:, 0][:, None], (N, no))
        p_next_y = np.broadcast_to(self._iP[1:, 1][:, None], (N, no))
        # k = 0: p_0 is fixed, L(p_1) >= alpha omega_0 d(p_0).
        rows.append(np.repeat(row_index[0], 3))
        cols.append(np.stack([p_next_x[0], p_next_y[0], self._iW[0]], 1).ravel())
        vals.append(np.stack([g_next[0, :, 0], g_next[0, :, 1], -alpha * d_ref[0]], 1).ravel())
        if N > 1:
            g_now, w_ref = gradient[1:N], ref_omega[1:]                           # (N-1, no, .)
            rows.append(np.repeat(row_index[1:].ravel(), 5))
            cols.append(np.stack([p_next_x[1:], p_next_y[1:], self._iW[1:],
                                  np.broadcast_to(self._iP[1:N, 0][:, None], (N - 1, no)),
                                  np.broadcast_to(self._iP[1:N, 1][:, None], (N - 1, no))],
                                 2).ravel())
            vals.append(np.stack([g_next[1:, :, 0], g_next[1:, :, 1],
                                  -alpha * (d_ref[1:N] + 2.0 * r**2),
                                  -alpha * w_ref * g_now[..., 0], -alpha * w_ref * g_now[..., 1]],
                                 2).ravel())
            lower[1:] += (-alpha * w_ref * np.einsum("kij,kj->ki", g_now, ref_positions[1:N])
                          + alpha * r_omega * np.abs(g_now).sum(axis=2) * r)
        lo.append(lower.ravel())
        hi.append(np.full(N * no, np.inf))
        return row + N * no

    def _arch_rows(self, s0, ref_inputs, ref_positions, rows, cols, vals, lo, hi, row):
        """Per step and arch: a height limit near the footprint, else a separating line.

        The height limit (on the settled height, see the module docstring) is
        only imposed at steps the walker can reach it by (rollout with the
        lowest height command); earlier steps near the footprint get the
        separating line instead.
        """
        cfg, pred, N = self.config, self.prediction, self.config.horizon_steps
        if self.scenario.arches:
            lowest_inputs = ref_inputs.copy()
            lowest_inputs[:, 2] = cfg.input_lower[2]
            lowest_states, _ = pred.rollout(s0, ref_positions[0], lowest_inputs)
            lowest_heights = lowest_states @ pred.settled_height_row + pred.settled_height_offset
        radius = self.scenario.robot_radius
        cz = pred.settled_height_row
        cz_nz = np.nonzero(cz)[0]
        steps = np.arange(1, N + 1)
        for arch in self.scenario.arches:
            height_limit = arch.max_walking_height - cfg.arch_height_margin
            q, distance = _arch_footprint_projection(arch, ref_positions[1:])
            near = distance < radius + cfg.arch_approach_distance
            limited = near & (lowest_heights[1:] <= height_limit)
            # Steps too early to be low enough, with the reference inside the
            # footprint: nothing can be done (the row stays empty and unbounded).
            empty = near & ~limited & (distance <= radius)
            # Everywhere else: stay on the far side of the footprint's line.
            separated = ~limited & ~empty
            row_index = row + np.arange(N)
            k = steps[limited]
            rows.append(np.repeat(row_index[limited], cz_nz.size))
            cols.append(self._iS[k][:, cz_nz].ravel())
            vals.append(np.tile(cz[cz_nz], k.size))
            k = steps[separated]
            normal = (ref_positions[k] - q[separated]) / distance[separated, None]
            rows.append(np.repeat(row_index[separated], 2))
            cols.append(self._iP[k].ravel())
            vals.append(normal.ravel())
            row_lower = np.full(N, -np.inf)
            row_upper = np.full(N, np.inf)
            row_upper[limited] = height_limit - pred.settled_height_offset
            row_lower[separated] = np.einsum("kj,kj->k", normal, q[separated]) + radius
            lo.append(row_lower)
            hi.append(row_upper)
            row += N
        return row

    # ----- diagnostics -----------------------------------------------------
    def dcbf_residuals(self, plan: MpcPlan) -> np.ndarray:
        """d_i(p_{k+1}) - omega_{k,i} alpha d_i(p_k) along a plan, shape (N, num_obstacles)."""
        d = barrier_values(plan.positions, self._centers, self._step_radii)
        return d[1:] - plan.omega * self.config.dcbf_alpha * d[:-1]

    @property
    def obstacle_centers(self) -> np.ndarray:
        """(num_obstacles, 2) obstacle axes in W (m)."""
        return self._centers

    def barrier_values(self, positions) -> np.ndarray:
        """d_i at positions (..., 2) with this planner's inflated radii."""
        return barrier_values(positions, self._centers, self._inflated_radii)
