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
  hip yaw corrects a small share of the error plus a yaw-rate
  feed-forward (a stronger loop spun the stance foot) on the command plus
  a yaw-rate integral (the hip's PD lags the feed-forward: without it the
  gait turned 15-27 % short), the swing sole turns toward it;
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
    notes): 2x stiffer gains fell within seconds, softer RL-style gains
    could not hold the stance. Standing uses the plant's stiffer defaults.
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
# the speed integral settled to at each fixed command under an earlier
# default (integral gain 1, no feed-forward; ``python -m
# drake_cassie.experiments.footstep_accuracy --vx -0.5 -0.25 0 0.25 0.5 0.75 1.0
# --height Z --duration 16 --settle 8``). The gait at z 1.0, vx -0.5 was
# irregular (landing miss std 0.11 m, settled -0.47); -0.30 stands there.
# The share is a trade between the speed's lag after a big change (the
# integral winds the rest up, ~2 s) and the lateral wobble a hard braking
# step stirs. Seed-0 evaluation, vx / vy RMSE (m/s), with the integral gain:
# share 0.5 (gain 0.5) 0.105 / 0.078, (0.35) 0.104 / 0.078, (0.25) 0.103 /
# 0.078; 0.575 (0.2, the default) 0.099 / 0.079; 0.625 (0.3) 0.098 / 0.080;
# 0.75 (0.35) 0.094 / 0.083, (0.25) one fall; 0.875 (0.5) 0.100 / 0.098;
# the whole values (0.5) fell in 2 of 20 (in an earlier gait, 3 of 20).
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
    # side (m; negative: it may cross by that much). A 5 cm guard let a
    # lateral-velocity error grow step by step until the next outer step
    # lay beyond the hip-roll limit (the evaluation's falls).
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
    # The lateral momentum target's share of vy_d (1.15 and 0.9 both raised
    # the vy RMSE, 0.084 -> 0.092 / 0.085, with a 1.5x speed feed-forward).
    lateral_speed_gain: float = 1.0
    # Slew-rate limits on the command the gait tracks: vx, vy (m/s^2),
    # z (m/s), yaw rate (rad/s^2).
    command_slew_limits: list[float] = dataclasses.field(
        default_factory=lambda: list(WALKING_SLEW_LIMITS))
    lateral_feedback_scale: float = 1.0
    # s, per heading-frame axis (vx, vy): the footstep's momentum target is
    # the tracked command this far ahead, still slewing toward the raw
    # command (a step's momentum is reached a step or two later: the walked
    # speed lagged the tracked command by ~0.6 s). Measured (seed 0, with
    # the yaw-rate integral): vx RMSE 0.112 -> 0.105 at 0.3 s, no fall;
    # 0.5 s fell in episode 16 (braking from 0.95 m/s into a crouch while
    # turning); a vy lead of 0.3 s too (with a 1.5x speed feed-forward)
    # fell twice.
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
    speed_integral_gain: float = 0.2  # 1/s; 0.5, 0.75, 1.0 lagged more (see the table)
    speed_integral_limit: float = 1.0  # m/s
    # Integrate the speed error while the tracked vx is still slewing to a
    # new command (False: only once it has reached it -- conditional
    # integration, so a ramp's lag does not wind up an overshoot; measured
    # in README: 0 falls but vx RMSE 0.17, the gait needs the integral to
    # reach speed).
    speed_integral_during_slew: bool = True
    # Touchdown correction: the swing foot lands past its footstep (leg
    # momentum, the pelvis carrying the foot while a target is held; about
    # 7 cm at 0.5 m/s). The miss of the planned footstep, measured
    # touchdown_probe s into double support in the heading frame, is
    # averaged per leg (weight touchdown_gain per step, at most
    # touchdown_limit m) and the swing leg aims that much short. As the aim
    # moves, the average settles near half the overshoot: a partial
    # correction (the full one made the gait fragile in the evaluation).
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
    touchdown_gain: float = 0.1
    touchdown_probe: float = 0.03  # s
    touchdown_limit: float = 0.04  # m
    # Stance-hip heading loop: a weak one. With gain 0.3 and yaw-rate
    # damping 0.1 the stance hip fought the pelvis yaw the swing leg
    # induces and spun the stance foot (slip up to 0.4 m/s at 1 m/s).
    heading_correction_gain: float = 0.05
    heading_correction_limit: float = 0.1  # rad
    yaw_rate_lead: float = 0.03  # s, pelvis-yaw target leads by yaw_rate_d * this
    # s: the footstep's momentum target is the commanded velocity in the
    # heading frame this far ahead (turned by yaw_rate_d * this), so a
    # turning gait does not drift sideways from the heading it lags.
    # Measured without it: vy error = -0.21 s * vx * yaw rate; the
    # yaw-rate integral turns the gait faster, and 0.21 s then left
    # -0.046 m/s at 0.6 m/s, 0.5 rad/s (+0.056 at 0.9 m/s, -0.4 rad/s).
    turn_velocity_lead: float = 0.36
    yaw_rate_damping: float = 0.0  # rad of pelvis-yaw target per rad/s of yaw rate
    # Yaw-rate integral (1/s): the yaw-rate feed-forward acts on
    # yaw_rate_d + I, I integrating gain * (yaw_rate_d - pelvis yaw rate),
    # within +-yaw_rate_integral_limit (rad/s). Without it the stance hip's
    # PD lags its one-period lead and the gait turned 15-27 % short of
    # constant commands (in place at 0.6 rad/s: 0.44), and the evaluation's
    # yaw-rate RMSE was 0.113 / 0.116; with gain 1 and limit 0.6: 0.088 /
    # 0.081, no fall (a 0.3 limit still turned in place 0.06 short).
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
        # Memory: [initialised, step index, lift-off xyz, footstep xyz,
        # desired heading, speed integral, previous IK solutions (12),
        # slew-limited command (4), touchdown miss average (heading frame
        # xy; left, right), step of its last update, yaw-rate integral].
        self._memory = self.DeclareDiscreteState(np.zeros(10 + 12 + 4 + 4 + 1 + 1))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=cfg.policy_period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareStateOutputPort("motor_position_targets", self._targets)

    def tracked_command(self, context) -> np.ndarray:
        """The slew-limited command the gait tracked at the last tick (4; command units)."""
        return context.get_discrete_state(self._memory).value()[22:26].copy()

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
        return {"step": int(memory[1]), "lift_off": memory[2:5].copy(),
                "footstep": memory[5:8].copy(), "speed_integral": float(memory[9])}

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
        cfg = self._config
        plant, ctx = self._plant, self._context
        x = self._state_port.Eval(context)
        command = self.clip_command(self._command_port.Eval(context))
        plant.SetPositionsAndVelocities(ctx, x)
        q = x[:plant.num_positions()]
        memory = context.get_discrete_state(self._memory).value().copy()
        if memory[0] == 0.0:  # start from rest at the current height
            memory[22:26] = command_at_rest(x[self._pelvis_z_index])
        memory[22:26] = slew_limit_step(memory[22:26], command, cfg.command_slew_limits,
                                        cfg.policy_period)
        vx_d, vy_d, z_d, yaw_rate_d = memory[22:26]
        X_WP = plant.EvalBodyPoseInWorld(ctx, self._pelvis)
        yaw = RollPitchYaw(X_WP.rotation()).yaw_angle()
        if memory[0] == 0.0:
            memory[0] = 1.0
            memory[1] = -1.0
            memory[8] = yaw
            for side in range(2):
                memory[10 + 6 * side:16 + 6 * side] = q[self._ik[side].position_indices]
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        com_v = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        soles, soles_yaw = [], []
        for f in self._feet:
            X_WF = plant.EvalBodyPoseInWorld(ctx, f)
            soles.append(X_WF.multiply(self._sole_center))
            d = X_WF.rotation().matrix() @ self._sole_direction
            soles_yaw.append(float(np.arctan2(d[1], d[0])))

        t = context.get_time() - cfg.launch_time
        launching = t < 0.0
        step, tau = self.step_timing(context.get_time())
        stance = step % 2  # 0: left stance, 1: right stance
        swing = 1 - stance
        new_step = step != int(memory[1])
        if new_step:
            memory[1] = step
            memory[2:5] = soles[swing]  # lift-off point
            memory[5:8] = soles[swing]

        # Desired heading integrates the yaw-rate command. It is held within
        # heading_error_limit of the stance sole's heading (the pelvis yaw
        # swings within each step, a planted foot does not), so a robot that
        # turns slower than commanded does not wind up an error.
        if launching:
            reference_yaw = wrap_angle(soles_yaw[0] + 0.5 * wrap_angle(soles_yaw[1] - soles_yaw[0]))
        else:
            reference_yaw = soles_yaw[stance]
        psi_d = wrap_angle(memory[8] + yaw_rate_d * cfg.policy_period)
        psi_d = wrap_angle(reference_yaw + np.clip(wrap_angle(psi_d - reference_yaw),
                                                   -cfg.heading_error_limit,
                                                   cfg.heading_error_limit))
        memory[8] = psi_d
        # Plan in the frame of the desired heading.
        c, s = np.cos(psi_d), np.sin(psi_d)
        R_HW = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])  # world -> planning frame
        v_H = R_HW @ com_v
        if cfg.speed_integral_during_slew or abs(vx_d - command[0]) < 1e-9:
            memory[9] = np.clip(memory[9] + cfg.speed_integral_gain * (vx_d - v_H[0])
                                * cfg.policy_period, -cfg.speed_integral_limit,
                                cfg.speed_integral_limit)

        in_single_support = tau < cfg.single_support and not launching
        if (not launching and step > 0 and memory[30] != step
                and tau >= cfg.single_support + cfg.touchdown_probe):
            memory[30] = step
            miss = R_HW[:2, :2] @ (soles[swing][:2] - memory[5:7])
            average = memory[26 + 2 * swing:28 + 2 * swing]
            memory[26 + 2 * swing:28 + 2 * swing] = np.clip(
                average + cfg.touchdown_gain * (miss - average),
                -cfg.touchdown_limit, cfg.touchdown_limit)
        p_WP = X_WP.translation()
        # The targets hold for a whole period: aim the stance legs at where
        # the pelvis will be, or the position-only PD brakes the walk.
        pelvis_xy = p_WP[:2] + cfg.stance_lookahead * com_v[:2]

        # Weight shares and pelvis pose for the stance IK.
        if launching:
            # Double support: CoM over the feet, then shifted toward the
            # first stance (left) foot so the first step starts with the
            # lateral momentum of a periodic gait.
            share = np.array([0.5, 0.5])
            ramp = min(1.0, max(0.0, 1.0 + t / cfg.launch_time))
            lateral = R_HW[:2, :2].T @ np.array([0.0, cfg.launch_shift * ramp])
            target = 0.5 * (soles[0][:2] + soles[1][:2]) + lateral
            correction = (cfg.com_correction_gain * (target - com[:2])
                          - cfg.com_correction_damping * com_v[:2])
            pelvis_xy += np.clip(correction, -cfg.com_correction_limit,
                                 cfg.com_correction_limit)
        elif in_single_support:
            share = np.zeros(2)
            share[stance] = 1.0
        else:
            r = (tau - cfg.single_support) / cfg.double_support
            share = np.zeros(2)
            share[stance], share[swing] = 1.0 - r, r
        yaw_rate = plant.EvalBodySpatialVelocityInWorld(ctx, self._pelvis).rotational()[2]
        if cfg.yaw_rate_integral_gain and not launching:
            memory[31] = np.clip(memory[31] + cfg.yaw_rate_integral_gain
                                 * (yaw_rate_d - yaw_rate) * cfg.policy_period,
                                 -cfg.yaw_rate_integral_limit, cfg.yaw_rate_integral_limit)
        heading_fix = np.clip(cfg.heading_correction_gain * wrap_angle(psi_d - yaw)
                              + cfg.yaw_rate_lead * (yaw_rate_d + memory[31])
                              - cfg.yaw_rate_damping * (yaw_rate - yaw_rate_d),
                              -cfg.heading_correction_limit, cfg.heading_correction_limit)
        X_WP_desired = RigidTransform(RollPitchYaw(0.0, 0.0, yaw + heading_fix),
                                      [pelvis_xy[0], pelvis_xy[1], z_d])

        angles = [memory[10:16].copy(), memory[16:22].copy()]
        legs_on_ground = [stance] if in_single_support else [0, 1]
        for side in legs_on_ground:
            ik = self._ik[side]
            ik.set_pelvis_and_springs(X_WP_desired, q[self._spring_q[side]])
            angles[side] = ik.solve(soles[side], soles_yaw[side], angles[side]).angles
            # Keep the sole flat on the ground: level it for the measured
            # configuration rather than the desired pelvis pose.
            ik.set_pelvis_and_springs(X_WP, q[self._spring_q[side]])
            measured = q[ik.position_indices]
            foot = IK_JOINTS.index("foot")
            angles[side][foot] = measured[foot] + cfg.sole_level_gain * (
                ik.level_sole_foot_angle(measured) - measured[foot])

        if in_single_support:
            # ALIP footstep for the swing leg.
            contact = np.array([soles[stance][0], soles[stance][1], 0.0])
            H = max(com[2], 0.5)
            omega = np.sqrt(GRAVITY / H)
            x_H = R_HW @ (com - contact)
            L_W = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, contact).rotational()
            L_H = R_HW @ L_W
            t_rest = cfg.single_support - tau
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
            lead = np.asarray(cfg.velocity_command_lead) * np.asarray(cfg.command_slew_limits[:2])
            v_plan = np.array([vx_d, vy_d]) + np.clip(command[:2] - [vx_d, vy_d], -lead, lead)
            v_des = np.array([cfg.sagittal_speed_gain * v_plan[0],
                              cfg.lateral_speed_gain * v_plan[1]])
            if cfg.turn_velocity_lead:
                turn = yaw_rate_d * cfg.turn_velocity_lead
                v_des = np.array([[np.cos(turn), -np.sin(turn)],
                                  [np.sin(turn), np.cos(turn)]]) @ v_des
            Ls_des = mH * (v_des[0] + self.speed_feedforward(v_plan[0], z_d) + memory[9])
            Ll_des = mH * v_des[1] + (-periodic if swing == 0 else periodic)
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
            footstep_W = contact[:2] + R_HW[:2, :2].T @ footstep_H
            phase = tau / cfg.single_support
            if phase < cfg.footstep_freeze:
                memory[5:7] = footstep_W
            # Swing trajectory, evaluated half a period ahead.
            phase = min(1.0, (tau + cfg.swing_lookahead) / cfg.single_support)
            blend = phase * phase * (3.0 - 2.0 * phase)
            lift_off, footstep = memory[2:5], memory[5:8].copy()
            if np.any(cfg.landing_offset) or np.any(cfg.landing_ratio):
                footstep[:2] = landing_aim(lift_off[:2], footstep[:2], R_HW[:2, :2],
                                           cfg.landing_offset, cfg.landing_ratio,
                                           cfg.landing_correction_limit)
            footstep[:2] -= R_HW[:2, :2].T @ memory[26 + 2 * swing:28 + 2 * swing]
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
            yaw_swing = yaw + np.clip(wrap_angle(psi_d + yaw_rate_d * cfg.swing_yaw_lead - yaw),
                                      -cfg.swing_yaw_limit, cfg.swing_yaw_limit)
            ik = self._ik[swing]
            ik.set_pelvis_and_springs(X_WP, q[self._spring_q[swing]])
            angles[swing] = ik.solve(target, yaw_swing, angles[swing]).angles

        memory[10:16], memory[16:22] = angles
        targets = np.concatenate([angles[0][self._motor_of_ik], angles[1][self._motor_of_ik]])
        # No feed-forward on the foot motors: the level-sole servo then keeps
        # the centre of pressure near the sole centre, the ALIP pivot (the
        # standing fixed point's toe torque put it on the toe, braking
        # every step).
        feedforward = share.repeat(5) * self._stance_torques(z_d)
        feedforward[self._foot_motor_index] = 0.0
        targets += feedforward / self._kp
        discrete_state.get_mutable_vector(self._memory).SetFromVector(memory)
        discrete_state.get_mutable_vector(self._targets).SetFromVector(targets)

