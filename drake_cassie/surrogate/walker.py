"""The identified surrogate as a walker: AffineSystem blocks plus planar kinematics.

The walker contract (see ARCHITECTURE.md): a Diagram with

    command [vx_d m/s, vy_d m/s, z_d m, yawrate_d rad/s]
        -> SurrogateWalker
        -> measured_outputs [vx m/s, vy m/s, z m, yaw_rate rad/s]  (with optional noise)
        -> pose_world [x m, y m, yaw rad]                          (world frame W)
        -> true_outputs   (measured_outputs without the sensor noise; surrogate only)

Inside: the block-diagonal identified model (``IdentifiedMimoModel``
converted to a Drake ``AffineSystem``: the transfer functions' ``LinearSystem``
plus the constant output offset each channel's fit estimated, so the walker
is the model the fit % scores), a :class:`PlanarKinematics` block
that rotates the heading-frame velocity into W and integrates it,

    d/dt x   = vx cos(yaw) - vy sin(yaw),
    d/dt y   = vx sin(yaw) + vy cos(yaw),
    d/dt yaw = yaw_rate

(the paper prints a simplified form; this is the rotation), and an optional
:class:`MeasurementNoise` on the outputs.
"""

import numpy as np

from pydrake.systems.framework import (BasicVector, Diagram, DiagramBuilder, LeafSystem)

from drake_cassie.sysid.model import IdentifiedMimoModel

VX, VY, Z, YAW_RATE = range(4)
"""Indices of the walker's output vector [vx, vy, z, yaw_rate]."""
POSE_X, POSE_Y, POSE_YAW = range(3)
"""Indices of pose_world [x, y, yaw]."""


class PlanarKinematics(LeafSystem):
    """Integrates a heading-frame velocity into the world-frame planar pose.

    walker_outputs [vx m/s, vy m/s, z m, yaw_rate rad/s] -> PlanarKinematics
        -> pose_world [x m, y m, yaw rad]

    Continuous state: the pose [x, y, yaw] (yaw is not wrapped).
    """

    def __init__(self):
        super().__init__()
        self._walker_outputs_port = self.DeclareVectorInputPort(name="walker_outputs", size=4)
        self._pose_state_index = self.DeclareContinuousState(3)
        self._pose_world_port = self.DeclareStateOutputPort("pose_world", self._pose_state_index)

    def get_walker_outputs_input_port(self):
        return self._walker_outputs_port

    def get_pose_world_output_port(self):
        return self._pose_world_port

    def DoCalcTimeDerivatives(self, context, derivatives):
        outputs = self._walker_outputs_port.Eval(context)
        yaw = context.get_continuous_state_vector().GetAtIndex(POSE_YAW)
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy = outputs[VX], outputs[VY]
        derivatives.get_mutable_vector().SetFromVector(
            [vx * c - vy * s, vx * s + vy * c, outputs[YAW_RATE]])

    def SetPose(self, context, pose_world):
        """Set [x, y, yaw] (m, m, rad) in this system's context."""
        context.SetContinuousState(np.asarray(pose_world, dtype=float))


class MeasurementNoise(LeafSystem):
    """Adds zero-mean Gaussian noise, resampled every ``period`` s and held.

    signal (units of the signal) -> MeasurementNoise -> noisy_signal (same units)

    The samples come from the numpy Generator passed in (no global RNG); the
    current sample is discrete state, so it is part of the context.
    """

    def __init__(self, noise_std, period: float, generator: np.random.Generator):
        super().__init__()
        self._noise_std = np.asarray(noise_std, dtype=float)
        if self._noise_std.ndim != 1 or np.any(self._noise_std < 0.0):
            raise ValueError(f"noise_std must be a vector of values >= 0; received {noise_std}")
        if not period > 0.0:
            raise ValueError(f"period must be > 0 s; received {period}")
        if not isinstance(generator, np.random.Generator):
            raise TypeError(f"generator must be a numpy.random.Generator; "
                            f"received {type(generator).__name__}")
        self._generator = generator
        size = self._noise_std.size
        self._signal_port = self.DeclareVectorInputPort(name="signal", size=size)
        self._noise_state_index = self.DeclareDiscreteState(size)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._ResampleNoise)
        self._noisy_signal_port = self.DeclareVectorOutputPort(
            name="noisy_signal", size=size, calc=self._CalcNoisySignal)

    def get_signal_input_port(self):
        return self._signal_port

    def get_noisy_signal_output_port(self):
        return self._noisy_signal_port

    def _ResampleNoise(self, context, discrete_state):
        sample = self._noise_std * self._generator.standard_normal(self._noise_std.size)
        discrete_state.get_mutable_vector(self._noise_state_index).SetFromVector(sample)

    def _CalcNoisySignal(self, context, output: BasicVector):
        noise = context.get_discrete_state(self._noise_state_index).get_value()
        output.SetFromVector(self._signal_port.Eval(context) + noise)


class SurrogateWalker(Diagram):
    """The identified closed loop as a walker (see the module docstring for ports).

    Args:
        model: the identified 4-channel model, channel order
            [vx, vy, z, yaw_rate]; every channel strictly proper.
        time_period: 0 for a continuous-time model, else its ZOH period (s).
        measurement_noise_std: per-output noise std (m/s, m/s, m, rad/s), or
            None for noise-free measured_outputs.
        measurement_period: noise resampling period (s).
        generator: numpy Generator for the noise (required with noise).
    """

    def __init__(self, model: IdentifiedMimoModel, *, time_period: float = 0.0,
                 measurement_noise_std=None, measurement_period: float = 0.01,
                 generator: np.random.Generator = None):
        super().__init__()
        if model.num_inputs != 4:
            raise ValueError(f"a walker model needs 4 channels [vx, vy, z, yaw_rate]; "
                             f"received {model.num_inputs}: {model.output_names}")
        _, _, _, D = model.to_state_space()
        if np.any(D != 0.0):
            raise ValueError("the surrogate walker needs strictly proper channels (D = 0); "
                             f"received D diagonal {np.diag(D).tolist()}")
        self._model = model
        builder = DiagramBuilder()
        self._identified_model = builder.AddNamedSystem(
            "identified_model", model.to_affine_system(time_period=time_period))
        self._kinematics = builder.AddNamedSystem("planar_kinematics", PlanarKinematics())
        builder.Connect(self._identified_model.get_output_port(),
                        self._kinematics.get_walker_outputs_input_port())
        builder.ExportInput(self._identified_model.get_input_port(), "command")
        if measurement_noise_std is None:
            builder.ExportOutput(self._identified_model.get_output_port(), "measured_outputs")
        else:
            if generator is None:
                raise ValueError("measurement noise needs an explicit numpy Generator")
            noise = builder.AddNamedSystem(
                "measurement_noise",
                MeasurementNoise(measurement_noise_std, measurement_period, generator))
            builder.Connect(self._identified_model.get_output_port(), noise.get_signal_input_port())
            builder.ExportOutput(noise.get_noisy_signal_output_port(), "measured_outputs")
        builder.ExportOutput(self._kinematics.get_pose_world_output_port(), "pose_world")
        builder.ExportOutput(self._identified_model.get_output_port(), "true_outputs")
        builder.BuildInto(self)
        self.set_name("surrogate_walker")

    @property
    def model(self) -> IdentifiedMimoModel:
        return self._model

    def SetInitialConditions(self, context, pose_world, command) -> None:
        """Put the walker at ``pose_world`` [x, y, yaw], at rest under a constant ``command``.

        ``context`` is this diagram's context (use GetMyContextFromRoot).
        """
        A, B, _, _ = self._model.to_state_space()
        command = np.asarray(command, dtype=float)
        state = -np.linalg.solve(A, B @ command)
        if self._identified_model.time_period() > 0.0:
            # A discrete ZOH model has the same equilibrium: (I - Ad)^-1 Bd u.
            Ad, Bd = self._identified_model.A(), self._identified_model.B()
            state = np.linalg.solve(np.eye(Ad.shape[0]) - Ad, Bd @ command)
        model_context = self.GetMutableSubsystemContext(self._identified_model, context)
        if self._identified_model.time_period() > 0.0:
            model_context.SetDiscreteState(state)
        else:
            model_context.SetContinuousState(state)
        self._kinematics.SetPose(self.GetMutableSubsystemContext(self._kinematics, context),
                                 pose_world)


def MakeSurrogateWalker(model: IdentifiedMimoModel, **kwargs) -> SurrogateWalker:
    """Build a :class:`SurrogateWalker` (same arguments); exports command,
    measured_outputs, pose_world and true_outputs."""
    return SurrogateWalker(model, **kwargs)


def AddSurrogateWalker(builder, model: IdentifiedMimoModel, name: str = "walker",
                       **kwargs) -> SurrogateWalker:
    """Add a named :class:`SurrogateWalker` to ``builder``; returns it."""
    return builder.AddNamedSystem(name, SurrogateWalker(model, **kwargs))
