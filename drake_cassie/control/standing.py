"""A standing controller for Cassie: fixed-point posture plus a balance term.

::

    command [vx_d, vy_d, z_d, yaw_rate_d] --+
    cassie_state --------------------------+--> StandingController --> motor_position_targets (10, rad)

It acts through the same interface as the walking controllers and the
learned policy: 10 desired motor positions to the plant's joint PD. Only
z_d (m) of the command is used; the velocities must be zero.

Design. Static equilibria (:mod:`drake_cassie.robot.fixed_point`) are solved
on a grid of pelvis heights at construction; the commanded height picks
(by linear interpolation) the motor positions that hold the pelvis level at
that height and the motor torques that balance gravity and the springs.
Those go to the plant's joint PD as targets, the torques folded in as a
position offset u / kp (identical to a feed-forward torque at rest). On top, a
balance term (ankle strategy) moves the foot-motor targets in proportion
to the horizontal offset and velocity of the whole-body centre of mass from
the centre of the two soles (in the heading frame), so a push or a start
away from the equilibrium is brought back over the feet. It runs as a periodic discrete
update at ``control_period``; its outputs are held in discrete state.
"""


import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from drake_cassie import names
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint, sole_center


@dataclasses.dataclass
class StandingControllerConfig:
    """Gains and rates of the standing controller.

    Attributes:
      control_period: s between controller updates (100 Hz holds the stance
        and the 50 N push as well as 500 Hz, at 20 % less simulation cost).
      heights: pelvis heights (m) of the fixed-point grid.
      com_position_gain: rad of foot-motor target per m of forward CoM
        offset from the sole centres (negative: toes press down when the
        CoM is ahead). Chosen by simulated pushes: with (-2, -0.2) Cassie
        standing at 1.0 m takes a 50 N, 0.2 s forward push at the pelvis;
        with the balance term off it falls under 40 N.
      com_velocity_gain: rad per m/s of forward CoM velocity.
    """

    control_period: float = 0.01
    heights: list[float] = dataclasses.field(
        default_factory=lambda: [0.80, 0.85, 0.90, 0.95, 1.00, 1.02])
    com_position_gain: float = -2.0
    com_velocity_gain: float = -0.2


class StandingController(LeafSystem):
    def __init__(self, plant: MultibodyPlant, config: StandingControllerConfig | None = None):
        super().__init__()
        self._config = config = config or StandingControllerConfig()
        if not config.control_period > 0:
            raise ValueError(f"control_period must be positive; got {config.control_period}")
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        fixed_points = [SolveStandingFixedPoint(plant, h) for h in config.heights]
        self._heights = np.asarray(config.heights)
        self._motor_positions = np.array([fp.motor_positions(plant) for fp in fixed_points])
        self._motor_torques = np.array([fp.motor_torques for fp in fixed_points])
        self._kp = np.array([plant.GetJointActuatorByName(a).get_controller_gains().p
                             for a in names.ACTUATORS])
        if np.any(self._kp <= 0):
            raise ValueError("StandingController needs positive PD stiffness on every motor")
        self._feet = [plant.GetBodyByName(f) for f in names.FOOT_BODIES]
        self._pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._sole_center = sole_center()
        self._foot_index = [names.MOTOR_JOINTS.index(names.leg_name(s, "foot"))
                            for s in names.SIDES]
        nx = plant.num_positions() + plant.num_velocities()
        self._state_port = self.DeclareVectorInputPort("cassie_state", nx)
        self._command_port = self.DeclareVectorInputPort("command", 4)
        initial = self._motor_positions[-2] + self._motor_torques[-2] / self._kp
        self._targets_state = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=config.control_period,
                                                offset_sec=0.0, update=self._update)
        self.DeclareStateOutputPort("motor_position_targets", self._targets_state)

    def posture(self, pelvis_height: float) -> tuple[np.ndarray, np.ndarray]:
        """Fixed-point motor positions (rad) and torques (N*m) at a height (m)."""
        h = float(np.clip(pelvis_height, self._heights[0], self._heights[-1]))
        q = np.array([np.interp(h, self._heights, col) for col in self._motor_positions.T])
        u = np.array([np.interp(h, self._heights, col) for col in self._motor_torques.T])
        return q, u

    def _update(self, context, discrete_state):
        cfg = self._config
        command = self._command_port.Eval(context)
        if not np.all(np.isfinite(command)):
            raise ValueError(f"StandingController: command is not finite: {command}")
        height = command[2]
        q_d, u_ff = self.posture(height)
        x = self._state_port.Eval(context)
        plant, ctx = self._plant, self._plant_context
        plant.SetPositionsAndVelocities(ctx, x)
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        com_v = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        support = np.mean([plant.EvalBodyPoseInWorld(ctx, f).multiply(self._sole_center)
                           for f in self._feet], axis=0)
        R = plant.EvalBodyPoseInWorld(ctx, self._pelvis).rotation().matrix()
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        forward = np.array([np.cos(yaw), np.sin(yaw)])
        offset = float(forward @ (com[:2] - support[:2]))
        velocity = float(forward @ com_v[:2])
        ankle = cfg.com_position_gain * offset + cfg.com_velocity_gain * velocity
        targets = q_d + u_ff / self._kp
        targets[self._foot_index] += ankle
        discrete_state.get_mutable_vector(self._targets_state).SetFromVector(targets)
