"""The navigation diagram: planner, command filter, walker, Kalman filter.

::

    LocalPlannerSystem --command--> command_filter (0.5 Hz) --filtered command--> walker
          ^  ^  ^                          |                                      |  |
          |  |  +------ filtered_command --+----> state_estimator <-- measured_outputs
          |  +---------- estimated_state ---------------+                            |
          +------------- pose_world ---------------------------------------------- --+

The walker is whatever ``walker_factory(builder)`` adds to the builder: any
system with an input port ``command`` [vx_d m/s, vy_d m/s, z_d m,
yawrate_d rad/s] and output ports ``measured_outputs`` [vx m/s, vy m/s, z m,
yaw_rate rad/s] and ``pose_world`` [x m, y m, yaw rad] (the walker contract
of ARCHITECTURE.md). The default is the identified surrogate;
``drake_cassie.walkers.MakeWalkerFactory`` adds any walker, the full Cassie
closed loop included (``drake-cassie navigate --walker``). The planner and
the Kalman filter always use the identified ``model``.

Exported ports of the returned diagram: ``pose_world``, ``measured_outputs``,
``command`` (planner output), ``filtered_command`` (walker input),
``estimated_state``, and ``true_outputs`` if the walker has it.
"""

import dataclasses
from dataclasses import field
from typing import Callable

import numpy as np

from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import LogVectorOutput

from drake_cassie.navigation.command_filter import (PAPER_COMMAND_CUTOFF_FREQUENCY_HZ,
                                                    AddCommandFilter)
from drake_cassie.navigation.global_planner import (GlobalPath, GlobalPlannerConfig,
                                                    plan_global_path)
from drake_cassie.navigation.local_planner_system import LocalPlannerSystem
from drake_cassie.navigation.mpc_dcbf import MpcDcbfConfig, MpcDcbfPlanner
from drake_cassie.navigation.scenario import Scenario, check_start_position
from drake_cassie.navigation.state_estimator import (KalmanFilterConfig,
                                                     MakeSurrogateKalmanFilter, steady_state_of)
from drake_cassie.surrogate.walker import SurrogateWalker
from drake_cassie.sysid.model import IdentifiedMimoModel

WalkerFactory = Callable[[DiagramBuilder], System]
"""Adds a walker to the builder and returns it (ports: command -> measured_outputs, pose_world)."""

WALKER_NAME = "walker"
PLANNER_NAME = "local_planner"
COMMAND_FILTER_NAME = "command_filter"
STATE_ESTIMATOR_NAME = "state_estimator"
LOGGED_PORTS = ("pose_world", "measured_outputs", "true_outputs", "command",
                "filtered_command", "estimated_state")


class NavigationConfigError(ValueError):
    """A navigation configuration value is invalid."""


@dataclasses.dataclass
class NavigationConfig:
    """Everything the navigation diagram needs besides the scenario and model.

    Attributes:
        mpc: MPC-DCBF parameters; ``mpc.time_step`` is the planner period
            ``mpc_period`` and ``mpc.safety_buffer`` the obstacle buffer (m).
        kalman: Kalman filter parameters; ``kalman.period`` must divide the
            planner period.
        global_planner: grid A* parameters (clearance >= safety buffer).
        command_cutoff_frequency_hz: command filter corner (Hz; paper: 0.5).
        measurement_noise_std: surrogate sensor noise per output (m/s, m/s,
            m, rad/s), or None for none.
        measurement_period: sensor noise resampling period (s).
        log_period: logging period of the exported signals (s).
        log_signals: add a VectorLogSink "<port>_logger" per exported signal.
        record_plans: keep every plan in the planner records (for plots).
    """

    mpc: MpcDcbfConfig = field(default_factory=MpcDcbfConfig)
    kalman: KalmanFilterConfig = field(default_factory=KalmanFilterConfig)
    global_planner: GlobalPlannerConfig = field(
        default_factory=lambda: GlobalPlannerConfig(clearance=0.2))
    command_cutoff_frequency_hz: float = PAPER_COMMAND_CUTOFF_FREQUENCY_HZ
    measurement_noise_std: list[float] | None = field(
        default_factory=lambda: [0.02, 0.02, 0.005, 0.02])
    measurement_period: float = 0.01
    log_period: float = 0.01
    log_signals: bool = True
    record_plans: bool = False

    @property
    def mpc_period(self) -> float:
        """Planner period (s)."""
        return self.mpc.time_step

    def validate(self) -> None:
        """Raise NavigationConfigError (or MpcConfigError) on an invalid value."""
        self.mpc.validate()
        for name, period in (("kalman.period", self.kalman.period),
                             ("measurement_period", self.measurement_period),
                             ("log_period", self.log_period)):
            if not period > 0.0:
                raise NavigationConfigError(f"{name} must be > 0 s; received {period}")
            ratio = self.mpc_period / period
            if abs(ratio - round(ratio)) > 1e-9:
                raise NavigationConfigError(
                    f"mpc_period {self.mpc_period} s must be a whole multiple of {name} "
                    f"{period} s; ratio is {ratio}")
        if not self.command_cutoff_frequency_hz > 0.0:
            raise NavigationConfigError(f"command_cutoff_frequency_hz must be > 0; "
                                        f"received {self.command_cutoff_frequency_hz}")
        if self.global_planner.clearance < self.mpc.safety_buffer:
            raise NavigationConfigError(
                f"global_planner.clearance {self.global_planner.clearance} m must be >= "
                f"mpc.safety_buffer {self.mpc.safety_buffer} m (else the path may run "
                "through the buffered obstacles)")


def MakeSurrogateWalkerFactory(model: IdentifiedMimoModel, config: NavigationConfig,
                               generator: np.random.Generator | None = None) -> WalkerFactory:
    """A factory adding the identified surrogate (with the config's sensor noise)."""
    if config.measurement_noise_std is not None and generator is None:
        raise ValueError("measurement noise needs an explicit numpy Generator")

    def factory(builder: DiagramBuilder) -> System:
        return builder.AddNamedSystem(WALKER_NAME, SurrogateWalker(
            model, measurement_noise_std=config.measurement_noise_std,
            measurement_period=config.measurement_period, generator=generator))
    return factory


def MakeNavigationDiagram(scenario: Scenario, model: IdentifiedMimoModel,
                          config: NavigationConfig = None, *,
                          walker_factory: WalkerFactory | None = None,
                          start_position=None, global_path: GlobalPath | None = None,
                          initial_command=None,
                          generator: np.random.Generator | None = None) -> Diagram:
    """Wire planner, command filter, walker and Kalman filter into one named diagram.

    Args:
        scenario: the task (validated).
        model: identified surrogate used by the planner and the Kalman filter.
        config: navigation parameters (validated here).
        walker_factory: adds the walker (default: the surrogate, noise from
            ``config``, samples from ``generator``).
        start_position: [x, y] the robot starts from (default: scenario's);
            checked for collision and used to plan the global path.
        global_path: skip the global planner and follow this path.
        initial_command: command held before the first planner update
            (default: stand at the nominal walking height).
        generator: numpy Generator for the default walker's sensor noise.

    Raises:
        ScenarioError: start in collision or goal unreachable.
    """
    config = config or NavigationConfig()
    config.validate()
    start_position = np.asarray(scenario.start.position if start_position is None
                                else start_position, dtype=float)
    check_start_position(scenario, start_position)
    if global_path is None:
        global_path = plan_global_path(scenario, start_position, config.global_planner)
    if initial_command is None:
        initial_command = [0.0, 0.0, scenario.nominal_walking_height, 0.0]
    walker_factory = walker_factory or MakeSurrogateWalkerFactory(model, config, generator)

    builder = DiagramBuilder()
    walker = walker_factory(builder)
    for port_name, kind in (("command", "input"), ("measured_outputs", "output"),
                            ("pose_world", "output")):
        has = walker.HasInputPort(port_name) if kind == "input" else walker.HasOutputPort(port_name)
        if not has:
            raise TypeError(f"the walker '{walker.get_name()}' has no {kind} port '{port_name}' "
                            "(walker contract: command -> measured_outputs, pose_world)")
    planner = MpcDcbfPlanner(model, scenario, config.mpc,
                             filter_cutoff_hz=config.command_cutoff_frequency_hz)
    local_planner = builder.AddNamedSystem(PLANNER_NAME, LocalPlannerSystem(
        planner, global_path, initial_command, record_plans=config.record_plans))
    command_filter = AddCommandFilter(builder, config.command_cutoff_frequency_hz, 4,
                                      COMMAND_FILTER_NAME)
    estimator = builder.AddNamedSystem(STATE_ESTIMATOR_NAME,
                                       MakeSurrogateKalmanFilter(model, config.kalman))

    builder.Connect(local_planner.get_command_output_port(), command_filter.get_input_port())
    builder.Connect(command_filter.get_output_port(), walker.GetInputPort("command"))
    builder.Connect(command_filter.get_output_port(),
                    estimator.GetInputPort("observed_system_input"))
    builder.Connect(walker.GetOutputPort("measured_outputs"),
                    estimator.GetInputPort("observed_system_output"))
    builder.Connect(walker.GetOutputPort("pose_world"), local_planner.get_pose_world_input_port())
    builder.Connect(estimator.GetOutputPort("estimated_state"),
                    local_planner.get_estimated_state_input_port())
    builder.Connect(command_filter.get_output_port(),
                    local_planner.get_filtered_command_input_port())

    sources = {
        "pose_world": walker.GetOutputPort("pose_world"),
        "measured_outputs": walker.GetOutputPort("measured_outputs"),
        "command": local_planner.get_command_output_port(),
        "filtered_command": command_filter.get_output_port(),
        "estimated_state": estimator.GetOutputPort("estimated_state"),
    }
    if walker.HasOutputPort("true_outputs"):
        sources["true_outputs"] = walker.GetOutputPort("true_outputs")
    for name, port in sources.items():
        builder.ExportOutput(port, name)
        if config.log_signals:
            logger = LogVectorOutput(port, builder, config.log_period)
            logger.set_name(f"{name}_logger")
    diagram = builder.Build()
    diagram.set_name("navigation")
    return diagram


def SetNavigationInitialConditions(diagram: Diagram, context, model: IdentifiedMimoModel,
                                   pose_world, command) -> None:
    """Start at ``pose_world`` [x, y, yaw], walking steadily under ``command``.

    Sets the walker (if it has ``SetInitialConditions``), the command filter
    output, the Kalman estimate (the model's steady state for ``command``)
    and the planner's held command.
    """
    command = np.asarray(command, dtype=float)
    walker = diagram.GetSubsystemByName(WALKER_NAME)
    if hasattr(walker, "SetInitialConditions"):
        walker.SetInitialConditions(walker.GetMyMutableContextFromRoot(context), pose_world,
                                    command)
    command_filter = diagram.GetSubsystemByName(COMMAND_FILTER_NAME)
    command_filter.set_initial_output_value(
        command_filter.GetMyMutableContextFromRoot(context), command)
    estimator = diagram.GetSubsystemByName(STATE_ESTIMATOR_NAME)
    estimator.SetEstimate(estimator.GetMyMutableContextFromRoot(context),
                          steady_state_of(model, command), command)
    planner = diagram.GetSubsystemByName(PLANNER_NAME)
    planner.SetInitialCommand(planner.GetMyMutableContextFromRoot(context), command)
