"""What the learned walking policy sees: fields, order, units and history.

At every policy tick k (period ``policy_period``, time t_k) the policy reads
the plant state x_k and the command, and forms

    observation = [ command_k, heading_error_k, (tracking_integral_k,)
                    gait_clock_k, s_k, pair_{k-1}, ..., pair_{k-n} ]

with n = ``ObservationConfig.history_length`` (4 in the paper) and

* ``command`` (4): [vx_d, vy_d, z_d, yaw_rate_d] -- heading-frame m/s, m/s,
  pelvis height m, rad/s (``names.COMMAND_CHANNELS``);
* ``heading_error`` (1): rad, wrap(yaw_k - psi_k), the pelvis yaw minus a
  reference heading psi_k = yaw_0 + policy_period * sum_{j<=k} yaw_rate_d_j
  integrated from the commanded yaw rate since the first tick -- the only
  place the heading enters, as a difference, so the observation stays
  yaw-invariant while the policy can hold a heading as a walking expert does.
  With ``ObservationConfig.heading_error_limit`` the reference is held
  within that many rad of the pelvis yaw after each tick's integration (as
  the walking expert holds its desired heading near the stance sole's), so
  a robot that turns slower than commanded does not see an error that
  grows without bound;
* ``tracking_integral`` (2, only with ``ObservationConfig.tracking_integrals``
  [g_v, L_v, g_w, L_w]): [I_v (m/s), I_w (rad/s)], integrals of the
  tracking errors since the first tick, I_v += g_v (vx_d - vx) dt within
  +-L_v and I_w += g_w (yaw_rate_d - yaw rate) dt within +-L_w, vx the
  pelvis velocity along the heading and the yaw rate the pelvis's about
  world z, integrated before the tick observes them -- the walking
  expert's slow memory (its speed and yaw-rate integrals, with its gains),
  which 4 past pairs (0.12 s) cannot show;
* ``gait_clock`` (2): [sin, cos](2 pi t_k / gait_period), a time-based phase
  (-), gait period 0.8 s by default;
* s_k, the robot state (34), only what Cassie's own sensors and state
  estimator give (pelvis height and horizontal position are not in it),
  and yaw-invariant:

    ========================================  ====  =======  ======================
    field                                     size  units    expressed in
    ========================================  ====  =======  ======================
    pelvis_orientation_in_heading             4     -        quaternion [w, x, y, z]
                                                             of R_HP, w >= 0
    pelvis_angular_velocity_in_pelvis         3     rad/s    pelvis frame P (IMU)
    pelvis_velocity_in_heading                3     m/s      heading frame H
    motor_positions                           10    rad      MOTOR_JOINTS order
    motor_velocities                          10    rad/s    MOTOR_JOINTS order
    passive_joint_positions                   4     rad      left shin, left tarsus,
                                                             right shin, right tarsus
    ========================================  ====  =======  ======================

  H is the world frame W turned by the pelvis yaw about world z (the frame
  of ``CassieOutputs``), so R_HP holds only the pelvis roll and pitch;
* pair_j = [s_j, a_j] (44): the state at tick j and the action a_j (the 10
  motor position targets, rad, that drove the plant after tick j), newest
  first.

The CNN policy also sees ``encoder_history_length`` pairs (66 = 2 s at
33 Hz), [pair_{k-1}, ..., pair_{k-66}], shaped (66, 44).

Before the first tick the history is padded with [s_0, a_nominal]: the
first state and the nominal standing posture (the model's home keyframe,
:func:`nominal_motor_positions`). The online policy
(:class:`~drake_cassie.policy.walking_policy.WalkingPolicy`) keeps the
history in discrete state; training rebuilds the same windows from logged
ticks with :func:`gather_history`, and a test checks the two agree.

Actions a are the 10 motor position targets (rad). The network outputs
them normalised: targets = mean_a + std_a * y, i.e. a scaled residual
around the mean posture of the training data (before any data, around the
nominal posture with a 0.1 rad scale).

Normalisation: every per-tick field and the action have a mean and std from
the training data, the std floored per field (``ObservationField.min_std``:
e.g. 0.05 rad for motor angles, 0.5 rad/s for motor speeds) so a channel an
expert holds nearly still cannot turn small deviations into large inputs;
history pairs reuse the state and action statistics.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_cassie import names

ACTION_SIZE = len(names.MOTOR_JOINTS)
PASSIVE_OBSERVED_JOINTS = tuple(names.leg_name(side, part) for side in names.SIDES
                                for part in ("shin", "tarsus"))


class ObservationLayoutError(ValueError):
    """An observation or its layout does not match what the policy expects."""


@dataclasses.dataclass(frozen=True)
class ObservationField:
    """One named block of the observation.

    Attributes:
      name: field name (also the key of its normalisation statistics).
      units: SI units of every element ("-" for dimensionless).
      elements: names of the elements, in order.
      description: what it is and in which frame it is expressed.
      min_std: floor (field units) of the normalisation std: variations
        smaller than this are not worth resolving, and a channel that
        barely varies in the training data (a hip roll held by a standing
        expert) must not turn small deviations into large network inputs.
    """

    name: str
    units: str
    elements: tuple[str, ...]
    description: str
    min_std: tuple[float, ...] | float = 1.0

    @property
    def size(self) -> int:
        return len(self.elements)


COMMAND_FIELD = ObservationField(
    "command", "m/s, m/s, m, rad/s", names.COMMAND_CHANNELS,
    "walking command: heading-frame velocity, pelvis height, yaw rate",
    min_std=(0.1, 0.1, 0.02, 0.1))
HEADING_ERROR_FIELD = ObservationField(
    "heading_error", "rad", ("heading_error",),
    "pelvis yaw minus the reference heading integrated from the commanded yaw rate, "
    "wrapped to [-pi, pi]", min_std=0.05)
TRACKING_INTEGRAL_FIELD = ObservationField(
    "tracking_integral", "m/s, rad/s", ("speed_error_integral", "yaw_rate_error_integral"),
    "integrated tracking errors of the heading-frame speed and the yaw rate (gains and limits "
    "in the layout's tracking_integrals)", min_std=0.05)
GAIT_CLOCK_FIELD = ObservationField(
    "gait_clock", "-", ("sin_phase", "cos_phase"),
    "sin and cos of 2*pi*t/gait_period (time-based gait phase)", min_std=0.1)
STATE_FIELDS = (
    ObservationField(
        "pelvis_orientation_in_heading", "-", ("w", "x", "y", "z"),
        "unit quaternion of the pelvis frame P in the heading frame H (yaw removed), w >= 0",
        min_std=0.02),  # ~2 deg of tilt
    ObservationField(
        "pelvis_angular_velocity_in_pelvis", "rad/s", ("wx", "wy", "wz"),
        "angular velocity of P in W, expressed in P (what the IMU gyro measures)",
        min_std=0.2),
    ObservationField(
        "pelvis_velocity_in_heading", "m/s", ("vx", "vy", "vz"),
        "velocity of the pelvis origin in W, expressed in H", min_std=0.05),
    ObservationField(
        "motor_positions", "rad", names.MOTOR_JOINTS, "motor joint angles", min_std=0.05),
    ObservationField(
        "motor_velocities", "rad/s", names.MOTOR_JOINTS, "motor joint angular velocities",
        min_std=0.5),
    ObservationField(
        "passive_joint_positions", "rad", PASSIVE_OBSERVED_JOINTS,
        "knee-spring (shin) and ankle (tarsus) joint angles", min_std=0.02),
)
ACTION_FIELD = ObservationField(
    "motor_position_targets", "rad", names.MOTOR_JOINTS,
    "desired motor positions sent to the joint PD", min_std=0.02)

STATE_SIZE = sum(f.size for f in STATE_FIELDS)
# Index in s of the pelvis velocity along the heading (vx of pelvis_velocity_in_heading).
HEADING_SPEED_INDEX = sum(f.size for f in STATE_FIELDS[:[f.name for f in STATE_FIELDS].index(
    "pelvis_velocity_in_heading")])
PAIR_SIZE = STATE_SIZE + ACTION_SIZE
TICK_FIELDS = (COMMAND_FIELD, HEADING_ERROR_FIELD, GAIT_CLOCK_FIELD, *STATE_FIELDS)
# Fields a layout may leave out (older checkpoints' statistics lack them).
OPTIONAL_FIELDS = (TRACKING_INTEGRAL_FIELD,)
NORMALIZED_FIELDS = (*TICK_FIELDS, *OPTIONAL_FIELDS, ACTION_FIELD)


@dataclasses.dataclass
class ObservationConfig:
    """How much the policy sees.

    Attributes:
      gait_period: s, period of the time-based gait clock (0.8 s: one left
        plus one right step of 0.4 s).
      history_length: past (state, action) pairs in the MLP input (4).
      encoder_history_length: past pairs seen by the CNN encoder (66 =
        2 s at 33 Hz); 0 for the MLP policy.
      command_slew_limits: None: the command field is the raw command.
        Otherwise [vx (m/s^2), vy (m/s^2), z (m/s), yaw rate (rad/s^2)]:
        the command field (and the heading reference's yaw rate) is the
        command slew-rate limited as the walking expert tracks it
        (:mod:`drake_cassie.control.command_shaping`), from rest at the
        pelvis height of the first tick.
      heading_error_limit: rad; None: the reference heading integrates the
        yaw-rate command freely. Otherwise it is held within this of the
        pelvis yaw (the heading error stays in [-limit, limit]).
      tracking_integrals: None: no ``tracking_integral`` field. Otherwise
        [speed gain (1/s), speed limit (m/s), yaw-rate gain (1/s),
        yaw-rate limit (rad/s)] of the observed error integrals.
    """

    gait_period: float = 0.8
    history_length: int = 4
    encoder_history_length: int = 0
    command_slew_limits: list[float] | None = None
    heading_error_limit: float | None = None
    tracking_integrals: list[float] | None = None

    def validate(self) -> None:
        if not (np.isfinite(self.gait_period) and self.gait_period > 0):
            raise ObservationLayoutError(
                f"gait_period must be a positive number of seconds; got {self.gait_period}")
        limits = self.command_slew_limits
        if limits is not None and (len(limits) != len(names.COMMAND_CHANNELS)
                                   or not all(np.isfinite(v) and v > 0 for v in limits)):
            raise ObservationLayoutError(
                f"command_slew_limits must be {len(names.COMMAND_CHANNELS)} positive rates "
                f"{list(names.COMMAND_CHANNELS)} or None; got {limits}")
        limit = self.heading_error_limit
        if limit is not None and not (np.isfinite(limit) and 0 < limit <= np.pi):
            raise ObservationLayoutError(
                f"heading_error_limit must be in (0, pi] rad or None; got {limit}")
        integrals = self.tracking_integrals
        if integrals is not None and (len(integrals) != 4
                                      or not all(np.isfinite(v) and v > 0 for v in integrals)):
            raise ObservationLayoutError(
                "tracking_integrals must be 4 positive numbers [speed gain 1/s, speed limit m/s, "
                f"yaw-rate gain 1/s, yaw-rate limit rad/s] or None; got {integrals}")
        if self.history_length < 0 or self.encoder_history_length < 0:
            raise ObservationLayoutError(
                f"history lengths must be >= 0; got history_length={self.history_length}, "
                f"encoder_history_length={self.encoder_history_length}")

    @property
    def buffer_length(self) -> int:
        """Pairs kept in the history buffer (the longer of the two histories)."""
        return max(self.history_length, self.encoder_history_length)

    @property
    def tick_fields(self) -> tuple[ObservationField, ...]:
        """The per-tick fields of this layout, in observation order."""
        if self.tracking_integrals is None:
            return TICK_FIELDS
        after = TICK_FIELDS.index(HEADING_ERROR_FIELD) + 1
        return (*TICK_FIELDS[:after], TRACKING_INTEGRAL_FIELD, *TICK_FIELDS[after:])

    @property
    def observation_size(self) -> int:
        """Size of the flat (MLP) observation."""
        tick = sum(f.size for f in self.tick_fields)
        return tick + self.history_length * PAIR_SIZE


def layout_description(config: ObservationConfig) -> dict:
    """The observation layout as plain data (written to a checkpoint's sidecar)."""
    fields = []
    offset = 0
    for field in config.tick_fields:
        fields.append({"name": field.name, "offset": offset, "size": field.size,
                       "units": field.units, "elements": list(field.elements),
                       "description": field.description})
        offset += field.size
    fields.append({"name": "history", "offset": offset,
                   "size": config.history_length * PAIR_SIZE,
                   "units": "state and action units",
                   "shape": [config.history_length, PAIR_SIZE],
                   "description": "past (state, action) pairs, newest first"})
    return {
        "fields": fields,
        "state_fields": [f.name for f in STATE_FIELDS],
        "pair": [f.name for f in STATE_FIELDS] + [ACTION_FIELD.name],
        "action": {"name": ACTION_FIELD.name, "units": ACTION_FIELD.units,
                   "elements": list(ACTION_FIELD.elements)},
        "observation_size": config.observation_size,
        "pair_size": PAIR_SIZE,
        "gait_period": config.gait_period,
        "history_length": config.history_length,
        "encoder_history_length": config.encoder_history_length,
        "encoder_input_shape": [config.encoder_history_length, PAIR_SIZE],
        "command_slew_limits": (None if config.command_slew_limits is None
                                else [float(v) for v in config.command_slew_limits]),
        "heading_error_limit": (None if config.heading_error_limit is None
                                else float(config.heading_error_limit)),
        "tracking_integrals": (None if config.tracking_integrals is None
                               else [float(v) for v in config.tracking_integrals]),
        "history_padding": "[s_0, nominal_motor_positions] before the first tick",
    }


def check_layout_description(description: dict, config: ObservationConfig) -> None:
    """Raise ObservationLayoutError naming the first field that differs from the code's layout."""
    expected = layout_description(config)
    received_fields = description.get("fields")
    if not isinstance(received_fields, list):
        raise ObservationLayoutError("observation layout is missing its 'fields' list")
    received = {f.get("name"): f for f in received_fields if isinstance(f, dict)}
    for position, field in enumerate(expected["fields"]):
        name = field["name"]
        if name not in received:
            raise ObservationLayoutError(
                f"observation layout is missing field '{name}' (expected size {field['size']}, "
                f"units '{field['units']}'); received fields: {list(received)}")
        got = received[name]
        for key in ("size", "offset", "units"):
            if got.get(key) != field[key]:
                raise ObservationLayoutError(
                    f"observation field '{name}': expected {key} {field[key]!r}, "
                    f"received {got.get(key)!r}")
        if "elements" in field and list(got.get("elements", [])) != field["elements"]:
            raise ObservationLayoutError(
                f"observation field '{name}': expected elements {field['elements']}, "
                f"received {got.get('elements')}")
        if received_fields[position].get("name") != name:
            raise ObservationLayoutError(
                f"observation field '{name}' is out of order: expected at position {position}, "
                f"received '{received_fields[position].get('name')}' there")
    extra = [n for n in received if n not in {f["name"] for f in expected["fields"]}]
    if extra:
        raise ObservationLayoutError(f"observation layout has unknown fields {extra}")
    for key in ("pair", "observation_size", "pair_size"):
        if description.get(key) != expected[key]:
            raise ObservationLayoutError(
                f"observation layout '{key}': expected {expected[key]!r}, "
                f"received {description.get(key)!r}")


def nominal_motor_positions(plant: MultibodyPlant) -> np.ndarray:
    """Motor angles (rad, MOTOR_JOINTS order) of the plant's default (home) posture."""
    q = plant.GetDefaultPositions()
    return np.array([q[plant.GetJointByName(j).position_start()] for j in names.MOTOR_JOINTS])


class StateFeatureExtractor:
    """Plant state x (q then v) -> robot state s (34), the STATE_FIELDS in order.

    Works on one state (nx,) or a batch (N, nx); pure numpy, so the online
    policy and the offline dataset compute identical numbers.
    """

    def __init__(self, plant: MultibodyPlant):
        pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        nq = plant.num_positions()
        self.num_states = nq + plant.num_velocities()
        self._quaternion = pelvis.floating_positions_start() + np.arange(4)
        self._pelvis_z = pelvis.floating_positions_start() + 6
        w_start = nq + pelvis.floating_velocities_start_in_v()
        self._angular_velocity = w_start + np.arange(3)
        self._linear_velocity = w_start + 3 + np.arange(3)
        joints = [plant.GetJointByName(j) for j in names.MOTOR_JOINTS]
        passive = [plant.GetJointByName(j) for j in PASSIVE_OBSERVED_JOINTS]
        # Indices into x of [q_WP, w_WP_W, v_WP_W] and of the joint fields.
        self._pelvis = [*self._quaternion, *self._angular_velocity, *self._linear_velocity]
        self._joints = np.array([j.position_start() for j in joints]
                                + [nq + j.velocity_start() for j in joints]
                                + [j.position_start() for j in passive])

    def pelvis_height(self, x: np.ndarray) -> np.ndarray | float:
        """Pelvis height above the world origin (m) of one state or a batch."""
        return np.asarray(x, dtype=float)[..., self._pelvis_z]

    def yaw_rate(self, x: np.ndarray) -> np.ndarray | float:
        """Pelvis angular velocity about world z (rad/s) of one state or a batch."""
        value = np.asarray(x, dtype=float)[..., self._angular_velocity[2]]
        return float(value) if np.ndim(value) == 0 else value

    def yaw(self, x: np.ndarray) -> np.ndarray | float:
        """Pelvis yaw (rad, z-y-x convention, as ``CassieOutputs``) of one state or a batch."""
        x = np.asarray(x, dtype=float)
        i = self._quaternion
        w, qx, qy, qz = x[..., i[0]], x[..., i[1]], x[..., i[2]], x[..., i[3]]
        atan2 = np.arctan2
        if x.ndim == 1:
            w, qx, qy, qz, atan2 = float(w), float(qx), float(qy), float(qz), math.atan2
        # atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)) with both sides scaled by |q|^2.
        return atan2(2.0 * (w * qz + qx * qy), w * w + qx * qx - qy * qy - qz * qz)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.num_states:
            raise ObservationLayoutError(
                f"cassie_state has {x.shape[-1]} entries; expected {self.num_states}")
        if x.ndim == 1:
            # One state (the online policy): plain floats, where numpy's
            # per-call overhead would dominate. Same formulas as the batch.
            values = x.tolist()
            base = _pelvis_features([values[i] for i in self._pelvis], math)
            return np.concatenate([base, x[self._joints]])
        base = _pelvis_features([x[..., i] for i in self._pelvis], np)
        s = np.empty(x.shape[:-1] + (STATE_SIZE,))
        for column, value in enumerate(base):
            s[..., column] = value
        s[..., len(base):] = x[..., self._joints]
        return s


def _pelvis_features(pelvis, lib) -> list:
    """The 10 pelvis features from [q_WP (w, x, y, z), w_WP_W, v_WP_W].

    ``lib`` is ``math`` (floats) or ``numpy`` (arrays): only arithmetic and
    lib.sqrt / atan2 / cos / sin are used, so both give the same numbers.
    """
    w, qx, qy, qz, ax, ay, az, vx, vy, vz = pelvis
    atan2 = lib.atan2 if lib is math else lib.arctan2
    norm = lib.sqrt(w * w + qx * qx + qy * qy + qz * qz)
    w, qx, qy, qz = w / norm, qx / norm, qy / norm, qz / norm
    yaw = atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    # q_HP = q_HW * q_WP with q_HW = [cos(yaw/2), 0, 0, -sin(yaw/2)], sign chosen so w >= 0.
    c, h = lib.cos(0.5 * yaw), lib.sin(0.5 * yaw)
    sign = 1.0 - 2.0 * ((c * w + h * qz) < 0.0)
    orientation = [sign * (c * w + h * qz), sign * (c * qx + h * qy),
                   sign * (c * qy - h * qx), sign * (c * qz - h * w)]
    # w_WP_P = R_WP^T w_WP_W, with R_WP from the unit quaternion.
    angular_velocity = [
        (1 - 2 * (qy * qy + qz * qz)) * ax + 2 * (qx * qy + w * qz) * ay
        + 2 * (qx * qz - w * qy) * az,
        2 * (qx * qy - w * qz) * ax + (1 - 2 * (qx * qx + qz * qz)) * ay
        + 2 * (qy * qz + w * qx) * az,
        2 * (qx * qz + w * qy) * ax + 2 * (qy * qz - w * qx) * ay
        + (1 - 2 * (qx * qx + qy * qy)) * az]
    # v_WP_H = R_WH^T v_WP_W, with R_WH the yaw rotation.
    cy, sy = lib.cos(yaw), lib.sin(yaw)
    velocity = [cy * vx + sy * vy, -sy * vx + cy * vy, vz]
    return orientation + angular_velocity + velocity


def gait_clock(time: np.ndarray | float, gait_period: float) -> np.ndarray:
    """[sin, cos](2 pi t / gait_period) for a time (s) or an array of times."""
    if np.ndim(time) == 0:
        phase = 2.0 * math.pi * float(time) / gait_period
        return np.array([math.sin(phase), math.cos(phase)])
    phase = 2.0 * np.pi * np.asarray(time, dtype=float) / gait_period
    return np.stack([np.sin(phase), np.cos(phase)], axis=-1)


def initial_history(state: np.ndarray, nominal_action: np.ndarray, length: int) -> np.ndarray:
    """A history buffer (length, 44) padded with the pair [s_0, a_nominal]."""
    pair = np.concatenate([state, nominal_action])
    return np.tile(pair, (length, 1))


def push_history(history: np.ndarray, state: np.ndarray, action: np.ndarray) -> np.ndarray:
    """The buffer after tick k: [s_k, a_k] in front (newest first), the oldest pair dropped."""
    if len(history) == 0:
        return history
    return np.concatenate([np.concatenate([state, action])[None], history[:-1]], axis=0)


def flat_observation(command: np.ndarray, heading_error: np.ndarray, clock: np.ndarray,
                     state: np.ndarray, history: np.ndarray, history_length: int,
                     tracking_integral: np.ndarray | None = None) -> np.ndarray:
    """The flat observation [command, heading_error, (tracking_integral,) gait_clock, s_k,
    pair_{k-1..k-n}].

    Batched (leading axis) or not; ``heading_error`` has a trailing axis of
    size 1; ``history`` is (..., L, 44) newest first with L >= history_length.
    """
    recent = history[..., :history_length, :]
    recent = recent.reshape(*recent.shape[:-2], history_length * PAIR_SIZE)
    integral = [] if tracking_integral is None else [tracking_integral]
    return np.concatenate([command, heading_error, *integral, clock, state, recent], axis=-1)


def tracking_integral_step(integral, command, speed: float, yaw_rate: float, period: float,
                           gains_and_limits) -> np.ndarray:
    """[I_v, I_w] one tick later: the errors vx_d - speed and yaw_rate_d - yaw_rate integrated."""
    g_v, l_v, g_w, l_w = gains_and_limits
    i_v = min(max(integral[0] + g_v * (command[0] - speed) * period, -l_v), l_v)
    i_w = min(max(integral[1] + g_w * (command[3] - yaw_rate) * period, -l_w), l_w)
    return np.array([i_v, i_w])


def tracking_integrals(commands: np.ndarray, speeds: np.ndarray, yaw_rates: np.ndarray,
                       rollout_start: np.ndarray, period: float, gains_and_limits) -> np.ndarray:
    """[I_v, I_w] (N, 2) of logged ticks, each rollout's integrals starting at zero.

    The offline counterpart of the online policy's integrals: ``commands``
    (N, 4) as observed (shaped), ``speeds`` (N,) pelvis velocity along the
    heading (m/s), ``yaw_rates`` (N,) pelvis yaw rate (rad/s).
    """
    out = np.empty((len(commands), 2))
    integral = np.zeros(2)
    for k in range(len(commands)):
        if rollout_start[k] == k:
            integral = np.zeros(2)
        integral = tracking_integral_step(integral, commands[k], float(speeds[k]),
                                          float(yaw_rates[k]), period, gains_and_limits)
        out[k] = integral
    return out


def wrap_angle(angle):
    """Angle(s) wrapped to [-pi, pi] (rad)."""
    if np.ndim(angle) == 0:
        return math.atan2(math.sin(angle), math.cos(angle))
    return np.arctan2(np.sin(angle), np.cos(angle))


def reference_headings(yaw: np.ndarray, yaw_rate_commands: np.ndarray,
                       rollout_start: np.ndarray, policy_period: float,
                       heading_error_limit: float | None = None) -> np.ndarray:
    """psi_k = yaw_start + policy_period * sum_{start<=j<=k} yaw_rate_d_j, per rollout (rad).

    The offline counterpart of the online policy's heading reference;
    ``yaw`` and ``yaw_rate_commands`` are per tick, ``rollout_start`` the
    index of each tick's first rollout tick. With ``heading_error_limit``
    each tick's psi_k is held within it of yaw_k (:func:`limit_heading`).
    """
    if heading_error_limit is None:
        total = np.cumsum(yaw_rate_commands) * policy_period
        before_start = np.where(rollout_start > 0, total[np.maximum(rollout_start - 1, 0)],
                                0.0)
        return yaw[rollout_start] + total - before_start
    psi = np.empty(len(yaw))
    heading = 0.0
    for k in range(len(yaw)):
        if rollout_start[k] == k:
            heading = float(yaw[k])
        heading = limit_heading(heading + policy_period * float(yaw_rate_commands[k]),
                                float(yaw[k]), heading_error_limit)
        psi[k] = heading
    return psi


def limit_heading(heading: float, yaw: float, limit: float | None) -> float:
    """The reference heading held within ``limit`` rad of the pelvis yaw (None: unchanged)."""
    if limit is None:
        return heading
    return yaw + min(max(wrap_angle(heading - yaw), -limit), limit)


def gather_history(states: np.ndarray, actions: np.ndarray, rollout_start: np.ndarray,
                   indices: np.ndarray, length: int, nominal_action: np.ndarray) -> np.ndarray:
    """History windows (len(indices), length, 44) rebuilt from logged ticks.

    Args:
      states: (N, 34) robot states s of consecutive ticks of one or more
        rollouts, concatenated.
      actions: (N, 10) the action applied after each tick.
      rollout_start: (N,) index of the first tick of each sample's rollout.
      indices: samples k to build the windows for.
      length: pairs per window.
      nominal_action: (10,) padding action before a rollout's first tick.

    Pair i of the window of sample k is tick j = k - 1 - i, or [s_start,
    a_nominal] for ticks before the rollout's start -- the padding rule of
    :func:`initial_history`.
    """
    indices = np.asarray(indices)
    j = indices[:, None] - 1 - np.arange(length)[None, :]
    start = rollout_start[indices][:, None]
    before = j < start
    j = np.where(before, start, j)
    pair_actions = np.where(before[..., None], nominal_action, actions[j])
    return np.concatenate([states[j], pair_actions], axis=-1)


@dataclasses.dataclass
class Normalization:
    """Mean and std of every per-tick field and of the action (SI units).

    ``mean[name]`` and ``std[name]`` are arrays of the field's size, keyed
    by the names of NORMALIZED_FIELDS. The network sees (value - mean) / std;
    its output y gives targets = mean_a + std_a * y: a scaled residual around
    the mean posture of the training data.
    """

    mean: dict[str, np.ndarray]
    std: dict[str, np.ndarray]

    @classmethod
    def default(cls, nominal_action: np.ndarray) -> "Normalization":
        """Unit statistics, and actions as residuals of 0.1 rad scale around the nominal posture."""
        mean = {f.name: np.zeros(f.size) for f in NORMALIZED_FIELDS}
        std = {f.name: np.ones(f.size) for f in NORMALIZED_FIELDS}
        mean["command"] = np.array([0.0, 0.0, 0.9, 0.0])
        mean["pelvis_orientation_in_heading"] = np.array([1.0, 0.0, 0.0, 0.0])
        mean[ACTION_FIELD.name] = np.asarray(nominal_action, dtype=float).copy()
        std[ACTION_FIELD.name] = np.full(ACTION_SIZE, 0.1)
        return cls(mean, std)

    @classmethod
    def fit(cls, commands: np.ndarray, heading_errors: np.ndarray, clocks: np.ndarray,
            states: np.ndarray, actions: np.ndarray,
            tracking_integrals: np.ndarray | None = None) -> "Normalization":
        """Statistics of training samples (N rows each).

        Each std is floored at its field's ``min_std``; an optional field
        without samples gets mean 0, std 1.
        """
        blocks = {"command": commands, "heading_error": heading_errors.reshape(-1, 1),
                  "gait_clock": clocks, ACTION_FIELD.name: actions}
        if tracking_integrals is not None:
            blocks[TRACKING_INTEGRAL_FIELD.name] = tracking_integrals
        offset = 0
        for field in STATE_FIELDS:
            blocks[field.name] = states[:, offset:offset + field.size]
            offset += field.size
        floors = {f.name: np.broadcast_to(f.min_std, (f.size,)) for f in NORMALIZED_FIELDS}
        mean, std = {}, {}
        for name, data in blocks.items():
            mean[name] = data.mean(axis=0)
            std[name] = np.maximum(data.std(axis=0), floors[name])
        for field in OPTIONAL_FIELDS:
            if field.name not in mean:
                mean[field.name], std[field.name] = np.zeros(field.size), np.ones(field.size)
        return cls(mean, std)

    def check(self) -> None:
        """Raise ObservationLayoutError naming a missing, mis-sized or non-finite statistic."""
        for field in NORMALIZED_FIELDS:
            for kind, table in (("mean", self.mean), ("std", self.std)):
                if field.name not in table:
                    raise ObservationLayoutError(
                        f"normalisation {kind} is missing field '{field.name}'")
                value = np.asarray(table[field.name], dtype=float)
                if value.shape != (field.size,):
                    raise ObservationLayoutError(
                        f"normalisation {kind} of '{field.name}': expected size {field.size}, "
                        f"received shape {value.shape}")
                if not np.all(np.isfinite(value)):
                    raise ObservationLayoutError(
                        f"normalisation {kind} of '{field.name}' is not finite: {value}")
            if np.any(np.asarray(self.std[field.name]) <= 0):
                raise ObservationLayoutError(
                    f"normalisation std of '{field.name}' must be positive: "
                    f"{self.std[field.name]}")

    def tick_arrays(self, fields=TICK_FIELDS) -> tuple[np.ndarray, np.ndarray]:
        """Mean and std of the per-tick ``fields`` (default [command, heading_error,
        gait_clock, s], 41)."""
        return (np.concatenate([self.mean[f.name] for f in fields]),
                np.concatenate([self.std[f.name] for f in fields]))

    def pair_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean and std of a history pair [s, a] (44)."""
        fields = (*STATE_FIELDS, ACTION_FIELD)
        return (np.concatenate([self.mean[f.name] for f in fields]),
                np.concatenate([self.std[f.name] for f in fields]))

    def observation_arrays(self, history_length: int,
                           fields=TICK_FIELDS) -> tuple[np.ndarray, np.ndarray]:
        """Mean and std of the flat observation (per-tick ``fields``, then the history)."""
        tick_mean, tick_std = self.tick_arrays(fields)
        pair_mean, pair_std = self.pair_arrays()
        return (np.concatenate([tick_mean, np.tile(pair_mean, history_length)]),
                np.concatenate([tick_std, np.tile(pair_std, history_length)]))

    def to_dict(self) -> dict:
        return {"mean": {k: np.asarray(v, dtype=float).tolist() for k, v in self.mean.items()},
                "std": {k: np.asarray(v, dtype=float).tolist() for k, v in self.std.items()}}

    @classmethod
    def from_dict(cls, data: dict) -> "Normalization":
        for key in ("mean", "std"):
            if not isinstance(data.get(key), dict):
                raise ObservationLayoutError(f"normalisation is missing its '{key}' table")
        normalization = cls({k: np.asarray(v, dtype=float) for k, v in data["mean"].items()},
                            {k: np.asarray(v, dtype=float) for k, v in data["std"].items()})
        for field in OPTIONAL_FIELDS:  # statistics written before the field existed
            if field.name not in normalization.mean and field.name not in normalization.std:
                normalization.mean[field.name] = np.zeros(field.size)
                normalization.std[field.name] = np.ones(field.size)
        normalization.check()
        return normalization
