"""Safe navigation with MPC-DCBF: on the identified surrogate or on Cassie in the loop.

Runs the MPC-DCBF navigation stack (global A* path, MPC-DCBF local planner,
0.5 Hz command filter, Kalman filter) on a scenario, from randomised initial
conditions (seeded), and prints one table row per run: goal reached,
completion time, minimum robot-obstacle clearance (radii subtracted),
minimum clearance to the arch while under it, MPC call time (median / p95 /
max; the whole planner update, assembly included) and fallbacks.

``--walker`` is a walker spec (:mod:`drake_cassie.walkers`):

* ``surrogate:<model .json>`` (the default: the paper's four CNN-policy
  transfer functions plus world-frame kinematics, with sensor noise; the
  start walks steadily at a random speed),
* ``policy:<checkpoint>`` or ``expert``: the full Cassie closed loop; it
  starts standing (its start posture, moved to the run's start pose) and
  the Kalman filter reads Cassie's ``measured_outputs``.

The planner and the Kalman filter use ``--model``, by default the walker's
own identified model (``models/identified/<checkpoint stem | expert>.json``
for Cassie walkers). The planner's command bounds are the walker's command
box (:func:`drake_cassie.walkers.walker_command_box`); the path reference
moves at ``--cruise-speed``, by default the top of the planner model's
identified vx range (0.6 m/s for models of ``drake-cassie identify``: the
model is not a fit beyond it; 1.0 m/s for the paper's). For Cassie walkers
the Kalman filter's measurement noise is Cassie's stepping sway
(``CASSIE_STEPPING_SWAY_STD``), so it estimates the walked mean. A fall ends
its run ("fell at t = ..." in the record) and the next run goes on.
``--command-limits identified`` narrows the planner's vx, vy and yaw-rate
bounds to the planner model's identification range (where it is a fit).
``--margin measured`` replaces the fixed ``--safety-buffer`` in the DCBF by
the per-step margin ``drake_cassie.experiments.navigation_margin`` measured
(``diagrams/navigation/<walker>_margin.json``), and the fixed arch height
margin (``MpcDcbfConfig.arch_height_margin``, 0.03 m) by the measured one
(the walked pelvis height above the planner's prediction: the stride's sway).

Each run is written under ``--results-dir`` as soon as it finishes
(``<scenario>/<walker>/<solver>/seed<seed>_run<i>.json`` + ``.npz``); a rerun skips
finished runs unless ``--overwrite``. One record per run (the issue-28
fields) goes to ``--records`` (default
``diagrams/navigation/closed_loop_runs.json`` for ``paper_arch``, else
``<scenario>_closed_loop_runs.json``), merged with the runs of other
walkers already there, and a picture of every recorded walker's paths to
the same stem ``.png``. The plot of this invocation's paths, clearances and
commands goes to ``--plot`` and the diagram picture to
``diagrams/navigation.{dot,svg}``. ``--compare-solvers`` also runs the
first start with the other solvers and prints their timing.

Examples (one core, as the timing target is stated):

    taskset -c 0 python -m drake_cassie.experiments.navigate --runs 5 --seed 0
    drake-cassie navigate --walker policy:models/policies/mlp_walking --runs 5 --max-time 40
    drake-cassie navigate --walker surrogate:models/identified/mlp_walking.json --runs 5
"""

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from drake_cassie import paths, records, walkers
from drake_cassie.figures import save_figure_png
from drake_cassie.navigation.diagram import (NavigationConfig, NavigationConfigError,
                                             MakeNavigationDiagram)
from drake_cassie.navigation.mpc_dcbf import VALID_SOLVERS, MpcConfigError, MpcDcbfConfig
from drake_cassie.navigation.scenario import (PAPER_ARCH_SCENARIO_FILE, ScenarioError,
                                              load_scenario)
from drake_cassie.navigation.simulation import simulate_navigation
from drake_cassie.sysid.model import PAPER_CNN_MODEL_FILE

DEFAULT_RESULTS_DIR = paths.REPOSITORY_ROOT / "results" / "navigation"
DEFAULT_PLOT = paths.DIAGRAMS_DIR / "navigation" / "paper_arch_runs.png"
DEFAULT_WALKER = f"surrogate:{PAPER_CNN_MODEL_FILE}"
# Std of Cassie's measured_outputs [vx m/s, vy m/s, z m, yaw_rate rad/s]
# about their 1 s moving average (the stepping sway the identified model
# does not predict), measured on no navigation layout: mlp_walking's four
# validation runs of ``drake-cassie compare`` (seed 100, 60 s per channel).
# The Kalman filter's measurement noise for Cassie walkers, so the estimate
# follows the walked mean, not the sway within each step.
CASSIE_STEPPING_SWAY_STD = [0.04, 0.14, 0.006, 0.11]
START_POSITION_HALF_RANGE = (0.3, 0.5)  # m, uniform around the scenario start (x, y)
START_YAW_HALF_RANGE = 0.3              # rad
START_SPEED_RANGE = (0.0, 0.3)          # m/s, steady forward walking at t = 0
TARGET_MEDIAN_MS, TARGET_MAX_MS = 10.0, 50.0
PLANNER_VERSION = 3
"""Runs recorded by an older planner are simulated again (2: the model's output offsets
and the arch limit on the settled height; 3: the offsets as constants of the QP, not a
state, and its rows assembled vectorised: the same plans, a cheaper call)."""
LOGGED_FOR_PLOT = ("time", "pose_world", "true_outputs", "measured_outputs", "command",
                   "filtered_command", "estimated_state")


def random_initial_condition(seed: int, run_index: int, scenario):
    """Start pose [x, y, yaw] and steady initial command for one run (own Generator)."""
    generator = np.random.default_rng([seed, run_index])
    dx, dy = generator.uniform(-1.0, 1.0, size=2) * START_POSITION_HALF_RANGE
    yaw = scenario.start.yaw + generator.uniform(-1.0, 1.0) * START_YAW_HALF_RANGE
    speed = generator.uniform(*START_SPEED_RANGE)
    pose = [scenario.start.position[0] + dx, scenario.start.position[1] + dy, yaw]
    command = [speed, 0.0, scenario.nominal_walking_height, 0.0]
    return np.array(pose), np.array(command), generator


def _repository_relative(path) -> str:
    """``path`` relative to the repository if inside it (portable records), else as given."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(paths.REPOSITORY_ROOT))
    except ValueError:
        return str(path)


def run_summary(run, pose, command, solver, seed, run_index) -> dict:
    wall_ms = run.wall_times * 1e3
    if wall_ms.size == 0:  # a run that ended before the first planner update
        wall_ms = np.array([np.nan])
    cpu = run.cpu_times if run.cpu_times.size else np.array([np.nan])
    return {
        "solver": solver, "seed": seed, "run_index": run_index,
        "start_pose": pose.tolist(), "initial_command": command.tolist(),
        "reached_goal": run.reached_goal, "completion_time": run.completion_time,
        "final_time": run.final_time, "outcome": run.outcome,
        "fell_at": run.fell_at, "fall_reason": run.fall_reason,
        "min_obstacle_clearance": run.min_obstacle_clearance,
        "min_arch_clearance": run.min_arch_clearance, "time_under_arch": run.time_under_arch,
        "max_height_under_arch": run.max_height_under_arch, "arch_limit": run.arch_limit,
        "mpc_calls": int(run.wall_times.size),
        "mpc_ms_median": float(np.median(wall_ms)), "mpc_ms_p95": float(np.percentile(wall_ms, 95)),
        "mpc_ms_max": float(np.max(wall_ms)),
        "solver_ms_median": float(np.median(run.solver_times) * 1e3) if run.solver_times.size
        else float("nan"),
        "cpu_ms_median": float(np.median(cpu) * 1e3),
        "cpu_ms_p95": float(np.percentile(cpu, 95) * 1e3),
        "cpu_ms_max": float(np.max(cpu) * 1e3),
        "num_fallbacks": run.num_fallbacks, "fallback_reasons": run.fallback_reasons,
        "num_safe_stops": sum(count for reason, count in run.fallback_reasons.items()
                              if reason.startswith("safe_stop")),
        "simulation_wall_time": run.simulation_wall_time,
        "real_time_factor": (run.final_time / run.simulation_wall_time
                             if run.simulation_wall_time > 0 else float("nan")),
    }


def closed_loop_record(summary: dict) -> dict:
    """The issue-28 record of one run (walker, planner model, outcome, clearances, timing)."""
    def rounded(value, digits):
        return None if value is None else round(float(value), digits)
    return {
        "walker": summary["walker"], "planner_model": summary["planner_model"],
        "seed": summary["seed"], "run_index": summary["run_index"],
        "margin": summary.get("margin", "fixed"),
        "margin_m": (summary["safety_buffer"] if summary.get("step_margins") is None
                     else round(max(summary["step_margins"]), 3)),
        "margin_per_step_m": (None if summary.get("step_margins") is None
                              else [round(m, 3) for m in summary["step_margins"]]),
        "cruise_speed_m_s": summary.get("cruise_speed"),
        "command_limits": summary.get("command_limits", "box"),
        "reached_goal": bool(summary["reached_goal"]),
        "completion_time_s": rounded(summary["completion_time"], 2),
        "fell_at_s": rounded(summary.get("fell_at"), 2),
        "outcome": summary.get("outcome"),
        "min_clearance_m": rounded(summary["min_obstacle_clearance"], 3),
        "max_pelvis_height_under_arch_m": rounded(summary.get("max_height_under_arch"), 3),
        "arch_limit_m": summary.get("arch_limit"),
        "arch_height_margin_m": (summary.get("arch_height_margin")
                                 if summary.get("arch_height_margin") is not None
                                 else MpcDcbfConfig().arch_height_margin),
        "mpc_ms_median": rounded(summary["mpc_ms_median"], 2),
        "mpc_ms_max": rounded(summary["mpc_ms_max"], 2),
        "fallbacks": summary["num_fallbacks"], "safe_stops": summary.get("num_safe_stops"),
        "wall_s": rounded(summary["simulation_wall_time"], 1),
        "sim_s": rounded(summary["final_time"], 2),
        "real_time_factor": rounded(summary.get("real_time_factor"), 3),
        "start_pose": [round(v, 3) for v in summary["start_pose"]],
        "log_file": summary.get("log_file"),
    }


def write_closed_loop_records(scenario_name: str, records: list[dict], filename: Path) -> list:
    """Merge ``records`` into ``filename`` ({"scenario", "runs"}), replacing same-key runs.

    A run's key is (walker, planner model, seed, run index, margin, margin m,
    command limits).
    Written atomically; returns every run now in the file.
    """
    def key(record):
        return (record["walker"], record["planner_model"], record["seed"],
                record["run_index"], record["margin"], record["margin_m"],
                record.get("command_limits", "box"))
    runs = []
    if filename.is_file():
        existing = json.loads(filename.read_text())
        if existing.get("scenario") == scenario_name:
            runs = existing.get("runs", [])
    new_keys = {key(r) for r in records}
    runs = [r for r in runs if key(r) not in new_keys] + list(records)
    runs.sort(key=lambda r: (r["walker"], r["planner_model"], r["margin"], r["margin_m"],
                             r.get("command_limits", "box"), r["seed"], r["run_index"]))
    filename.parent.mkdir(parents=True, exist_ok=True)
    temporary = filename.with_suffix(".json.tmp")
    temporary.write_text(json.dumps({"scenario": scenario_name, "runs": runs}, indent=1) + "\n")
    temporary.replace(filename)
    return runs


@dataclasses.dataclass
class RunSetup:
    """What one invocation navigates with (shared by its runs).

    Attributes:
        walker: the walker config.
        planner_model_file: identified model of the planner and the Kalman filter.
        solver: MPC solver.
        safety_buffer: obstacle buffer (m).
        max_time: simulated time limit per run (s).
        cruise_speed: speed of the path reference (m/s); None: the planner
            model's identified range (see :func:`identified_cruise_speed`).
        margin: "fixed" (the safety buffer at every plan step) or "measured"
            (the per-step margin of ``margin_file``, see navigation_margin).
        margin_file: the measured margin (default: default_margin_file).
        command_limits: the planner's command bounds: "box" (the walker's
            command box) or "identified" (vx, vy and yaw rate narrowed to the
            planner model's identification range; see identified_command_range).
    """

    walker: walkers.WalkerConfig
    planner_model_file: Path
    solver: str
    safety_buffer: float
    max_time: float
    cruise_speed: float | None = None
    margin: str = "fixed"
    margin_file: Path | None = None
    command_limits: str = "box"

    def step_margins(self) -> list[float] | None:
        """The measured per-step margin (m) with --margin measured, else None."""
        if self.margin == "fixed":
            return None
        from drake_cassie.navigation.margin import load_margin
        return load_margin(self.margin_file or default_margin_file(self.walker),
                           NavigationConfig().mpc.horizon_steps).tolist()

    def arch_height_margin(self) -> float | None:
        """The measured arch height margin (m) with --margin measured, if the file has one."""
        if self.margin == "fixed":
            return None
        from drake_cassie.navigation.margin import load_height_margin
        return load_height_margin(self.margin_file or default_margin_file(self.walker))

    @property
    def walker_spec(self) -> str:
        return walkers.walker_spec(self.walker)

    def cache_key(self) -> dict:
        return {"walker": _spec_for_record(self.walker),
                "planner_model": _repository_relative(self.planner_model_file),
                "max_time": self.max_time, "safety_buffer": self.safety_buffer,
                "cruise_speed": navigation_config(self).mpc.cruise_speed,
                "margin": self.margin, "step_margins": self.step_margins(),
                "arch_height_margin": self.arch_height_margin(),
                "command_limits": self.command_limits, "planner_version": PLANNER_VERSION}


def _spec_for_record(config: walkers.WalkerConfig) -> str:
    if isinstance(config, walkers.PolicyWalkerConfig):
        return f"policy:{_repository_relative(config.checkpoint)}"
    if isinstance(config, walkers.SurrogateWalkerConfig):
        return f"surrogate:{_repository_relative(config.model)}"
    return walkers.walker_spec(config)


def default_margin_file(walker: walkers.WalkerConfig) -> Path:
    """diagrams/navigation/<walker name>_margin.json (``navigation_margin``'s output)."""
    return paths.DIAGRAMS_DIR / "navigation" / f"{walkers.walker_name(walker)}_margin.json"


COMMAND_LIMITS = ("box", "identified")


def identified_command_range(model) -> np.ndarray | None:
    """(4, 2) [low, high] per command channel the model was identified over, or None.

    The excitation's nominal command plus each channel's amplitude range, as
    ``drake-cassie identify`` records them in the channels' provenance.
    """
    ranges = []
    for channel in model.channels:
        provenance = channel.provenance or {}
        nominal, span = provenance.get("nominal_command"), provenance.get("amplitude_range")
        if nominal is None or span is None:
            return None
        index = len(ranges)
        ranges.append([nominal[index] + span[0], nominal[index] + span[1]])
    return np.array(ranges, dtype=float)


def identified_cruise_speed(model) -> float | None:
    """The fastest forward command of the model's identification excitation (m/s), or None.

    ``drake-cassie identify`` records the excitation's nominal command and
    amplitude range in each channel's provenance; the vx channel's nominal
    plus its upper amplitude is where the model stops being a fit.
    """
    provenance = model.channels[0].provenance or {}
    nominal, span = provenance.get("nominal_command"), provenance.get("amplitude_range")
    if nominal is None or span is None:
        return None
    return float(nominal[0] + span[1])


def navigation_config(setup: RunSetup) -> NavigationConfig:
    """The navigation config of a run: solver, buffer, planner bounds = the walker's box, and
    the path's cruise speed (``setup.cruise_speed``, else the planner model's
    identified range, else MpcDcbfConfig's)."""
    config = NavigationConfig()
    config.mpc.solver = setup.solver
    if setup.cruise_speed is not None:
        config.mpc.cruise_speed = setup.cruise_speed
    else:
        identified = identified_cruise_speed(walkers.load_walker_model(setup.planner_model_file))
        if identified is not None:
            config.mpc.cruise_speed = identified
    config.mpc.safety_buffer = setup.safety_buffer
    config.mpc.step_margins = setup.step_margins()
    height_margin = setup.arch_height_margin()
    if height_margin is not None:
        config.mpc.arch_height_margin = height_margin
    config.global_planner.clearance = max(config.global_planner.clearance, setup.safety_buffer)
    box = walkers.walker_command_box(setup.walker)
    if setup.command_limits == "identified":
        identified = identified_command_range(walkers.load_walker_model(setup.planner_model_file))
        if identified is None:
            raise ValueError(f"--command-limits identified: the planner model "
                             f"{setup.planner_model_file} records no identification range")
        # Speeds and yaw rate where the model was fitted (inside the box); the
        # height keeps the box's range, which the arches need.
        for channel in (0, 1, 3):
            box[channel] = [max(box[channel, 0], identified[channel, 0]),
                            min(box[channel, 1], identified[channel, 1])]
    config.mpc.input_lower = box[:, 0].tolist()
    config.mpc.input_upper = box[:, 1].tolist()
    if walkers.is_cassie_walker(setup.walker):
        config.measurement_noise_std = None  # Cassie's own measured outputs
        config.kalman.measurement_noise_std = list(CASSIE_STEPPING_SWAY_STD)
    return config


# Values of cache-key fields that runs recorded before the field existed had.
CACHE_KEY_DEFAULTS = {"margin": "fixed", "step_margins": None, "arch_height_margin": None,
                      "command_limits": "box"}


def draw_scenario(meshcat, scenario) -> None:
    """Pillars as 2 m cylinders and each arch's pelvis-height limit as a translucent slab."""
    from pydrake.geometry import Box, Cylinder, Rgba
    from pydrake.math import RigidTransform, RollPitchYaw
    for obstacle in scenario.obstacles:
        path = f"scenario/{obstacle.name}"
        meshcat.SetObject(path, Cylinder(obstacle.radius, 2.0), Rgba(0.6, 0.4, 0.3, 1.0))
        meshcat.SetTransform(path, RigidTransform([*obstacle.center, 1.0]))
    for arch in scenario.arches:
        path = f"scenario/{arch.name}_pelvis_limit"
        meshcat.SetObject(path, Box(arch.length, arch.width, 0.02), Rgba(0.9, 0.2, 0.2, 0.4))
        meshcat.SetTransform(path, RigidTransform(RollPitchYaw(0.0, 0.0, arch.yaw),
                                                  [*arch.center, arch.max_walking_height]))
    goal = scenario.goal
    meshcat.SetObject("scenario/goal", Cylinder(goal.tolerance, 0.01), Rgba(0.2, 0.8, 0.2, 0.6))
    meshcat.SetTransform("scenario/goal", RigidTransform([*goal.position, 0.005]))


def run_or_load(scenario, setup: RunSetup, seed, run_index, results_dir: Path,
                overwrite: bool, html: Path | None = None):
    """Run one episode (or load it if already on disk); returns (summary, logs, cached).

    ``html``: simulate afresh with Cassie drawn in Meshcat (scenario included)
    and write the recording there as a standalone HTML replay.
    """
    directory = results_dir / scenario.name / walkers.walker_name(setup.walker) / (
        setup.solver + _variant_label(setup))
    directory.mkdir(parents=True, exist_ok=True)
    stem = directory / f"seed{seed}_run{run_index}"
    npz_file = stem.with_suffix(".npz")
    key = dict(setup.cache_key(), scenario=scenario.name)
    if records.run_finished(stem) and not overwrite and html is None:
        logs, summary = records.read_run(stem)
        if all(summary.get(k, CACHE_KEY_DEFAULTS.get(k)) == v for k, v in key.items()):
            return summary, logs, True
    pose, command, generator = random_initial_condition(seed, run_index, scenario)
    config = navigation_config(setup)
    model = walkers.load_walker_model(setup.planner_model_file)
    cassie = walkers.is_cassie_walker(setup.walker)
    meshcat, recorded = None, []
    if cassie:
        command = np.array([0.0, 0.0, scenario.nominal_walking_height, 0.0])  # starts standing
        if html is not None:
            from pydrake.geometry import Meshcat
            meshcat = Meshcat()
            draw_scenario(meshcat, scenario)
        make = walkers.MakeWalkerFactory(setup.walker, meshcat=meshcat)

        def factory(builder):
            walker = make(builder)
            if walker.visualizer is not None:
                walker.visualizer.StartRecording()
                recorded.append(walker.visualizer)
            return walker
    else:
        walker = dataclasses.replace(setup.walker,
                                     measurement_noise_std=config.measurement_noise_std,
                                     measurement_period=config.measurement_period)
        factory = walkers.MakeWalkerFactory(walker, generator=generator)
    run = simulate_navigation(scenario, model, config, start_pose=pose, initial_command=command,
                              generator=generator, max_time=setup.max_time,
                              walker_factory=factory)
    for visualizer in recorded:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        Path(html).parent.mkdir(parents=True, exist_ok=True)
        Path(html).write_text(meshcat.StaticHtml())
        print(f"  wrote the Meshcat replay {html}", flush=True)
    summary = run_summary(run, pose, command, setup.solver, seed, run_index)
    summary.update(key, walker_kind=setup.walker.kind,
                   wall_times_ms=(run.wall_times * 1e3).round(4).tolist(),
                   cpu_times_ms=(run.cpu_times * 1e3).round(4).tolist(),
                   global_path=run.global_path.waypoints.tolist(),
                   log_file=_repository_relative(npz_file))
    logs = {name: run.logs[name] for name in LOGGED_FOR_PLOT if name in run.logs}
    logs["wall_times_ms"] = run.wall_times * 1e3
    head = records.run_sidecar(
        actor=walkers.walker_spec(setup.walker), actor_sha256=walkers.walker_sha256(setup.walker),
        seed=summary.pop("seed"), config=key, wall_time=summary["simulation_wall_time"],
        outcome=summary.pop("outcome"))
    summary = {**head, **summary}
    records.write_run(stem, logs, summary, compressed=True)
    return summary, logs, False


def _reached_cell(summary) -> str:
    if summary.get("fell_at") is not None:
        return f"no (fell at {summary['fell_at']:.2f} s)"
    return "yes" if summary["reached_goal"] else "no"


def format_table(summaries) -> str:
    header = ("| run | start x, y (m), yaw (rad) | reached goal | completion time (s) "
              "| min obstacle clearance (m) | min arch clearance under it (m) "
              "| MPC call wall ms median / p95 / max | MPC call CPU ms median / p95 / max "
              "| fallbacks |")
    lines = [header, "|" + "---|" * 9]
    for s in summaries:
        x, y, yaw = s["start_pose"]
        completion = f"{s['completion_time']:.2f}" if s["completion_time"] is not None else "-"
        arch = f"{s['min_arch_clearance']:.3f}" if s["min_arch_clearance"] is not None else "never under"
        lines.append(
            f"| {s['run_index']} | {x:+.2f}, {y:+.2f}, {yaw:+.2f} | "
            f"{_reached_cell(s)} | {completion} | "
            f"{s['min_obstacle_clearance']:.3f} | {arch} | "
            f"{s['mpc_ms_median']:.1f} / {s['mpc_ms_p95']:.1f} / {s['mpc_ms_max']:.1f} | "
            f"{s['cpu_ms_median']:.1f} / {s['cpu_ms_p95']:.1f} / {s['cpu_ms_max']:.1f} | "
            f"{s['num_fallbacks']} |")
    all_cpu = np.concatenate([np.asarray(s["cpu_times_ms"]) for s in summaries])
    all_ms = np.concatenate([np.asarray(s["wall_times_ms"]) for s in summaries])
    reached = sum(s["reached_goal"] for s in summaries)
    completions = [s["completion_time"] for s in summaries if s["completion_time"] is not None]
    arches = [s["min_arch_clearance"] for s in summaries if s["min_arch_clearance"] is not None]
    lines.append(
        f"| all | {len(summaries)} runs | {reached}/{len(summaries)} | "
        f"{(np.mean(completions) if completions else float('nan')):.2f} (mean) | "
        f"{min(s['min_obstacle_clearance'] for s in summaries):.3f} | "
        f"{(min(arches) if arches else float('nan')):.3f} | "
        f"{np.median(all_ms):.1f} / {np.percentile(all_ms, 95):.1f} / {all_ms.max():.1f} "
        f"({all_ms.size} calls) | "
        f"{np.median(all_cpu):.1f} / {np.percentile(all_cpu, 95):.1f} / {all_cpu.max():.1f} | "
        f"{sum(s['num_fallbacks'] for s in summaries)} |")
    return "\n".join(lines)


def format_solver_table(rows) -> str:
    lines = ["| solver | formulation | reached goal | completion time (s) | min obstacle clearance (m) "
             "| MPC call wall ms median / p95 / max | MPC call CPU ms median / max "
             "| solver-only wall ms median | fallbacks |",
             "|" + "---|" * 9]
    for s in rows:
        formulation = "convex QP per step" if s["solver"] in ("clarabel", "osqp") else \
            "nonlinear, warm-started"
        completion = f"{s['completion_time']:.2f}" if s["completion_time"] is not None else \
            f"- ({s['final_time']:.1f} s simulated)"
        lines.append(
            f"| {s['solver']} | {formulation} | {'yes' if s['reached_goal'] else 'no'} | "
            f"{completion} | {s['min_obstacle_clearance']:.3f} | "
            f"{s['mpc_ms_median']:.1f} / {s['mpc_ms_p95']:.1f} / {s['mpc_ms_max']:.1f} "
            f"({s['mpc_calls']} calls) | {s['cpu_ms_median']:.1f} / {s['cpu_ms_max']:.1f} | "
            f"{s['solver_ms_median']:.1f} | {s['num_fallbacks']} |")
    return "\n".join(lines)


def draw_map(axes, scenario, safety_buffer: float) -> None:
    """Obstacles (with their robot-radius + buffer clearance, dashed) and arch footprints."""
    from matplotlib.patches import Circle, Polygon
    for obstacle in scenario.obstacles:
        axes.add_patch(Circle(obstacle.center, obstacle.radius, color="0.4"))
        axes.add_patch(Circle(obstacle.center,
                              obstacle.radius + scenario.robot_radius + safety_buffer,
                              fill=False, linestyle="--", color="0.5", linewidth=0.8))
    for arch in scenario.arches:
        axes.add_patch(Polygon(arch.corners_W(), closed=True, color="tab:orange", alpha=0.3,
                               label=f"arch '{arch.name}' (z < {arch.max_walking_height} m)"))


def plot_runs(scenario, summaries, logs_list, filename: Path, safety_buffer: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure = plt.figure(figsize=(14, 10))
    grid = figure.add_gridspec(3, 2, height_ratios=[1.4, 1, 1])
    ax_path = figure.add_subplot(grid[0, :])
    draw_map(ax_path, scenario, safety_buffer)
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(summaries), 1)))
    for summary, logs, color in zip(summaries, logs_list, colors):
        pose = logs["pose_world"]
        ax_path.plot(pose[:, 0], pose[:, 1], color=color, linewidth=1.5,
                     label=f"run {summary['run_index']}")
        ax_path.plot(pose[0, 0], pose[0, 1], "o", color=color)
        path = np.array(summary["global_path"])
        ax_path.plot(path[:, 0], path[:, 1], ":", color=color, linewidth=0.8)
    ax_path.plot(*scenario.goal.position, "r*", markersize=14, label="goal")
    ax_path.set_aspect("equal")
    ax_path.set_xlabel("x (m)")
    ax_path.set_ylabel("y (m)")
    ax_path.set_title("Paths (solid), global A* paths (dotted), obstacles + robot radius + "
                      f"{safety_buffer} m buffer (dashed)")
    ax_path.legend(loc="lower right", fontsize=8, ncol=4)

    ax_clear = figure.add_subplot(grid[1, 0])
    ax_height = figure.add_subplot(grid[1, 1])
    for summary, logs, color in zip(summaries, logs_list, colors):
        t = logs["time"]
        clearance = scenario.obstacle_clearances(logs["pose_world"][:, :2]).min(axis=1)
        ax_clear.plot(t, clearance, color=color, label=f"run {summary['run_index']}")
        heights = logs.get("true_outputs", logs["measured_outputs"])[:, 2]
        ax_height.plot(t, heights, color=color)
        for arch in scenario.arches:
            under = arch.overlaps(logs["pose_world"][:, :2], scenario.robot_radius)
            ax_height.fill_between(t, 0.6, 1.05, where=under, color=color, alpha=0.08)
    ax_clear.axhline(0.0, color="r", linewidth=0.8)
    ax_clear.axhline(safety_buffer, color="0.5", linestyle="--", linewidth=0.8,
                     label="safety buffer")
    ax_clear.set_ylabel("min robot-obstacle\nclearance (m)")
    ax_clear.set_xlabel("t (s)")
    ax_clear.legend(fontsize=7)
    for arch in scenario.arches:
        ax_height.axhline(arch.max_walking_height, color="tab:orange",
                          label="arch height limit")
    ax_height.set_ylabel("walking height z (m)\n(shaded: under the arch)")
    ax_height.set_xlabel("t (s)")
    ax_height.set_ylim(0.6, 1.05)
    ax_height.legend(fontsize=7)

    logs = logs_list[0]
    t = logs["time"]
    names = ("vx (m/s)", "vy (m/s)", "z (m)", "yaw rate (rad/s)")
    for index, (row, col) in enumerate(((2, 0), (2, 1))):
        ax = figure.add_subplot(grid[row, col])
        for channel in ((0, 1) if index == 0 else (2, 3)):
            line, = ax.plot(t, logs["command"][:, channel], linewidth=0.8, linestyle=":",
                            label=f"planner {names[channel]}")
            ax.plot(t, logs["filtered_command"][:, channel], color=line.get_color(),
                    linewidth=1.0, linestyle="--", label="after 0.5 Hz LPF")
            ax.plot(t, logs["measured_outputs"][:, channel], color=line.get_color(),
                    linewidth=0.6, alpha=0.6, label="measured")
        ax.set_xlabel("t (s)")
        ax.set_title(f"run {summaries[0]['run_index']}: commands and measured outputs",
                     fontsize=9)
        ax.legend(fontsize=6, ncol=3)
    figure.tight_layout()
    save_figure_png(figure, filename, dpi=110)
    plt.close(figure)


def write_diagram_pictures(scenario, model, directory: Path) -> list[Path]:
    """diagrams/navigation.dot and navigation_detailed.dot (+ .svg), depths 1 and 2."""
    from drake_cassie.experiments.export_diagrams import write_diagram
    diagram = MakeNavigationDiagram(scenario, model, NavigationConfig(log_signals=False),
                                    generator=np.random.default_rng(0))
    written = []
    for suffix, depth in (("", 1), ("_detailed", 2)):
        written += write_diagram(diagram, directory / f"navigation{suffix}", max_depth=depth)
    return written


def format_closed_loop_table(runs) -> str:
    """One row per recorded run (the issue-28 fields), grouped by walker."""
    def number(value, digits=2):
        return "-" if value is None else f"{value:.{digits}f}"
    lines = ["| walker | planner model | margin (m) | seed, run | reached goal | completion (s) | fell at (s) "
             "| min clearance (m) | max pelvis under arch / limit (m) | MPC ms median / max "
             "| fallbacks (safe stops) | wall / sim (s) | real-time factor |",
             "|" + "---|" * 13]
    for r in runs:
        lines.append(
            f"| {r['walker']} | {r['planner_model']} | {r['margin']} {r['margin_m']}"
            f"{'' if r.get('command_limits', 'box') == 'box' else ', ' + r['command_limits'] + ' limits'} | "
            f"{r['seed']}, {r['run_index']} | "
            f"{'yes' if r['reached_goal'] else 'no'} | {number(r['completion_time_s'])} | "
            f"{number(r['fell_at_s'])} | {number(r['min_clearance_m'], 3)} | "
            f"{number(r['max_pelvis_height_under_arch_m'], 3)} / {number(r['arch_limit_m'])} | "
            f"{number(r['mpc_ms_median'], 1)} / {number(r['mpc_ms_max'], 1)} | "
            f"{r['fallbacks']} ({r.get('safe_stops', '-')}) | "
            f"{number(r['wall_s'], 1)} / {number(r['sim_s'], 1)} | "
            f"{number(r.get('real_time_factor'), 2)} |")
    return "\n".join(lines)


def plot_closed_loop_paths(scenario, runs, filename: Path, safety_buffer: float) -> None:
    """Every recorded run's path over the map, one colour per walker."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(12, 5.5))
    draw_map(axes, scenario, safety_buffer)
    def label_of(record):
        limits = record.get("command_limits", "box")
        limits = "" if limits == "box" else f", {limits} limits"
        if record["margin"] == "fixed":
            return f"{record['walker']} (buffer {record['margin_m']} m{limits})"
        return f"{record['walker']} (measured margin, up to {record['margin_m']} m{limits})"
    walker_names = sorted({label_of(r) for r in runs})
    colors = dict(zip(walker_names, plt.cm.tab10(np.arange(len(walker_names)) % 10)))
    labelled = set()
    for record in runs:
        log_file = record.get("log_file")
        if not log_file:
            continue
        log_path = Path(log_file)
        if not log_path.is_absolute():
            log_path = paths.REPOSITORY_ROOT / log_path
        if not log_path.is_file():
            continue
        with np.load(log_path) as data:
            pose = data["pose_world"]
        label = None if label_of(record) in labelled else label_of(record)
        labelled.add(label_of(record))
        color = colors[label_of(record)]
        axes.plot(pose[:, 0], pose[:, 1], color=color, linewidth=1.2, label=label)
        axes.plot(pose[0, 0], pose[0, 1], "o", color=color, markersize=3)
        if record.get("fell_at_s") is not None:
            axes.plot(pose[-1, 0], pose[-1, 1], "x", color=color, markersize=8)
    if scenario.goal is not None:
        axes.plot(*scenario.goal.position, "r*", markersize=14, label="goal")
    axes.set_aspect("equal")
    axes.set(xlabel="x (m)", ylabel="y (m)",
             title=f"{scenario.name}: paths of every recorded run (x: fell); dashed: obstacle "
                   f"+ robot radius + {safety_buffer} m buffer")
    axes.legend(loc="lower right", fontsize=7)
    figure.tight_layout()
    save_figure_png(figure, filename, dpi=110)
    plt.close(figure)


class _UsageError(ValueError):
    pass


def check_arguments(args) -> None:
    """Raise _UsageError naming a bad --runs / --max-time / --safety-buffer value."""
    if args.runs < 1:
        raise _UsageError(f"--runs must be >= 1; received {args.runs}")
    for name in ("max_time", "compare_max_time", "ipopt_max_time"):
        value = getattr(args, name)
        if not (np.isfinite(value) and value > 0.0):
            raise _UsageError(f"--{name.replace('_', '-')} must be a positive finite number of "
                              f"seconds; received {value}")
    if args.cruise_speed is not None and not (np.isfinite(args.cruise_speed)
                                              and args.cruise_speed > 0.0):
        raise _UsageError(f"--cruise-speed must be a positive finite number of m/s; "
                          f"received {args.cruise_speed}")
    if not (np.isfinite(args.safety_buffer) and args.safety_buffer >= 0.0):
        raise _UsageError(f"--safety-buffer must be a finite number of metres >= 0; "
                          f"received {args.safety_buffer}")


def _variant_label(setup: RunSetup) -> str:
    """"" for the default setup, else e.g. "_measured_margin", "_measured_<file stem>",
    "_identified_limits" (results sub-directory and plot suffixes)."""
    label = ""
    if setup.margin != "fixed":
        if setup.margin_file is None or \
                Path(setup.margin_file) == default_margin_file(setup.walker):
            label += "_measured_margin"
        else:
            label += f"_measured_{Path(setup.margin_file).stem}"
    if setup.command_limits != "box":
        label += f"_{setup.command_limits}_limits"
    return label


def default_records_file(scenario_name: str) -> Path:
    directory = paths.DIAGRAMS_DIR / "navigation"
    if scenario_name == "paper_arch":
        return directory / "closed_loop_runs.json"
    return directory / f"{scenario_name}_closed_loop_runs.json"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", type=Path, default=PAPER_ARCH_SCENARIO_FILE)
    parser.add_argument("--walker", default=None,
                        help="walker spec: surrogate:<model .json>, policy:<checkpoint> or "
                             "expert (default: surrogate of --model, else of the paper's CNN "
                             "policy)")
    parser.add_argument("--model", type=Path, default=None,
                        help="identified model JSON of the planner and Kalman filter (default: "
                             "the walker's own; models/identified/<name>.json for Cassie)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--solver", choices=VALID_SOLVERS, default="clarabel")
    parser.add_argument("--safety-buffer", type=float, default=0.15,
                        help="m added to every obstacle radius (default: %(default)s)")
    parser.add_argument("--max-time", type=float, default=60.0, help="s per run")
    parser.add_argument("--command-limits", choices=COMMAND_LIMITS, default="box",
                        help="planner command bounds: the walker's command box, or vx, vy and "
                             "yaw rate narrowed to the planner model's identification range")
    parser.add_argument("--margin", choices=("fixed", "measured"), default="fixed",
                        help="DCBF obstacle margin: the fixed --safety-buffer, or the per-step "
                             "margin measured by drake_cassie.experiments.navigation_margin")
    parser.add_argument("--margin-file", type=Path, default=None,
                        help="measured margin JSON (default: diagrams/navigation/"
                             "<walker>_margin.json)")
    parser.add_argument("--cruise-speed", type=float, default=None,
                        help="m/s of the path reference (default: the top of the planner "
                             "model's identified vx range if recorded, else 1.0)")
    parser.add_argument("--compare-solvers", nargs="*", default=None, metavar="SOLVER",
                        help="also run run 0 with these solvers (no names: all others)")
    parser.add_argument("--compare-max-time", type=float, default=60.0,
                        help="s simulated per comparison run")
    parser.add_argument("--ipopt-max-time", type=float, default=1.0,
                        help="s simulated for IPOPT in the comparison (tens of s per solve)")
    parser.add_argument("--results-dir", type=Path, default=DEFAULT_RESULTS_DIR)
    parser.add_argument("--plot", type=Path, default=None,
                        help="this invocation's plot (default: diagrams/navigation/"
                             "<scenario>_runs.png for the default walker, else "
                             "<scenario>_<walker>_runs.png)")
    parser.add_argument("--records", type=Path, default=None,
                        help="the closed-loop run records JSON (see the description)")
    parser.add_argument("--diagrams-dir", type=Path, default=paths.DIAGRAMS_DIR)
    parser.add_argument("--overwrite", action="store_true", help="rerun finished runs")
    parser.add_argument("--html", type=Path, default=None,
                        help="Cassie walkers: rerun the first run drawn in Meshcat (pillars, "
                             "the arch's pelvis-height limit, the goal) and write a standalone "
                             "HTML replay here, e.g. diagrams/navigation/paper_arch_replay.html")
    args = parser.parse_args(argv)
    prog = parser.prog
    try:
        check_arguments(args)
        scenario = load_scenario(args.scenario)
        if args.walker is None:
            walker = walkers.parse_walker_spec(f"surrogate:{args.model or PAPER_CNN_MODEL_FILE}")
        else:
            walker = walkers.parse_walker_spec(args.walker)
        model_file = Path(args.model) if args.model else walkers.identified_model_file(walker)
        model = walkers.load_walker_model(model_file)
        setup = RunSetup(walker, model_file, args.solver, args.safety_buffer, args.max_time,
                         args.cruise_speed, args.margin, args.margin_file,
                         args.command_limits)
        setup.step_margins()  # a missing or malformed margin file fails here
        # Build the planner once here so a scenario it cannot serve (e.g. an
        # arch below the walker's height range) fails before any simulation.
        from drake_cassie.navigation.mpc_dcbf import MpcDcbfPlanner
        MpcDcbfPlanner(model, scenario, navigation_config(setup).mpc)
    except (_UsageError, walkers.WalkerSpecError, ScenarioError, MpcConfigError,
            NavigationConfigError, FileNotFoundError, ValueError) as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        return 2
    walker_label = walkers.walker_name(walker)
    plot_file = args.plot or (DEFAULT_PLOT if args.walker is None and args.model is None
                              and scenario.name == "paper_arch" else
                              paths.DIAGRAMS_DIR / "navigation" /
                              f"{scenario.name}_{walker_label}{_variant_label(setup)}_runs.png")
    records_file = args.records or default_records_file(scenario.name)
    print(f"scenario {scenario.name} ({args.scenario.name}), walker {setup.walker_spec}, "
          f"planner model {model_file}, solver {args.solver}, safety buffer "
          f"{args.safety_buffer} m, margin {args.margin}, cruise speed {navigation_config(setup).mpc.cruise_speed} "
          f"m/s, seed {args.seed}", flush=True)
    summaries, logs_list = [], []
    for run_index in range(args.runs):
        start = time.perf_counter()
        try:
            summary, logs, cached = run_or_load(
                scenario, setup, args.seed, run_index, args.results_dir, args.overwrite,
                html=args.html if run_index == 0 else None)
        except ScenarioError as error:  # e.g. a randomised start in collision: skip this run
            print(f"  run {run_index}: refused before simulating: {error}", flush=True)
            continue
        summaries.append(summary)
        logs_list.append(logs)
        print(f"  run {run_index}: {'loaded' if cached else 'ran'} in "
              f"{time.perf_counter() - start:.1f} s; {summary.get('outcome')}", flush=True)
    if not summaries:
        print(f"{prog}: error: no run could start", file=sys.stderr)
        return 1
    print()
    print(format_table(summaries))
    all_ms = np.concatenate([np.asarray(s["wall_times_ms"]) for s in summaries])
    all_cpu = np.concatenate([np.asarray(s["cpu_times_ms"]) for s in summaries])

    def verdict(values):
        if values.size == 0:
            return "no MPC calls"
        median_ok = np.median(values) <= TARGET_MEDIAN_MS
        max_ok = values.max() <= TARGET_MAX_MS
        return (f"median {np.median(values):.1f} ms {'met' if median_ok else 'NOT met'}, "
                f"max {values.max():.1f} ms {'met' if max_ok else 'NOT met'}")

    print(f"\nMPC call time target (median <= {TARGET_MEDIAN_MS:.0f} ms, max <= "
          f"{TARGET_MAX_MS:.0f} ms; the paper: 100-200 ms per 2 s plan):")
    print(f"  wall time: {verdict(all_ms)}")
    print(f"  CPU time:  {verdict(all_cpu)}")
    try:
        with open("/proc/loadavg") as loadavg:
            print(f"  (1-min load average at the end: {loadavg.read().split()[0]} on "
                  f"{os.cpu_count()} cores; wall time grows when other processes share the core)")
    except OSError:
        pass
    simulated = sum(s["final_time"] for s in summaries)
    wall = sum(s["simulation_wall_time"] for s in summaries)
    print(f"real-time factor of the full loop (simulated / wall): {simulated / wall:.3f} "
          f"({simulated:.1f} s simulated in {wall:.1f} s)")
    safe = all(s["min_obstacle_clearance"] > 0.0 for s in summaries)
    print(f"min robot-obstacle clearance > 0 in every run: {'yes' if safe else 'NO'}")
    falls = [s for s in summaries if s.get("fell_at") is not None]
    print(f"falls: {len(falls)}" + "".join(f"\n  run {s['run_index']}: {s['outcome']}"
                                          for s in falls))
    fallback_reasons = {}
    for s in summaries:
        for reason, count in s["fallback_reasons"].items():
            fallback_reasons[reason] = fallback_reasons.get(reason, 0) + count
    if fallback_reasons:
        print(f"fallback reasons: {fallback_reasons}")

    if args.compare_solvers is not None:
        others = args.compare_solvers or [s for s in VALID_SOLVERS if s != args.solver]
        rows = [summaries[0]]
        for solver in others:
            start = time.perf_counter()
            max_time = args.ipopt_max_time if solver == "ipopt" else args.compare_max_time
            other = dataclasses.replace(setup, solver=solver, max_time=max_time)
            summary, _, cached = run_or_load(scenario, other, args.seed, 0, args.results_dir,
                                             args.overwrite)
            rows.append(summary)
            print(f"  {solver}: {'loaded' if cached else 'ran'} in "
                  f"{time.perf_counter() - start:.1f} s", flush=True)
        print("\nSolver comparison, run 0 (same start and noise seed):")
        print(format_solver_table(rows))

    plot_runs(scenario, summaries, logs_list, plot_file, args.safety_buffer)
    print(f"\nplot: {plot_file}")
    records = write_closed_loop_records(
        scenario.name, [closed_loop_record(s) for s in summaries], records_file)
    print(f"\nrecords ({len(records)} runs, every walker recorded for {scenario.name}): "
          f"{records_file}")
    print(format_closed_loop_table(records))
    paths_plot = records_file.with_suffix(".png")
    plot_closed_loop_paths(scenario, records, paths_plot, args.safety_buffer)
    print(f"paths of every recorded run: {paths_plot}")
    if args.walker is None:
        for path in write_diagram_pictures(scenario, model, args.diagrams_dir):
            print(f"diagram: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
