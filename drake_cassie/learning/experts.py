"""The experts a policy imitates: actors that act through the policy's interface.

An expert is any actor (``drake_cassie.diagrams``): input ports
``command`` (4) and ``cassie_state``, output ``motor_position_targets``
(10), updated by a periodic discrete update whose period is the policy's
(the network imitates what the expert does tick by tick, so both must see
the same ticks).

* ``standing``: :class:`~drake_cassie.control.standing.StandingController`
  run at the policy period; it uses only z_d.
* ``walking``: ``drake_cassie.control.walking.WalkingController`` (imported
  when asked for).
"""

from __future__ import annotations

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from drake_cassie.learning.config import EXPERTS

PERIOD_TOLERANCE = 1e-12  # s


class ExpertError(ValueError):
    """An expert cannot be built or does not fit the policy's interface."""


def make_expert(name: str, plant: MultibodyPlant, policy_period: float) -> LeafSystem:
    """Build the named expert for ``plant`` and check it against the actor contract."""
    if name == "standing":
        from drake_cassie.control.standing import StandingController, StandingControllerConfig
        expert = StandingController(plant, StandingControllerConfig(control_period=policy_period))
    elif name == "walking":
        try:
            from drake_cassie.control.walking import WalkingController
        except ImportError as error:
            raise ExpertError(
                "the walking expert drake_cassie.control.walking.WalkingController is not "
                f"available ({error}); it is written separately -- use --expert standing "
                "until it exists") from error
        try:
            from drake_cassie.control.walking import WalkingControllerConfig
            expert = WalkingController(plant, WalkingControllerConfig(policy_period=policy_period))
        except (ImportError, TypeError):
            expert = WalkingController(plant)  # its own period; checked below
    else:
        raise ExpertError(f"Unknown expert '{name}'. Valid experts are: {list(EXPERTS)}")
    check_actor(expert, plant, policy_period, name=name)
    return expert


def expert_pd_gains(name: str) -> dict | None:
    """The joint PD gains an expert acts through, or None for the plant's defaults.

    The walking expert's come from ``drake_cassie.control.walking.walking_pd_gains``
    (None if that module is not there; ``make_expert`` then says why).
    """
    if name != "walking":
        return None
    try:
        from drake_cassie.control.walking import walking_pd_gains
    except ImportError:
        return None
    return walking_pd_gains()


def _walking_controller_config(name: str):
    """The walking expert's default WalkingControllerConfig, or None (another expert, or the
    walking controller not available)."""
    if name != "walking":
        return None
    try:
        from drake_cassie.control.walking import WalkingControllerConfig
    except ImportError:
        return None
    return WalkingControllerConfig()


def expert_command_slew_limits(name: str) -> list[float] | None:
    """The slew-rate limits an expert shapes its command with (None: it tracks the raw one).

    A new policy observes its expert's shaped command
    (``ObservationConfig.command_slew_limits``).
    """
    config = _walking_controller_config(name)
    return None if config is None else list(config.command_slew_limits)


def expert_heading_error_limit(name: str) -> float | None:
    """How far (rad) an expert holds its desired heading from the robot's (None: unbounded).

    A new policy's reference heading is held as close to the pelvis yaw
    (``ObservationConfig.heading_error_limit``).
    """
    config = _walking_controller_config(name)
    return None if config is None else float(config.heading_error_limit)


def expert_tracking_integrals(name: str) -> list[float] | None:
    """[speed gain, speed limit, yaw-rate gain, yaw-rate limit] of an expert's error integrals.

    A new policy observes integrals with the same gains and limits
    (``ObservationConfig.tracking_integrals``); None for an expert without
    both integrals.
    """
    config = _walking_controller_config(name)
    if config is None or not (config.speed_integral_gain > 0
                              and config.yaw_rate_integral_gain > 0):
        return None
    return [float(config.speed_integral_gain), float(config.speed_integral_limit),
            float(config.yaw_rate_integral_gain), float(config.yaw_rate_integral_limit)]


def check_actor(actor: LeafSystem, plant: MultibodyPlant, policy_period: float, *,
                name: str = "actor") -> None:
    """Raise ExpertError unless ``actor`` has the actor ports and ticks every ``policy_period``."""
    nx = plant.num_positions() + plant.num_velocities()
    for port_name, size in (("command", 4), ("cassie_state", nx)):
        if not actor.HasInputPort(port_name):
            raise ExpertError(f"{name}: missing input port '{port_name}' (size {size})")
        received = actor.GetInputPort(port_name).size()
        if received != size:
            raise ExpertError(f"{name}: input port '{port_name}' has size {received}; "
                              f"expected {size}")
    if not actor.HasOutputPort("motor_position_targets"):
        raise ExpertError(f"{name}: missing output port 'motor_position_targets' (size 10)")
    received = actor.GetOutputPort("motor_position_targets").size()
    if received != 10:
        raise ExpertError(f"{name}: output port 'motor_position_targets' has size {received}; "
                          f"expected 10")
    periodic = actor.GetUniquePeriodicDiscreteUpdateAttribute()
    if periodic is None:
        raise ExpertError(f"{name}: expected one periodic discrete update (period "
                          f"{policy_period} s), found none or several")
    if (abs(periodic.period_sec() - policy_period) > PERIOD_TOLERANCE
            or abs(periodic.offset_sec()) > PERIOD_TOLERANCE):
        raise ExpertError(f"{name}: expected a periodic update every {policy_period} s at "
                          f"offset 0; received period {periodic.period_sec()} s, offset "
                          f"{periodic.offset_sec()} s")
