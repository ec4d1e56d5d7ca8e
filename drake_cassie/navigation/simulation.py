"""Run one navigation episode and measure it.

:func:`simulate_navigation` builds :func:`MakeNavigationDiagram`, sets the
initial conditions, simulates until the goal is reached (robot centre within
the goal tolerance) or ``max_time`` passes, and returns a
:class:`NavigationRun` with the logs and the figures the paper reports:
goal reached, completion time, minimum robot-obstacle clearance (radii
subtracted), minimum clearance to each arch while under it
(``max_walking_height - z``, using the walker's noise-free outputs when it
has them), the highest pelvis while under an arch, MPC call times and
fallbacks.

A walker that has ``FallReason(root_context)`` (the Cassie walkers) is
checked every ``log_period``; a fall ends the episode (not the process):
``fell_at`` / ``fall_reason`` say when and why.
"""

import collections
import dataclasses
import time

import numpy as np

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from drake_cassie.navigation.diagram import (LOGGED_PORTS, PLANNER_NAME, WALKER_NAME,
                                             NavigationConfig,
                                             MakeNavigationDiagram,
                                             SetNavigationInitialConditions, WalkerFactory)
from drake_cassie.navigation.global_planner import GlobalPath, plan_global_path
from drake_cassie.navigation.scenario import Scenario, check_start_position
from drake_cassie.sysid.model import IdentifiedMimoModel


@dataclasses.dataclass
class NavigationRun:
    """Outcome and logs of one episode (times in s, distances in m).

    Attributes:
        reached_goal: the robot centre came within the goal tolerance.
        completion_time: simulation time at which it did (None if not).
        final_time: simulation time at the end.
        min_obstacle_clearance: min over time and obstacles of the surface
            distance robot cylinder - obstacle cylinder.
        min_arch_clearance: min of max_walking_height - z while the robot's
            cylinder overlaps an arch footprint (None if never under one).
        max_height_under_arch: highest z (m) while any part of the robot's
            cylinder overlaps an arch footprint (None if never under one).
        arch_limit: the lowest max_walking_height of the arches it was
            under (m; None if never under one).
        time_under_arch: total time spent under arches.
        wall_times: (num_updates,) duration of each planner update.
        cpu_times: (num_updates,) process CPU time of each planner update.
        solver_times: (num_updates,) duration of the solver alone.
        num_fallbacks: planner updates that fell back.
        fallback_reasons: count of each "fallback: status" string.
        simulation_wall_time: wall-clock duration of the simulation.
        logs: sample times ("time") and the logged ports (rows = samples).
        global_path: the path followed.
        plans: (time, planned positions) per successful update, if recorded.
        fell_at: simulation time of a fall (s), or None.
        fall_reason: why the walker is down, or None.
    """

    reached_goal: bool
    completion_time: float | None
    final_time: float
    min_obstacle_clearance: float
    min_arch_clearance: float | None
    time_under_arch: float
    wall_times: np.ndarray
    cpu_times: np.ndarray
    solver_times: np.ndarray
    num_fallbacks: int
    fallback_reasons: dict
    simulation_wall_time: float
    logs: dict
    global_path: GlobalPath
    plans: list
    fell_at: float | None = None
    fall_reason: str | None = None
    max_height_under_arch: float | None = None
    arch_limit: float | None = None

    @property
    def outcome(self) -> str:
        """"reached goal at t = ... s", "fell at t = ... s: <reason>" or "timed out at ..."."""
        if self.fell_at is not None:
            return f"fell at t = {self.fell_at:.2f} s: {self.fall_reason}"
        if self.reached_goal:
            return f"reached goal at t = {self.completion_time:.2f} s"
        return f"goal not reached by t = {self.final_time:.2f} s"


def simulate_navigation(scenario: Scenario, model: IdentifiedMimoModel,
                        config: NavigationConfig = None, *, start_pose=None,
                        initial_command=None, generator: np.random.Generator | None = None,
                        max_time: float = 60.0,
                        walker_factory: WalkerFactory | None = None) -> NavigationRun:
    """Simulate one episode; see the module docstring.

    Args:
        start_pose: [x, y, yaw] (default: the scenario's start).
        initial_command: the walker starts in steady state under this command
            (default: standing at the nominal height).
        generator: numpy Generator for the sensor noise.
        max_time: simulation time limit (s).

    Raises:
        ScenarioError: start in collision, goal unreachable.
        ValueError: max_time not a positive finite number.
    """
    if not (np.isfinite(max_time) and max_time > 0.0):
        raise ValueError(f"max_time must be a positive finite number of seconds; "
                         f"received {max_time}")
    config = config or NavigationConfig()
    if start_pose is None:
        start_pose = [*scenario.start.position, scenario.start.yaw]
    start_pose = np.asarray(start_pose, dtype=float)
    if initial_command is None:
        initial_command = [0.0, 0.0, scenario.nominal_walking_height, 0.0]
    check_start_position(scenario, start_pose[:2])
    global_path = plan_global_path(scenario, start_pose[:2], config.global_planner)
    diagram = MakeNavigationDiagram(scenario, model, config, walker_factory=walker_factory,
                                    start_position=start_pose[:2], global_path=global_path,
                                    initial_command=initial_command, generator=generator)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    SetNavigationInitialConditions(diagram, context, model, start_pose, initial_command)
    goal = np.asarray(scenario.goal.position, dtype=float)
    pose_port = diagram.GetOutputPort("pose_world")
    reached = {"time": None}
    fall = {"time": None, "reason": None, "next_check": 0.0}
    fall_reason = getattr(diagram.GetSubsystemByName(WALKER_NAME), "FallReason", None)

    def monitor(root_context):
        now = root_context.get_time()
        if fall_reason is not None and now >= fall["next_check"]:
            fall["next_check"] = now + config.log_period
            reason = fall_reason(root_context)
            if reason is not None:
                fall["time"], fall["reason"] = now, reason
                return EventStatus.ReachedTermination(diagram, f"fell at t = {now:.3f} s")
        pose = pose_port.Eval(root_context)
        if np.linalg.norm(pose[:2] - goal) < scenario.goal.tolerance:
            reached["time"] = now
            return EventStatus.ReachedTermination(diagram, "goal reached")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    integrator = simulator.get_mutable_integrator()
    integrator.set_maximum_step_size(config.log_period)
    simulator.Initialize()
    start = time.perf_counter()
    try:
        simulator.AdvanceTo(max_time)
    except RuntimeError as error:
        if fall_reason is None:
            raise
        # A Cassie walker whose simulation breaks down (e.g. the contact
        # solver after a fall between two checks) ends this episode only.
        reason = fall_reason(context)
        fall["time"] = context.get_time()
        fall["reason"] = reason or f"simulation failed: {str(error).splitlines()[0]}"
    simulation_wall_time = time.perf_counter() - start

    logs = {}
    for name in LOGGED_PORTS:
        if diagram.HasSubsystemNamed(f"{name}_logger"):
            log = diagram.GetSubsystemByName(f"{name}_logger").FindLog(context)
            logs["time"] = log.sample_times().copy()
            logs[name] = log.data().T.copy()
    planner = diagram.GetSubsystemByName(PLANNER_NAME)
    records = planner.records
    fallback_reasons = collections.Counter(f"{r.fallback}: {r.status}" for r in records
                                           if r.fallback is not None)
    positions = logs["pose_world"][:, :2]
    clearance = scenario.obstacle_clearances(positions)
    min_obstacle_clearance = float(clearance.min()) if clearance.size else float("inf")
    heights = logs.get("true_outputs", logs["measured_outputs"])[:, 2]
    arch_clearances, heights_under, limits_under = [], [], []
    time_under_arch = 0.0
    dt = np.diff(logs["time"], append=logs["time"][-1])
    for arch in scenario.arches:
        under = arch.overlaps(positions, scenario.robot_radius)
        if np.any(under):
            arch_clearances.append(float(np.min(arch.max_walking_height - heights[under])))
            heights_under.append(float(np.max(heights[under])))
            limits_under.append(float(arch.max_walking_height))
            time_under_arch += float(np.sum(dt[under]))
    return NavigationRun(
        reached_goal=reached["time"] is not None,
        completion_time=reached["time"],
        final_time=context.get_time(),
        min_obstacle_clearance=min_obstacle_clearance,
        min_arch_clearance=min(arch_clearances) if arch_clearances else None,
        time_under_arch=time_under_arch,
        wall_times=np.array([r.wall_time for r in records]),
        cpu_times=np.array([r.cpu_time for r in records]),
        solver_times=np.array([r.solver_time for r in records]),
        num_fallbacks=sum(1 for r in records if r.fallback is not None),
        fallback_reasons=dict(fallback_reasons),
        simulation_wall_time=simulation_wall_time,
        logs=logs,
        global_path=global_path,
        plans=[(r.time, r.plan_positions) for r in records if r.plan_positions is not None],
        fell_at=fall["time"], fall_reason=fall["reason"],
        max_height_under_arch=max(heights_under) if heights_under else None,
        arch_limit=min(limits_under) if limits_under else None)
