"""The MPC-DCBF local planner as a Drake system, with its fallback policy.

::

    pose_world [x m, y m, yaw rad] ------------------------+
    estimated_state (surrogate model states) --------------+-> LocalPlannerSystem
    filtered_command [vx_d m/s, vy_d m/s, z_d m, yawrate_d rad/s] (the walker's input)
        -> command [vx_d m/s, vy_d m/s, z_d m, yawrate_d rad/s] (to the command filter)

Every ``mpc_period`` seconds (a periodic unrestricted update) it builds the
path reference from the global path (a point moving at the cruise speed
from the robot's projection onto the path; yaw = path heading), solves the
MPC-DCBF warm-started from the previous plan shifted by one step, and holds
the plan's first command until the next update.

A failed or infeasible solve never raises: the planner falls back to the
previous plan's next command (the stored plan is shifted by one step, so
consecutive failures walk along it) while that plan, rolled out from the
current state, stays clear of every buffered obstacle; once it is used up
or would lead into an obstacle from where the walker now is, to a
safe stop (zero velocities and yaw rate, walking height held at its current
filtered value so it does not stand up under an arch) -- except inside an
obstacle's buffered clearance, where it never stops: it steps straight out
of the nearest obstacle ("recover", at ``MpcDcbfConfig.recovery_speed``). Every call is
recorded in :attr:`LocalPlannerSystem.records` with its wall time and, for
fallbacks, the reason.

The previous plan lives in abstract state, so it belongs to the context;
the records are a diagnostic log on the system object.
"""

import dataclasses
import math
import time

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_cassie.navigation.global_planner import GlobalPath
from drake_cassie.navigation.mpc_dcbf import MpcDcbfPlanner, MpcPlan


@dataclasses.dataclass
class PlannerMemory:
    """Abstract state of the planner: the plan to warm-start from / fall back on.

    Attributes:
        plan: last successful plan, shifted once per failed update since; or None.
        consecutive_fallbacks: failed updates since the last success.
    """

    plan: MpcPlan | None = None
    consecutive_fallbacks: int = 0


@dataclasses.dataclass
class PlannerRecord:
    """One planner update.

    Attributes:
        time: simulation time (s).
        wall_time: duration of the whole update: reference, program
            assembly and solve (s).
        cpu_time: CPU time of the process over the same update (s); unlike
            wall_time it does not grow when other processes share the core.
        solver_time: duration of the solver alone (s).
        success: the MPC returned a plan.
        status: solver status or exception text.
        fallback: None on success, else "previous_plan", "safe_stop" or "recover".
        command: the command sent.
        plan_positions: (N+1, 2) planned positions (m) if successful and
            plans are recorded, else None.
    """

    time: float
    wall_time: float
    cpu_time: float
    solver_time: float
    success: bool
    status: str
    fallback: str | None
    command: np.ndarray
    plan_positions: np.ndarray | None = None


def path_reference(global_path: GlobalPath, position, yaw: float, cruise_speed: float,
                   time_step: float, horizon_steps: int) -> np.ndarray:
    """(N+1, 3) [x, y, yaw] reference: a point moving along the path at ``cruise_speed``.

    It starts at the robot's projection onto the path and stops at the path's
    end (the goal). Reference yaw is the path heading, unwrapped to within pi
    of the robot's ``yaw``.
    """
    start = global_path.project(position)
    arc = start + cruise_speed * time_step * np.arange(horizon_steps + 1)
    points = global_path.point_at(arc)
    heading = global_path.heading_at(arc)
    heading = heading + 2.0 * math.pi * np.round((yaw - heading) / (2.0 * math.pi))
    return np.column_stack([points, heading])


class LocalPlannerSystem(LeafSystem):
    """MPC-DCBF local planner (see the module docstring for ports and behaviour).

    Args:
        planner: the MPC-DCBF program (its time_step is the update period).
        global_path: path to follow.
        initial_command: command held before the first update and used for
            the cold-start reference.
        record_plans: keep every plan's positions in the records (for plots).
    """

    def __init__(self, planner: MpcDcbfPlanner, global_path: GlobalPath, initial_command,
                 *, record_plans: bool = False):
        super().__init__()
        self._planner = planner
        self._global_path = global_path
        self._record_plans = record_plans
        self._initial_command = np.asarray(initial_command, dtype=float)
        if self._initial_command.shape != (4,):
            raise ValueError(f"initial_command: expected 4 values; received "
                             f"{self._initial_command.shape}")
        prediction = planner.prediction
        self.mpc_period = planner.config.time_step
        self.records: list[PlannerRecord] = []

        self._pose_world_port = self.DeclareVectorInputPort(name="pose_world", size=3)
        self._estimated_state_port = self.DeclareVectorInputPort(
            name="estimated_state", size=prediction.num_model_states)
        self._filtered_command_port = self.DeclareVectorInputPort(name="filtered_command", size=4)
        self._command_state_index = self.DeclareDiscreteState(self._initial_command)
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(PlannerMemory()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=self.mpc_period, offset_sec=0.0,
                                                    update=self._Update)
        self._command_port = self.DeclareStateOutputPort("command", self._command_state_index)

    # ----- ports -----------------------------------------------------------
    def get_pose_world_input_port(self):
        return self._pose_world_port

    def get_estimated_state_input_port(self):
        return self._estimated_state_port

    def get_filtered_command_input_port(self):
        return self._filtered_command_port

    def get_command_output_port(self):
        return self._command_port

    @property
    def planner(self) -> MpcDcbfPlanner:
        return self._planner

    def SetInitialCommand(self, context, command) -> None:
        """Set the held command (before the first update) in this system's context."""
        context.SetDiscreteState(self._command_state_index, np.asarray(command, dtype=float))

    def _keeps_clear(self, s0, pose, plan) -> bool:
        """True if the plan's remaining inputs, rolled out from the current state, keep
        every buffered obstacle barrier >= 0 (or the state is unknown: trust the plan).

        A plan made before the walker drifted may lead into an obstacle from
        where the walker is now; then braking is safer than following it.
        """
        planner = self._planner
        if s0 is None or planner.num_obstacles == 0:
            return True
        _, positions = planner.prediction.rollout(s0, pose[:2], plan.inputs)
        return bool(np.all(planner.barrier_values(positions[1:]) >= 0.0))

    def _safe_command(self, pose, height: float) -> tuple[np.ndarray, str]:
        """Stand still ("safe_stop"), unless inside an obstacle's buffered clearance:
        then step straight out of the nearest one ("recover") at the recovery speed.

        The recovery velocity is the outward normal of the deepest buffered
        obstacle, rotated into the heading frame and clipped to the input
        bounds; yaw rate zero, height held (it may be under an arch).
        """
        planner, config = self._planner, self._planner.config
        stop = np.array([0.0, 0.0, height, 0.0])
        if planner.num_obstacles == 0 or not np.all(np.isfinite(pose)):
            return stop, "safe_stop"
        barriers = planner.barrier_values(pose[:2])
        deepest = int(np.argmin(barriers))
        if barriers[deepest] >= 0.0:
            return stop, "safe_stop"
        away_W = pose[:2] - planner.obstacle_centers[deepest]
        norm = np.linalg.norm(away_W)
        away_W = away_W / norm if norm > 1e-9 else np.array([math.cos(pose[2]), math.sin(pose[2])])
        c, s = math.cos(pose[2]), math.sin(pose[2])
        away_H = np.array([c * away_W[0] + s * away_W[1], -s * away_W[0] + c * away_W[1]])
        command = np.array([*(config.recovery_speed * away_H), height, 0.0])
        command = np.clip(command, config.input_lower, config.input_upper)
        return command, "recover"

    # ----- update ----------------------------------------------------------
    def _Update(self, context, state):
        pose = self._pose_world_port.Eval(context)
        estimate = self._estimated_state_port.Eval(context)
        filtered = self._filtered_command_port.Eval(context)
        memory: PlannerMemory = context.get_abstract_state(self._memory_index).get_value()
        previous_command = context.get_discrete_state(self._command_state_index).get_value()
        planner, config = self._planner, self._planner.config
        start, cpu_start = time.perf_counter(), time.process_time()
        solution = None
        s0 = None
        try:
            if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(estimate))
                    and np.all(np.isfinite(filtered))):
                raise ValueError("non-finite planner inputs")
            s0 = planner.prediction.initial_state(estimate, filtered, pose[2])
            reference = path_reference(self._global_path, pose[:2], pose[2], config.cruise_speed,
                                       config.time_step, config.horizon_steps)
            solution = planner.solve(s0, pose[:2], reference, memory.plan, previous_command)
            status = solution.status
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as error:
            status = f"exception: {error}"
        wall_time = time.perf_counter() - start
        cpu_time = time.process_time() - cpu_start

        if solution is not None and solution.success:
            new_memory = PlannerMemory(plan=solution.plan, consecutive_fallbacks=0)
            command, fallback = solution.plan.inputs[0].copy(), None
        elif (memory.plan is not None and memory.consecutive_fallbacks < config.horizon_steps - 1
              and self._keeps_clear(s0, pose, memory.plan.shifted())):
            plan = memory.plan.shifted()
            new_memory = PlannerMemory(plan=plan,
                                       consecutive_fallbacks=memory.consecutive_fallbacks + 1)
            command, fallback = plan.inputs[0].copy(), "previous_plan"
        else:
            new_memory = PlannerMemory(plan=None,
                                       consecutive_fallbacks=memory.consecutive_fallbacks + 1)
            height = filtered[2] if np.isfinite(filtered[2]) else planner.nominal_command[2]
            command, fallback = self._safe_command(pose, height)

        self.records.append(PlannerRecord(
            time=context.get_time(),
            wall_time=wall_time, cpu_time=cpu_time,
            solver_time=solution.solver_time if solution is not None else 0.0,
            success=fallback is None, status=status, fallback=fallback, command=command,
            plan_positions=(solution.plan.positions.copy()
                            if self._record_plans and fallback is None else None)))
        state.get_mutable_discrete_state(self._command_state_index).set_value(command)
        state.get_mutable_abstract_state(self._memory_index).set_value(new_memory)
