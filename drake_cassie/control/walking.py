"""A model-based walking controller ("expert") for Cassie.

::

    command [vx_d, vy_d, z_d, yaw_rate_d] --+
    cassie_state --------------------------+--> WalkingController --> motor_position_targets (10, rad)

It acts through exactly the learned policy's interface: every
``policy_period`` (default 0.03 s, 60 plant steps at 2 kHz) it sends 10
desired motor positions to the plant's joint PD; it reads the full
simulated state. Commands: heading-frame velocities vx_d, vy_d (m/s),
pelvis height z_d (m), yaw rate (rad/s). Commands outside
``COMMAND_BOX`` are **clipped** (a warning is logged once per channel);
non-finite commands raise ``ValueError``.

Design (after the ALIP foot placement of Gibson, Grizzle et al.,
arXiv:2008.10763, with SIMBICON-style stance regulation):

* time-based gait: single support ``single_support`` (0.3 s) then double
  support ``double_support`` (0.1 s) per step, legs alternating;
* foot placement from the angular momentum about the stance contact
  (ALIP): the end-of-stance state is predicted in closed form, double
  support is treated as coasting, and the next footstep is the one whose
  ALIP step ends with the momentum of the commanded velocity (plus the
  lateral momentum of a periodic gait of half-width ``half_step_width``);
  a measured speed feed-forward (``SPEED_FEEDFORWARD``, bilinear in the
  tracked vx and z) plus a sagittal speed integral remove the speed bias;
  the velocity planned for is the tracked command ``velocity_command_lead``
  (0.3 s) ahead on its slew toward the raw command;
* swing foot: lift-off point to footstep along a smooth horizontal path,
  apex ``swing_apex`` high, aimed 1 cm below the ground, footstep frozen
  after 75 % of the swing, sole yaw turning toward the commanded heading;
  the aim is moved by a measured landing model of the swing leg's
  overshoot (:func:`landing_aim`, ``LANDING_MODEL_SAGITTAL``) and short by
  the leg's averaged touchdown miss;
* the footstep's momentum target is the commanded velocity turned by the
  yaw-rate command over ``turn_velocity_lead`` (the velocity a step plans
  for is walked while the heading frame turns); the inner footstep may
  cross the predicted CoM's line by ``-centre_line_guard``;
* stance leg(s): inverse kinematics that places the pelvis level, at the
  commanded height, with a bounded heading correction, over the current
  stance foot; both legs in double support;
* stance foot motor: a servo that moves the sole a share
  (``sole_level_gain``) toward level each period, so the centre of
  pressure stays near the sole centre, the ALIP pivot;
* gravity feed-forward as a position offset tau / kp on the hip and knee
  motors, tau from the standing fixed point scaled by each leg's share of
  the weight (ramped in double support);
* heading: the desired heading integrates the yaw-rate command, held
  within ``heading_error_limit`` of the stance sole's heading; the stance
  hip yaw corrects a small share of the error (a stiff loop fights the
  pelvis yaw the swing leg induces) plus a yaw-rate feed-forward on the
  command plus a yaw-rate integral (the hip's PD lags the feed-forward,
  so without it the gait turns short of the command), the swing sole
  turns toward it;
* leg IK on the plant with the measured spring deflections
  (:mod:`drake_cassie.control.leg_kinematics`).
"""


import dataclasses
import logging
import time

import numpy as np
from scipy.interpolate import RectBivariateSpline
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from drake_cassie import names
from drake_cassie.robot import cassie_description as facts
from drake_cassie.control.command_shaping import (WALKING_SLEW_LIMITS, command_at_rest,
                                                  slew_limit_step)
from drake_cassie.control.leg_kinematics import IK_JOINTS, LegInverseKinematics, wrap_angle
from drake_cassie.robot.cassie_plant import CassieConfig, JointPdGains
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint, sole_center

GRAVITY = 9.81  # m/s^2

# Command range the controller is built for: (low, high) per channel.
COMMAND_BOX = np.array(names.WALKING_COMMAND_BOX)

_log = logging.getLogger(__name__)


def walking_pd_gains() -> dict[str, JointPdGains]:
    """Joint PD gains the walking controller (and the learned policy) act through.

    From a walking prototype at a 33 Hz position-target interface (reference
    notes): stiff enough to hold the stance, soft enough for that slow
    interface. Standing uses the plant's stiffer defaults.
    """
    return {
        "hip_roll": JointPdGains(500.0, 20.0),
        "hip_yaw": JointPdGains(500.0, 20.0),
        "hip_pitch": JointPdGains(440.0, 16.0),
        "knee": JointPdGains(480.0, 19.2),
        "foot": JointPdGains(250.0, 10.0),
    }


def walking_cassie_config(**overrides) -> CassieConfig:
    """The plant configuration for walking: the walking PD gains."""
    return CassieConfig(pd_gains=walking_pd_gains(), **overrides)


# The swing foot's landing, measured at fixed commands (z 0.9 m, vx -0.3 to
# 0.75 m/s, the default cubic swing path, touchdown_gain 0; see
# drake_cassie.experiments.footstep_accuracy): it lands -0.026 + 0.21 *
# travel (m) past its aim in the walking direction, travel being aim minus
# lift-off: 1.5 cm short stepping in place, 4.1 cm long at 0.5 m/s.
# Lateral misses are < 1 cm.
LANDING_MODEL_SAGITTAL = {"landing_offset": [-0.027, 0.0], "landing_ratio": [0.21, 0.0]}


# Speed feed-forward table (m/s; rows z 0.80, 0.85, 0.90, 0.95, 1.00 m,
# columns vx -0.5, -0.25, 0, 0.25, 0.5, 0.75, 1.0 m/s): 0.575 of the value
# the speed integral settles to at each fixed command with integral gain 1
# and no feed-forward (``python -m drake_cassie.experiments.footstep_accuracy
# --vx -0.5 -0.25 0 0.25 0.5 0.75 1.0 --height Z --duration 16 --settle 8``).
# Where that gait is irregular (z 1.0 m, vx -0.5 m/s) the entry is 0.575
# of -0.30 m/s instead.
# The share trades the speed's lag after a big change (the integral winds
# up the rest) against the lateral wobble a hard braking step stirs.
SPEED_FEEDFORWARD = [
    [-0.2737, -0.1598, -0.1115, -0.0471, 0.0368, 0.1886, 0.3876],
    [-0.2415, -0.1460, -0.1104, -0.0586, 0.0138, 0.1541, 0.3404],
    [-0.2162, -0.1380, -0.1115, -0.0644, -0.0046, 0.1323, 0.2990],
    [-0.1875, -0.1288, -0.1162, -0.0736, -0.0299, 0.0989, 0.2599],
    [-0.1725, -0.0966, -0.1081, -0.0885, -0.0759, 0.0299, 0.1690]]


def landing_aim(lift_off_xy, footstep_xy, R_HW, offset, ratio, limit):
    """Aim point (m, world xy) whose landing, under the landing model, is the footstep.

    The model, per axis of the planning (heading) frame ``R_HW`` (2 x 2,
    world to heading): ``landed - aim = offset + ratio * (aim - lift_off)``.
    Inverted: ``aim - lift_off = (footstep - lift_off - offset) / (1 + ratio)``;
    the shift from the footstep is clipped to ``limit`` (m) per axis.
    """
    lift_off_xy = np.asarray(lift_off_xy, dtype=float)
    travel = R_HW @ (np.asarray(footstep_xy, dtype=float) - lift_off_xy)
    shift = travel - (travel - np.asarray(offset, dtype=float)) / (1.0 + np.asarray(ratio))
    return lift_off_xy + R_HW.T @ (travel - np.clip(shift, -limit, limit))


@dataclasses.dataclass
class WalkingControllerConfig:
    """Timing (s), geometry (m) and gains of the walking controller."""

    policy_period: float = 0.03
    single_support: float = 0.30
    double_support: float = 0.10
    half_step_width: float = 0.15
    # Closest the footstep comes to the predicted CoM on the stepping leg's
    # side (m; negative: it may cross by that much, so a lateral-velocity
    # error is caught before the next outer step passes the hip-roll limit).
    centre_line_guard: float = -0.03
    max_step: float = 0.5
    swing_apex: float = 0.10
    sagittal_feedback_scale: float = 0.75
    stance_lookahead: float = 0.03  # s
    swing_lookahead: float = 0.015  # s, swing target evaluated this far ahead
    # Share of the sole's tilt the stance foot motor corrects each period:
    # 1 holds the sole flat (an ankle that resists the pendulum), lower
    # values let the centre of pressure stay nearer the sole centre.
    sole_level_gain: float = 0.5
    sagittal_speed_gain: float = 1.0  # L_des = m H (gain * vx_d + speed integral)
    lateral_speed_gain: float = 1.0  # L_des = m H (gain * vy_d) + periodic lateral momentum
    # Slew-rate limits on the command the gait tracks: vx, vy (m/s^2),
    # z (m/s), yaw rate (rad/s^2).
    command_slew_limits: list[float] = dataclasses.field(
        default_factory=lambda: list(WALKING_SLEW_LIMITS))
    lateral_feedback_scale: float = 1.0
    # s, per heading-frame axis (vx, vy): the footstep's momentum target is
    # the tracked command this far ahead, still slewing toward the raw
    # command (a step's momentum is reached a step or two later, so the
    # walked speed lags the tracked command).
    velocity_command_lead: list[float] = dataclasses.field(default_factory=lambda: [0.3, 0.0])
    swing_end_depth: float = 0.01
    footstep_freeze: float = 0.75
    # Speed feed-forward (m/s) added to the footstep's sagittal momentum
    # target, bilinear in the tracked (vx_d, z_d) over the grid
    # speed_feedforward_vx x speed_feedforward_z (rows: heights): what the
    # speed integral settles to at fixed commands, so a new speed is not
    # reached by winding the integral up (it then corrects the residual).
    # Measured with ``python -m drake_cassie.experiments.footstep_accuracy``;
    # an empty table turns it off.
    speed_feedforward_vx: list[float] = dataclasses.field(
        default_factory=lambda: [-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0])
    speed_feedforward_z: list[float] = dataclasses.field(
        default_factory=lambda: [0.80, 0.85, 0.90, 0.95, 1.00])
    speed_feedforward: list[list[float]] = dataclasses.field(
        default_factory=lambda: [list(row) for row in SPEED_FEEDFORWARD])
    speed_integral_gain: float = 0.2  # 1/s, sagittal speed-error integration rate
    speed_integral_limit: float = 1.0  # m/s
    # Integrate the speed error while the tracked vx is still slewing to a
    # new command (False: only once it has reached it -- conditional
    # integration, so a ramp's lag does not wind up an overshoot, at the
    # cost of reaching the new speed later).
    speed_integral_during_slew: bool = True
    # Landing model of the swing foot (see landing_aim): it lands
    # offset + ratio * travel past its aim, per heading-frame axis
    # (sagittal, lateral; m and -); zeros turn it off. Measured with
    # ``python -m drake_cassie.experiments.footstep_accuracy``:
    # LANDING_MODEL_SAGITTAL.
    landing_offset: list[float] = dataclasses.field(
        default_factory=lambda: list(LANDING_MODEL_SAGITTAL["landing_offset"]))
    landing_ratio: list[float] = dataclasses.field(
        default_factory=lambda: list(LANDING_MODEL_SAGITTAL["landing_ratio"]))
    landing_correction_limit: float = 0.06  # m, largest aim shift per axis
    # Touchdown correction: the swing foot lands past its footstep (leg
    # momentum, the pelvis carrying the foot while a target is held; about
    # 7 cm at 0.5 m/s). The miss of the planned footstep, measured
    # touchdown_probe s into double support in the heading frame, is
    # averaged per leg (weight touchdown_gain per step, at most
    # touchdown_limit m) and the swing leg aims that much short. As the aim
    # moves, the average settles near half the overshoot: a partial
    # correction.
    touchdown_gain: float = 0.1
    touchdown_probe: float = 0.03  # s
    touchdown_limit: float = 0.04  # m
    # Stance-hip heading loop (rad of pelvis-yaw target per rad of heading
    # error): a weak one, as a stiff loop fights the pelvis yaw the swing
    # leg induces and spins the stance foot.
    heading_correction_gain: float = 0.05
    heading_correction_limit: float = 0.1  # rad
    yaw_rate_lead: float = 0.03  # s, pelvis-yaw target leads by yaw_rate_d * this
    # s: the footstep's momentum target is the commanded velocity in the
    # heading frame this far ahead (turned by yaw_rate_d * this), so a
    # turning gait does not drift sideways from the heading it lags.
    turn_velocity_lead: float = 0.36
    yaw_rate_damping: float = 0.0  # rad of pelvis-yaw target per rad/s of yaw rate
    # Yaw-rate integral (1/s): the yaw-rate feed-forward acts on
    # yaw_rate_d + I, I integrating gain * (yaw_rate_d - pelvis yaw rate),
    # within +-yaw_rate_integral_limit (rad/s). Without it the stance hip's
    # PD lags its one-period lead and the gait turns short of the command.
    yaw_rate_integral_gain: float = 1.0
    yaw_rate_integral_limit: float = 0.6  # rad/s
    heading_error_limit: float = 0.15  # rad, desired heading kept this close to the pelvis
    swing_yaw_limit: float = 0.2  # rad, sole heading target relative to pelvis
    swing_yaw_lead: float = 0.2  # s, the swing sole turns to the desired heading this far ahead
    fixed_point_heights: list[float] = dataclasses.field(
        default_factory=lambda: [0.80, 0.85, 0.90, 0.95, 1.00])
    launch_time: float = 0.4  # s of double support before the first step
    launch_shift: float = 0.05  # m, CoM moved toward the first stance foot
    com_correction_gain: float = 1.0
    com_correction_damping: float = 0.2  # s
    com_correction_limit: float = 0.05  # m


class WalkingMemory:
    """Layout of the controller's memory, a discrete state vector of ``size`` floats.

    Each name is an index (a scalar entry) or a slice; per-leg entries are
    (left, right) pairs of slices. Positions are in the world frame W.
    """

    started = 0  # 0.0 until the first tick has initialised the memory, then 1.0
    step = 1  # index of the current step (see step_timing; -1 before the first)
    lift_off = slice(2, 5)  # m, p_W of the swing sole centre when it left the ground
    footstep = slice(5, 8)  # m, p_W of the ALIP footstep (z: the lift-off height)
    heading = 8  # rad, desired heading (yaw in W)
    speed_integral = 9  # m/s, integral of the sagittal (heading-frame x) speed error
    leg_angles = (slice(10, 16), slice(16, 22))  # rad, last IK solution, IK_JOINTS order
    tracked_command = slice(22, 26)  # slew-limited [vx_d, vy_d, z_d, yaw_rate_d]
    touchdown_miss = (slice(26, 28), slice(28, 30))  # m, averaged miss, heading-frame xy
    touchdown_step = 30  # step whose touchdown miss was last averaged in
    yaw_rate_integral = 31  # rad/s, integral of the yaw-rate error
    size = 32


@dataclasses.dataclass(frozen=True)
class _Measurement:
    """The plant state one tick plans from, expressed in the world frame W."""

    q: np.ndarray  # plant positions
    X_WP: RigidTransform  # pelvis pose
    yaw: float  # rad, pelvis yaw
    yaw_rate: float  # rad/s, pelvis yaw rate
    p_WCm: np.ndarray  # m, centre of mass (3,)
    v_WCm: np.ndarray  # m/s, centre-of-mass velocity (3,)
    p_WSole: list[np.ndarray]  # m, sole centres (left, right), each (3,)
    sole_yaw: list[float]  # rad, sole headings, heel to toe (left, right)


@dataclasses.dataclass(frozen=True)
class _GaitTiming:
    """Where one tick falls in the time-based gait (times in s)."""

    since_launch: float  # time since the end of the launch (negative while launching)
    step: int  # step index (negative while launching)
    time_in_step: float
    stance: int  # 0: left stance, 1: right stance
    swing: int
    launching: bool
    single_support: bool


def _world_to_heading(heading: float) -> np.ndarray:
    """Rotation R_HW (3 x 3) from world W to the heading frame H of yaw ``heading`` (rad)."""
    c, s = np.cos(heading), np.sin(heading)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


class WalkingController(LeafSystem):
    def __init__(self, plant: MultibodyPlant, config: WalkingControllerConfig | None = None):
        super().__init__()
        self._config = cfg = config or WalkingControllerConfig()
        if cfg.policy_period <= 0:
            raise ValueError(f"policy_period must be positive; got {cfg.policy_period}")
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._mass = plant.CalcTotalMass(self._context)
        self._pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._pelvis_z_index = self._pelvis.floating_positions_start() + 6
        self._feet = [plant.GetBodyByName(f) for f in names.FOOT_BODIES]
        self._sole_center = sole_center()
        self._sole_direction = np.subtract(facts.FOOT_SOLE_TOE, facts.FOOT_SOLE_HEEL)
        self._ik = [LegInverseKinematics(plant, side) for side in names.SIDES]
        self._spring_q = [[plant.GetJointByName(names.leg_name(s, j)).position_start()
                           for j in ("shin", "heel_spring")] for s in names.SIDES]
        self._motor_of_ik = [IK_JOINTS.index(j) for j in names.LEG_MOTOR_JOINTS]
        self._foot_motor_index = [names.MOTOR_JOINTS.index(names.leg_name(s, "foot"))
                                  for s in names.SIDES]
        self._kp = np.array([plant.GetJointActuatorByName(a).get_controller_gains().p
                             for a in names.ACTUATORS])

        fps = [SolveStandingFixedPoint(plant, h) for h in cfg.fixed_point_heights]
        self._fp_heights = np.asarray(cfg.fixed_point_heights)
        self._fp_torques = np.array([fp.motor_torques for fp in fps])
        self._speed_feedforward = None
        if cfg.speed_feedforward:
            table = np.asarray(cfg.speed_feedforward, dtype=float)
            grid = (np.asarray(cfg.speed_feedforward_z, dtype=float),
                    np.asarray(cfg.speed_feedforward_vx, dtype=float))
            if table.shape != (grid[0].size, grid[1].size) or not np.all(np.isfinite(table)):
                raise ValueError(f"speed_feedforward must be finite, {grid[0].size} heights x "
                                 f"{grid[1].size} speeds; got shape {table.shape}")
            # Bilinear (degree-1 spline): the same values as a regular-grid
            # linear interpolator at a fifteenth of its per-call cost.
            self._speed_feedforward = (RectBivariateSpline(*grid, table, kx=1, ky=1), grid)
        self._warned = set()
        # Wall time spent in the periodic update (s) and calls, for benchmarks.
        self.update_wall_time = 0.0
        self.update_count = 0
        nx = plant.num_positions() + plant.num_velocities()
        self._state_port = self.DeclareVectorInputPort("cassie_state", nx)
        self._command_port = self.DeclareVectorInputPort("command", 4)
        default_targets = fps[2].motor_positions(plant)
        self._targets = self.DeclareDiscreteState(default_targets)
        # What the gait carries from tick to tick: see WalkingMemory.
        self._memory = self.DeclareDiscreteState(np.zeros(WalkingMemory.size))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=cfg.policy_period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareStateOutputPort("motor_position_targets", self._targets)

    def tracked_command(self, context) -> np.ndarray:
        """The slew-limited command the gait tracked at the last tick (4; command units)."""
        memory = context.get_discrete_state(self._memory).value()
        return memory[WalkingMemory.tracked_command].copy()

    @property
    def config(self) -> WalkingControllerConfig:
        return self._config

    def swing_plan(self, context) -> dict:
        """The current step's swing plan at the last tick (world frame, m).

        ``step`` (index since launch; -1 before), ``lift_off`` (3, sole centre
        where the swing foot left the ground), ``footstep`` (3, the ALIP
        footstep, frozen late in the swing), ``speed_integral`` (m/s).
        """
        memory = context.get_discrete_state(self._memory).value()
        return {"step": int(memory[WalkingMemory.step]),
                "lift_off": memory[WalkingMemory.lift_off].copy(),
                "footstep": memory[WalkingMemory.footstep].copy(),
                "speed_integral": float(memory[WalkingMemory.speed_integral])}

    def step_timing(self, time: float) -> tuple[int, float]:
        """Step index and time into the step (s) at ``time`` (s); index < 0 while launching."""
        cfg = self._config
        t = time - cfg.launch_time
        period = cfg.single_support + cfg.double_support
        step = int(np.floor(t / period))
        return step, t - step * period

    def sole_centres(self, plant_context) -> list[np.ndarray]:
        """World positions (m) of the left and right sole centres."""
        return [self._plant.EvalBodyPoseInWorld(plant_context, f).multiply(self._sole_center)
                for f in self._feet]

    # ----- helpers -------------------------------------------------------
    def clip_command(self, command) -> np.ndarray:
        command = np.asarray(command, dtype=float)
        if command.shape != (4,) or not np.all(np.isfinite(command)):
            raise ValueError(f"WalkingController: command must be 4 finite numbers "
                             f"[vx_d, vy_d, z_d, yaw_rate_d]; got {command}")
        clipped = np.clip(command, COMMAND_BOX[:, 0], COMMAND_BOX[:, 1])
        for i in np.flatnonzero(clipped != command):
            if i not in self._warned:
                self._warned.add(i)
                _log.warning("command %s = %.3f outside [%.2f, %.2f]: clipped",
                             names.COMMAND_CHANNELS[i], command[i], *COMMAND_BOX[i])
        return clipped

    def _stance_torques(self, height: float) -> np.ndarray:
        """Joint-side torques of one leg holding the full weight at rest (both legs' rows)."""
        return 2.0 * np.array([np.interp(height, self._fp_heights, c)
                               for c in self._fp_torques.T])

    def speed_feedforward(self, vx_d: float, z_d: float) -> float:
        """Sagittal speed feed-forward (m/s) at the tracked speed vx_d (m/s) and height z_d (m)."""
        if self._speed_feedforward is None:
            return 0.0
        interpolate, (heights, speeds) = self._speed_feedforward
        return float(interpolate(min(max(z_d, heights[0]), heights[-1]),
                                 min(max(vx_d, speeds[0]), speeds[-1]), grid=False))

    def _alip(self, x0, L0, t, H, omega):
        c, s = np.cosh(omega * t), np.sinh(omega * t)
        mHw = self._mass * H * omega
        return c * x0 + s / mHw * L0, mHw * s * x0 + c * L0

    # ----- update --------------------------------------------------------
    def _update(self, context, discrete_state):
        start = time.perf_counter()
        self._compute_targets(context, discrete_state)
        self.update_count += 1
        self.update_wall_time += time.perf_counter() - start

    def _compute_targets(self, context, discrete_state):
        """One tick: measure, update the memory, plan, and set the motor targets (rad)."""
        cfg = self._config
        measured = self._measure(self._state_port.Eval(context))
        command = self.clip_command(self._command_port.Eval(context))
        memory = context.get_discrete_state(self._memory).value().copy()
        starting = memory[WalkingMemory.started] == 0.0
        tracked = self._track_command(memory, command, starting,
                                      measured.q[self._pelvis_z_index])
        vx_d, _, z_d, yaw_rate_d = tracked
        if starting:
            self._initialise_memory(memory, measured)
        timing = self._gait_timing(context.get_time())
        self._record_lift_off(memory, timing, measured)

        psi_d = self._desired_heading(memory, yaw_rate_d, timing, measured)
        R_HW = _world_to_heading(psi_d)  # plan in the frame of the desired heading
        self._integrate_speed_error(memory, vx_d, command[0], R_HW @ measured.v_WCm)
        self._update_touchdown_miss(memory, timing, measured, R_HW)
        share, pelvis_xy = self._support_shares(timing, measured, R_HW)
        self._integrate_yaw_rate_error(memory, yaw_rate_d, measured.yaw_rate, timing.launching)
        X_WP_desired = self._stance_pelvis_pose(memory, pelvis_xy, z_d, psi_d, yaw_rate_d,
                                                measured)

        angles = [memory[leg].copy() for leg in WalkingMemory.leg_angles]
        legs_on_ground = [timing.stance] if timing.single_support else [0, 1]
        self._stance_leg_angles(angles, legs_on_ground, X_WP_desired, measured)
        if timing.single_support:
            footstep_W = self._alip_footstep(memory, tracked, command, timing, measured, R_HW)
            if timing.time_in_step / cfg.single_support < cfg.footstep_freeze:
                memory[WalkingMemory.footstep][:2] = footstep_W
            target_W = self._swing_foot_target(memory, timing, R_HW)
            angles[timing.swing] = self._swing_leg_angles(
                target_W, psi_d, yaw_rate_d, angles[timing.swing], timing.swing, measured)
        memory[WalkingMemory.leg_angles[0]], memory[WalkingMemory.leg_angles[1]] = angles

        targets = self._motor_targets(angles, share, z_d)
        discrete_state.get_mutable_vector(self._memory).SetFromVector(memory)
        discrete_state.get_mutable_vector(self._targets).SetFromVector(targets)

    # ----- stages of a tick ------------------------------------------------
    def _measure(self, x) -> _Measurement:
        """Pelvis, CoM and sole centres (world frame; m, rad, m/s, rad/s) of plant state x."""
        plant, ctx = self._plant, self._context
        plant.SetPositionsAndVelocities(ctx, x)
        X_WP = plant.EvalBodyPoseInWorld(ctx, self._pelvis)
        p_WSole, sole_yaw = [], []
        for foot in self._feet:
            X_WF = plant.EvalBodyPoseInWorld(ctx, foot)
            p_WSole.append(X_WF.multiply(self._sole_center))
            d = X_WF.rotation().matrix() @ self._sole_direction
            sole_yaw.append(float(np.arctan2(d[1], d[0])))
        return _Measurement(
            q=x[:plant.num_positions()], X_WP=X_WP,
            yaw=RollPitchYaw(X_WP.rotation()).yaw_angle(),
            yaw_rate=plant.EvalBodySpatialVelocityInWorld(ctx, self._pelvis).rotational()[2],
            p_WCm=plant.CalcCenterOfMassPositionInWorld(ctx),
            v_WCm=plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx),
            p_WSole=p_WSole, sole_yaw=sole_yaw)

    def _gait_timing(self, time: float) -> _GaitTiming:
        """Step, time into it (s) and support phase at ``time`` (s)."""
        cfg = self._config
        since_launch = time - cfg.launch_time
        launching = since_launch < 0.0
        step, time_in_step = self.step_timing(time)
        stance = step % 2
        return _GaitTiming(since_launch=since_launch, step=step, time_in_step=time_in_step,
                           stance=stance, swing=1 - stance, launching=launching,
                           single_support=time_in_step < cfg.single_support and not launching)

    def _track_command(self, memory, command, starting: bool, pelvis_z: float) -> np.ndarray:
        """Slew-limited command [vx_d, vy_d (m/s, heading frame), z_d (m), yaw_rate_d (rad/s)].

        The first tick starts it at rest at the pelvis height ``pelvis_z`` (m).
        """
        cfg = self._config
        tracked = WalkingMemory.tracked_command
        if starting:
            memory[tracked] = command_at_rest(pelvis_z)
        memory[tracked] = slew_limit_step(memory[tracked], command, cfg.command_slew_limits,
                                          cfg.policy_period)
        return memory[tracked].copy()

    def _initialise_memory(self, memory, measured: _Measurement) -> None:
        """First tick: no step yet, desired heading = pelvis yaw (rad), IK seeds = measured legs."""
        memory[WalkingMemory.started] = 1.0
        memory[WalkingMemory.step] = -1.0
        memory[WalkingMemory.heading] = measured.yaw
        for side in range(2):
            memory[WalkingMemory.leg_angles[side]] = measured.q[self._ik[side].position_indices]

    def _record_lift_off(self, memory, timing: _GaitTiming, measured: _Measurement) -> None:
        """At a new step, store its index and the swing sole centre (m, world) as lift-off
        point and first footstep."""
        if timing.step != int(memory[WalkingMemory.step]):
            memory[WalkingMemory.step] = timing.step
            memory[WalkingMemory.lift_off] = measured.p_WSole[timing.swing]
            memory[WalkingMemory.footstep] = measured.p_WSole[timing.swing]

    def _desired_heading(self, memory, yaw_rate_d, timing: _GaitTiming,
                         measured: _Measurement) -> float:
        """Desired heading (rad, world yaw): integrates yaw_rate_d (rad/s), held near the soles."""
        cfg = self._config
        # It is held within heading_error_limit of the stance sole's heading
        # (the pelvis yaw swings within each step, a planted foot does not),
        # so a robot that turns slower than commanded does not wind up an error.
        sole_yaw = measured.sole_yaw
        if timing.launching:
            reference_yaw = wrap_angle(sole_yaw[0] + 0.5 * wrap_angle(sole_yaw[1] - sole_yaw[0]))
        else:
            reference_yaw = sole_yaw[timing.stance]
        psi_d = wrap_angle(memory[WalkingMemory.heading] + yaw_rate_d * cfg.policy_period)
        psi_d = wrap_angle(reference_yaw + np.clip(wrap_angle(psi_d - reference_yaw),
                                                   -cfg.heading_error_limit,
                                                   cfg.heading_error_limit))
        memory[WalkingMemory.heading] = psi_d
        return psi_d

    def _integrate_speed_error(self, memory, vx_d, vx_command, v_WCm_H) -> None:
        """Integrate the sagittal speed error vx_d - v_WCm_H[0] (m/s, heading frame), clipped."""
        cfg = self._config
        if cfg.speed_integral_during_slew or abs(vx_d - vx_command) < 1e-9:
            integral = WalkingMemory.speed_integral
            memory[integral] = np.clip(memory[integral] + cfg.speed_integral_gain
                                       * (vx_d - v_WCm_H[0]) * cfg.policy_period,
                                       -cfg.speed_integral_limit, cfg.speed_integral_limit)

    def _update_touchdown_miss(self, memory, timing: _GaitTiming, measured: _Measurement,
                               R_HW) -> None:
        """Once per step, touchdown_probe s into double support: average the landed swing
        sole's miss of its footstep (m, heading-frame xy) into that leg's touchdown miss."""
        cfg = self._config
        if (not timing.launching and timing.step > 0
                and memory[WalkingMemory.touchdown_step] != timing.step
                and timing.time_in_step >= cfg.single_support + cfg.touchdown_probe):
            memory[WalkingMemory.touchdown_step] = timing.step
            swing = timing.swing
            miss = R_HW[:2, :2] @ (measured.p_WSole[swing][:2]
                                   - memory[WalkingMemory.footstep][:2])
            leg_miss = WalkingMemory.touchdown_miss[swing]
            average = memory[leg_miss]
            memory[leg_miss] = np.clip(average + cfg.touchdown_gain * (miss - average),
                                       -cfg.touchdown_limit, cfg.touchdown_limit)

    def _support_shares(self, timing: _GaitTiming, measured: _Measurement, R_HW):
        """Each leg's share of the weight (left, right; -) and the stance IK's pelvis xy (m, world).

        Launch: both legs, the pelvis moving the CoM toward the first stance
        foot; single support: the stance leg; double support: ramped from
        the stance to the swing leg.
        """
        cfg = self._config
        soles, com, com_v = measured.p_WSole, measured.p_WCm, measured.v_WCm
        # The targets hold for a whole period: aim the stance legs at where
        # the pelvis will be, or the position-only PD brakes the walk.
        pelvis_xy = measured.X_WP.translation()[:2] + cfg.stance_lookahead * com_v[:2]
        stance, swing = timing.stance, timing.swing
        if timing.launching:
            # Double support: CoM over the feet, then shifted toward the
            # first stance (left) foot so the first step starts with the
            # lateral momentum of a periodic gait.
            share = np.array([0.5, 0.5])
            ramp = min(1.0, max(0.0, 1.0 + timing.since_launch / cfg.launch_time))
            lateral = R_HW[:2, :2].T @ np.array([0.0, cfg.launch_shift * ramp])
            target = 0.5 * (soles[0][:2] + soles[1][:2]) + lateral
            correction = (cfg.com_correction_gain * (target - com[:2])
                          - cfg.com_correction_damping * com_v[:2])
            pelvis_xy += np.clip(correction, -cfg.com_correction_limit,
                                 cfg.com_correction_limit)
        elif timing.single_support:
            share = np.zeros(2)
            share[stance] = 1.0
        else:
            r = (timing.time_in_step - cfg.single_support) / cfg.double_support
            share = np.zeros(2)
            share[stance], share[swing] = 1.0 - r, r
        return share, pelvis_xy

    def _integrate_yaw_rate_error(self, memory, yaw_rate_d, yaw_rate, launching: bool) -> None:
        """Integrate the pelvis yaw-rate error yaw_rate_d - yaw_rate (rad/s), clipped; not
        while launching."""
        cfg = self._config
        if cfg.yaw_rate_integral_gain and not launching:
            integral = WalkingMemory.yaw_rate_integral
            memory[integral] = np.clip(memory[integral] + cfg.yaw_rate_integral_gain
                                       * (yaw_rate_d - yaw_rate) * cfg.policy_period,
                                       -cfg.yaw_rate_integral_limit,
                                       cfg.yaw_rate_integral_limit)

    def _stance_pelvis_pose(self, memory, pelvis_xy, z_d, psi_d, yaw_rate_d,
                            measured: _Measurement) -> RigidTransform:
        """Pelvis pose X_WP the stance IK places: level, at height z_d (m), at pelvis_xy (m),
        its yaw the measured one plus a bounded heading correction and yaw-rate feed-forward."""
        cfg = self._config
        yaw = measured.yaw
        heading_fix = np.clip(cfg.heading_correction_gain * wrap_angle(psi_d - yaw)
                              + cfg.yaw_rate_lead
                              * (yaw_rate_d + memory[WalkingMemory.yaw_rate_integral])
                              - cfg.yaw_rate_damping * (measured.yaw_rate - yaw_rate_d),
                              -cfg.heading_correction_limit, cfg.heading_correction_limit)
        return RigidTransform(RollPitchYaw(0.0, 0.0, yaw + heading_fix),
                              [pelvis_xy[0], pelvis_xy[1], z_d])

    def _stance_leg_angles(self, angles, legs_on_ground, X_WP_desired,
                           measured: _Measurement) -> None:
        """Set angles[side] (rad, IK_JOINTS order) of each leg on the ground: its sole stays
        where it is under the pelvis pose X_WP_desired; the foot motor levels the sole."""
        cfg = self._config
        q = measured.q
        for side in legs_on_ground:
            ik = self._ik[side]
            ik.set_pelvis_and_springs(X_WP_desired, q[self._spring_q[side]])
            angles[side] = ik.solve(measured.p_WSole[side], measured.sole_yaw[side],
                                    angles[side]).angles
            # Keep the sole flat on the ground: level it for the measured
            # configuration rather than the desired pelvis pose.
            ik.set_pelvis_and_springs(measured.X_WP, q[self._spring_q[side]])
            leg = q[ik.position_indices]
            foot = IK_JOINTS.index("foot")
            angles[side][foot] = leg[foot] + cfg.sole_level_gain * (
                ik.level_sole_foot_angle(leg) - leg[foot])

    def _alip_footstep(self, memory, tracked, command, timing: _GaitTiming,
                       measured: _Measurement, R_HW) -> np.ndarray:
        """ALIP footstep (m, world xy) of the swing leg, planned in the heading frame H.

        The CoM state relative to the stance contact is predicted to the end
        of the step (single support in closed form, double support as
        coasting); the footstep is where the next stance ends with the
        momentum target (:meth:`_momentum_target`).
        """
        cfg = self._config
        stance, swing = timing.stance, timing.swing
        com = measured.p_WCm
        contact = np.array([measured.p_WSole[stance][0], measured.p_WSole[stance][1], 0.0])
        H = max(com[2], 0.5)
        omega = np.sqrt(GRAVITY / H)
        x_H = R_HW @ (com - contact)
        L_W = self._plant.CalcSpatialMomentumInWorldAboutPoint(self._context,
                                                               contact).rotational()
        L_H = R_HW @ L_W
        # Sagittal (s) and lateral (l) ALIP states: CoM offset (m), momentum about the contact.
        t_rest = cfg.single_support - timing.time_in_step
        xs, Ls = self._alip(x_H[0], L_H[1], t_rest, H, omega)
        xl, Ll = self._alip(x_H[1], -L_H[0], t_rest, H, omega)
        mH = self._mass * H
        # Double support as coasting at the predicted velocity.
        xs += Ls / mH * cfg.double_support
        xl += Ll / mH * cfg.double_support
        Tss = cfg.single_support
        ch, sh = np.cosh(omega * Tss), np.sinh(omega * Tss)
        periodic = mH * cfg.half_step_width * omega * sh / (1.0 + ch)
        # Next stance is the swing leg: at the end of a left stance the
        # CoM moves right (lateral momentum below the commanded one).
        Ls_des, Ll_commanded = self._momentum_target(memory, tracked, command, mH)
        Ll_des = Ll_commanded + (-periodic if swing == 0 else periodic)
        # x0: CoM relative to the new foot at the start of its stance:
        # the periodic-gait value plus feedback on the predicted momentum
        # error (scale 1 would be ALIP deadbeat).
        beta_s, beta_l = cfg.sagittal_feedback_scale, cfg.lateral_feedback_scale
        x0s = (Ls_des * (1 - ch) - beta_s * ch * (Ls - Ls_des)) / (mH * omega * sh)
        x0l = (Ll_des * (1 - ch) - beta_l * ch * (Ll - Ll_des)) / (mH * omega * sh)
        step_s, step_l = -x0s, -x0l
        # Footstep relative to the predicted CoM: keep off the centre line.
        side_sign = 1.0 if swing == 0 else -1.0
        step_l = side_sign * max(side_sign * step_l, cfg.centre_line_guard)
        offset = np.array([step_s, step_l])
        norm = np.linalg.norm(offset)
        if norm > cfg.max_step:
            offset *= cfg.max_step / norm
        footstep_H = np.array([xs + offset[0], xl + offset[1]])
        return contact[:2] + R_HW[:2, :2].T @ footstep_H

    def _momentum_target(self, memory, tracked, command, mH) -> tuple[float, float]:
        """Commanded ALIP momenta (sagittal, lateral; kg*m^2/s, heading frame): m H times the
        velocity planned for, without the periodic gait's lateral momentum.

        The velocity planned for is the tracked command velocity_command_lead
        ahead on its slew, turned by yaw_rate_d * turn_velocity_lead; the
        sagittal one adds the speed feed-forward and the speed integral.
        """
        cfg = self._config
        vx_d, vy_d, z_d, yaw_rate_d = tracked
        lead = np.asarray(cfg.velocity_command_lead) * np.asarray(cfg.command_slew_limits[:2])
        v_plan = np.array([vx_d, vy_d]) + np.clip(command[:2] - [vx_d, vy_d], -lead, lead)
        v_des = np.array([cfg.sagittal_speed_gain * v_plan[0],
                          cfg.lateral_speed_gain * v_plan[1]])
        if cfg.turn_velocity_lead:
            turn = yaw_rate_d * cfg.turn_velocity_lead
            v_des = np.array([[np.cos(turn), -np.sin(turn)],
                              [np.sin(turn), np.cos(turn)]]) @ v_des
        Ls_des = mH * (v_des[0] + self.speed_feedforward(v_plan[0], z_d)
                       + memory[WalkingMemory.speed_integral])
        return Ls_des, mH * v_des[1]

    def _swing_foot_target(self, memory, timing: _GaitTiming, R_HW) -> np.ndarray:
        """Swing sole-centre target (m, world), swing_lookahead s ahead on its path.

        A smooth horizontal path from the lift-off point to the landing aim
        (the footstep moved by the landing model and short by the leg's
        touchdown miss) and a vertical profile over an apex to just below
        the ground.
        """
        cfg = self._config
        phase = min(1.0, (timing.time_in_step + cfg.swing_lookahead) / cfg.single_support)
        blend = phase * phase * (3.0 - 2.0 * phase)
        lift_off = memory[WalkingMemory.lift_off]
        footstep = memory[WalkingMemory.footstep].copy()
        if np.any(cfg.landing_offset) or np.any(cfg.landing_ratio):
            footstep[:2] = landing_aim(lift_off[:2], footstep[:2], R_HW[:2, :2],
                                       cfg.landing_offset, cfg.landing_ratio,
                                       cfg.landing_correction_limit)
        footstep[:2] -= R_HW[:2, :2].T @ memory[WalkingMemory.touchdown_miss[timing.swing]]
        ground_z = facts.FOOT_SOLE_RADIUS  # sole centre height on the ground
        target = np.empty(3)
        target[:2] = (1 - blend) * lift_off[:2] + blend * footstep[:2]
        z_end = ground_z - cfg.swing_end_depth
        # Two smooth segments with zero vertical velocity at lift-off,
        # apex and touchdown (a soft landing loses less speed).
        z_apex = max(lift_off[2], ground_z) + cfg.swing_apex
        if phase < 0.5:
            r = 2.0 * phase
            target[2] = lift_off[2] + (z_apex - lift_off[2]) * r * r * (3.0 - 2.0 * r)
        else:
            r = 2.0 * phase - 1.0
            target[2] = z_apex + (z_end - z_apex) * r * r * (3.0 - 2.0 * r)
        return target

    def _swing_leg_angles(self, target_W, psi_d, yaw_rate_d, initial_angles, swing: int,
                          measured: _Measurement) -> np.ndarray:
        """Swing leg angles (rad, IK_JOINTS order) putting its sole centre at target_W (m,
        world), the sole turned toward the desired heading psi_d (rad) within swing_yaw_limit."""
        cfg = self._config
        yaw = measured.yaw
        yaw_swing = yaw + np.clip(wrap_angle(psi_d + yaw_rate_d * cfg.swing_yaw_lead - yaw),
                                  -cfg.swing_yaw_limit, cfg.swing_yaw_limit)
        ik = self._ik[swing]
        ik.set_pelvis_and_springs(measured.X_WP, measured.q[self._spring_q[swing]])
        return ik.solve(target_W, yaw_swing, initial_angles).angles

    def _motor_targets(self, angles, share, z_d) -> np.ndarray:
        """Motor position targets (10, rad): the legs' IK angles plus the gravity feed-forward
        tau / kp, tau the standing torque at height z_d (m) scaled by each leg's share."""
        targets = np.concatenate([angles[0][self._motor_of_ik], angles[1][self._motor_of_ik]])
        # No feed-forward on the foot motors: the level-sole servo then keeps
        # the centre of pressure near the sole centre, the ALIP pivot (the
        # standing fixed point's toe torque would move it to the toe and
        # brake every step).
        feedforward = share.repeat(5) * self._stance_torques(z_d)
        feedforward[self._foot_motor_index] = 0.0
        targets += feedforward / self._kp
        return targets
