"""Safe navigation of the paper's arch scenario on the identified surrogate (issue 4).

Runs the MPC-DCBF navigation stack (global A* path, MPC-DCBF local planner,
0.5 Hz command filter, Kalman filter) on the paper's four CNN-policy
transfer functions plus world-frame kinematics, with sensor noise, from
randomised initial conditions (seeded), and prints one table row per run:
goal reached, completion time, minimum robot-obstacle clearance (radii
subtracted), minimum clearance to the arch while under it, MPC call time
(median / p95 / max; the whole planner update, assembly included) and
fallbacks. ``--compare-solvers`` also runs the first start with the other
solvers and prints their timing.

Each run is written under ``--results-dir`` as soon as it finishes
(``<solver>/run_<i>.json`` + ``.npz``); a rerun skips finished runs unless
``--overwrite``. The plot of paths, clearances and commands goes to
``--plot`` and the diagram picture to ``diagrams/navigation.{dot,svg}``.

Example (one core, as the timing target is stated):

    taskset -c 0 python -m drake_cassie.experiments.navigate --runs 5 --seed 0
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from drake_cassie import __version__, paths
from drake_cassie.navigation.diagram import NavigationConfig, MakeNavigationDiagram
from drake_cassie.navigation.mpc_dcbf import VALID_SOLVERS
from drake_cassie.navigation.scenario import PAPER_ARCH_SCENARIO_FILE, load_scenario
from drake_cassie.navigation.simulation import simulate_navigation
from drake_cassie.sysid.model import PAPER_CNN_MODEL_FILE, IdentifiedMimoModel

DEFAULT_RESULTS_DIR = paths.REPOSITORY_ROOT / "results" / "navigation"
DEFAULT_PLOT = paths.DIAGRAMS_DIR / "navigation" / "paper_arch_runs.png"
START_POSITION_HALF_RANGE = (0.3, 0.5)  # m, uniform around the scenario start (x, y)
START_YAW_HALF_RANGE = 0.3              # rad
START_SPEED_RANGE = (0.0, 0.3)          # m/s, steady forward walking at t = 0
TARGET_MEDIAN_MS, TARGET_MAX_MS = 10.0, 50.0
LOGGED_FOR_PLOT = ("time", "pose_world", "true_outputs", "measured_outputs", "command",
                   "filtered_command")


def random_initial_condition(seed: int, run_index: int, scenario):
    """Start pose [x, y, yaw] and steady initial command for one run (own Generator)."""
    generator = np.random.default_rng([seed, run_index])
    dx, dy = generator.uniform(-1.0, 1.0, size=2) * START_POSITION_HALF_RANGE
    yaw = scenario.start.yaw + generator.uniform(-1.0, 1.0) * START_YAW_HALF_RANGE
    speed = generator.uniform(*START_SPEED_RANGE)
    pose = [scenario.start.position[0] + dx, scenario.start.position[1] + dy, yaw]
    command = [speed, 0.0, scenario.nominal_walking_height, 0.0]
    return np.array(pose), np.array(command), generator


def run_summary(run, pose, command, solver, seed, run_index) -> dict:
    wall_ms = run.wall_times * 1e3
    return {
        "solver": solver, "seed": seed, "run_index": run_index,
        "start_pose": pose.tolist(), "initial_command": command.tolist(),
        "reached_goal": run.reached_goal, "completion_time": run.completion_time,
        "final_time": run.final_time,
        "min_obstacle_clearance": run.min_obstacle_clearance,
        "min_arch_clearance": run.min_arch_clearance, "time_under_arch": run.time_under_arch,
        "mpc_calls": int(wall_ms.size),
        "mpc_ms_median": float(np.median(wall_ms)), "mpc_ms_p95": float(np.percentile(wall_ms, 95)),
        "mpc_ms_max": float(wall_ms.max()),
        "solver_ms_median": float(np.median(run.solver_times) * 1e3),
        "cpu_ms_median": float(np.median(run.cpu_times) * 1e3),
        "cpu_ms_p95": float(np.percentile(run.cpu_times, 95) * 1e3),
        "cpu_ms_max": float(run.cpu_times.max() * 1e3),
        "num_fallbacks": run.num_fallbacks, "fallback_reasons": run.fallback_reasons,
        "simulation_wall_time": run.simulation_wall_time,
        "package_version": __version__,
    }


def run_or_load(scenario, model, solver, seed, run_index, results_dir: Path, max_time: float,
                overwrite: bool, safety_buffer: float):
    """Run one episode (or load it if already on disk); returns (summary, logs)."""
    directory = results_dir / solver
    directory.mkdir(parents=True, exist_ok=True)
    stem = directory / f"seed{seed}_run{run_index}"
    json_file, npz_file = stem.with_suffix(".json"), stem.with_suffix(".npz")
    if json_file.is_file() and npz_file.is_file() and not overwrite:
        summary = json.loads(json_file.read_text())
        if summary.get("max_time") == max_time and summary.get("safety_buffer") == safety_buffer:
            with np.load(npz_file) as data:
                logs = {key: data[key] for key in data.files}
            return summary, logs, True
    pose, command, generator = random_initial_condition(seed, run_index, scenario)
    config = NavigationConfig()
    config.mpc.solver = solver
    config.mpc.safety_buffer = safety_buffer
    config.global_planner.clearance = max(config.global_planner.clearance, safety_buffer)
    run = simulate_navigation(scenario, model, config, start_pose=pose, initial_command=command,
                              generator=generator, max_time=max_time)
    summary = run_summary(run, pose, command, solver, seed, run_index)
    summary.update(max_time=max_time, safety_buffer=safety_buffer,
                   wall_times_ms=(run.wall_times * 1e3).round(4).tolist(),
                   cpu_times_ms=(run.cpu_times * 1e3).round(4).tolist(),
                   global_path=run.global_path.waypoints.tolist())
    logs = {key: run.logs[key] for key in LOGGED_FOR_PLOT if key in run.logs}
    logs["wall_times_ms"] = run.wall_times * 1e3
    np.savez_compressed(npz_file, **logs)
    temporary = json_file.with_suffix(".json.tmp")
    temporary.write_text(json.dumps(summary, indent=2) + "\n")
    temporary.replace(json_file)
    return summary, logs, False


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
            f"{'yes' if s['reached_goal'] else 'no'} | {completion} | "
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


def plot_runs(scenario, summaries, logs_list, filename: Path, safety_buffer: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    figure = plt.figure(figsize=(14, 10))
    grid = figure.add_gridspec(3, 2, height_ratios=[1.4, 1, 1])
    ax_path = figure.add_subplot(grid[0, :])
    for obstacle in scenario.obstacles:
        ax_path.add_patch(Circle(obstacle.center, obstacle.radius, color="0.4"))
        ax_path.add_patch(Circle(obstacle.center,
                                 obstacle.radius + scenario.robot_radius + safety_buffer,
                                 fill=False, linestyle="--", color="0.5", linewidth=0.8))
    for arch in scenario.arches:
        ax_path.add_patch(Polygon(arch.corners_W(), closed=True, color="tab:orange", alpha=0.3,
                                  label=f"arch (z < {arch.max_walking_height} m)"))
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
    filename.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(filename, dpi=110)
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


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", type=Path, default=PAPER_ARCH_SCENARIO_FILE)
    parser.add_argument("--model", type=Path, default=PAPER_CNN_MODEL_FILE,
                        help="identified model JSON (default: the paper's CNN policy)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--solver", choices=VALID_SOLVERS, default="clarabel")
    parser.add_argument("--safety-buffer", type=float, default=0.15,
                        help="m added to every obstacle radius (default: %(default)s)")
    parser.add_argument("--max-time", type=float, default=60.0, help="s per run")
    parser.add_argument("--compare-solvers", nargs="*", default=None, metavar="SOLVER",
                        help="also run run 0 with these solvers (no names: all others)")
    parser.add_argument("--compare-max-time", type=float, default=60.0,
                        help="s simulated per comparison run")
    parser.add_argument("--ipopt-max-time", type=float, default=1.0,
                        help="s simulated for IPOPT in the comparison (tens of s per solve)")
    parser.add_argument("--results-dir", type=Path, default=DEFAULT_RESULTS_DIR)
    parser.add_argument("--plot", type=Path, default=DEFAULT_PLOT)
    parser.add_argument("--diagrams-dir", type=Path, default=paths.DIAGRAMS_DIR)
    parser.add_argument("--overwrite", action="store_true", help="rerun finished runs")
    args = parser.parse_args(argv)

    scenario = load_scenario(args.scenario)
    model = IdentifiedMimoModel.load_json(args.model)
    print(f"scenario {scenario.name} ({args.scenario.name}), model {args.model.name}, "
          f"solver {args.solver}, safety buffer {args.safety_buffer} m, seed {args.seed}",
          flush=True)
    summaries, logs_list = [], []
    for run_index in range(args.runs):
        start = time.perf_counter()
        summary, logs, cached = run_or_load(scenario, model, args.solver, args.seed, run_index,
                                            args.results_dir, args.max_time, args.overwrite,
                                            args.safety_buffer)
        summaries.append(summary)
        logs_list.append(logs)
        print(f"  run {run_index}: {'loaded' if cached else 'ran'} in "
              f"{time.perf_counter() - start:.1f} s; reached goal {summary['reached_goal']}",
              flush=True)
    print()
    print(format_table(summaries))
    all_ms = np.concatenate([np.asarray(s["wall_times_ms"]) for s in summaries])
    all_cpu = np.concatenate([np.asarray(s["cpu_times_ms"]) for s in summaries])

    def verdict(values):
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
    safe = all(s["min_obstacle_clearance"] > 0.0 for s in summaries)
    print(f"min robot-obstacle clearance > 0 in every run: {'yes' if safe else 'NO'}")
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
            summary, _, cached = run_or_load(scenario, model, solver, args.seed, 0,
                                             args.results_dir, max_time,
                                             args.overwrite, args.safety_buffer)
            rows.append(summary)
            print(f"  {solver}: {'loaded' if cached else 'ran'} in "
                  f"{time.perf_counter() - start:.1f} s", flush=True)
        print(f"\nSolver comparison, run 0 (same start and noise seed):")
        print(format_solver_table(rows))

    plot_runs(scenario, summaries, logs_list, args.plot, args.safety_buffer)
    print(f"\nplot: {args.plot}")
    for path in write_diagram_pictures(scenario, model, args.diagrams_dir):
        print(f"diagram: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
