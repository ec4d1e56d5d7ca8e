"""Benchmark the sysid toolkit on synthetic data from the paper's four CNN-policy transfer functions.

For each channel (vx, vy, z, yaw rate) of Li et al. (RSS 2022): 500 s at
2 kHz of random steps (0-200 s), random ramps (200-400 s) and a 0 -> 1 Hz
chirp (400-500 s) drive the published transfer function; the measured output
gets white noise (sigma 0.02) plus a 0.05-amplitude 1.25 Hz oscillation (like
stepping). Reported per channel and method: free-run fit % of the recovered
model next to the true model's fit on the same data, the error of the
recovered dominant poles, the 5-step-ahead (2.5 ms) and 5 Hz low-pass fits,
and the wall time of the fit. Peers on the same data: python-control
(Markov parameters + ERA) and nfoursid (PO-MOESP), when installed.

Targets (issue 3): |fit - true fit| <= 0.05 points, dominant poles within
3 %, <= 0.3 s per channel decimated, <= 1.5 s at full rate.

A decoupling demo runs the paired-chirp test on a synthetic 4-channel walker
with an injected rate limit and cross-coupling (see decoupling_demo).

Writes results/benchmark_sysid.json and the PNGs under diagrams/sysid/.
"""

from __future__ import annotations

import os

# The fits do many tiny matrix operations; on a small shared machine BLAS
# threads only add overhead. Must be set before NumPy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg  # noqa: E402
import scipy.signal  # noqa: E402

from drake_cassie import paths  # noqa: E402
from drake_cassie.sysid import _lti, plots  # noqa: E402
from drake_cassie.sysid.analysis import (PAPER_CUTOFF_FREQUENCY_HZ, dominant_poles,  # noqa: E402
                                         estimate_cutoff_frequency, fit_versus_frequency,
                                         pole_relative_errors, run_decoupling_study,
                                         significant_poles)
from drake_cassie.sysid.excitation import ChannelExcitation, CompositeSchedule, composite_excitation  # noqa: E402
from drake_cassie.sysid.fitting import decimate, fit_transfer_function  # noqa: E402
from drake_cassie.sysid.metrics import (PAPER_LOWPASS_CUTOFF_HZ, compare, fit_percent,  # noqa: E402
                                        k_step_ahead_prediction, simulate)
from drake_cassie.sysid.model import IdentifiedTransferFunction, load_paper_cnn_model  # noqa: E402
from drake_cassie.sysid.order_selection import select_order  # noqa: E402

SAMPLE_RATE_HZ = 2000.0            # Hz, the paper's log rate
NOISE_SIGMA = 0.02                 # output units, white measurement noise
OSCILLATION_AMPLITUDE = 0.05       # output units
STEPPING_FREQUENCY_HZ = 1.25       # Hz, Cassie's stepping rate per foot (paper)
PREDICTION_HORIZON_STEPS = 5       # samples at 2 kHz (paper's validation horizon)

# Amplitudes are this benchmark's choice (the paper does not state them).
EXCITATION = {
    "vx": ChannelExcitation("vx_desired", nominal=0.0, amplitude_range=(-1.0, 1.0)),       # m/s
    "vy": ChannelExcitation("vy_desired", nominal=0.0, amplitude_range=(-0.5, 0.5)),       # m/s
    "z": ChannelExcitation("z_desired", nominal=0.98, amplitude_range=(-0.3, 0.3)),        # m
    "yaw_rate": ChannelExcitation("yaw_rate_desired", nominal=0.0, amplitude_range=(-1.0, 1.0)),  # rad/s
}

TARGET_FIT_GAP = 0.05              # fit-% points
TARGET_POLE_ERROR = 0.03           # relative
TARGET_TIME_DECIMATED_S = 0.3
TARGET_TIME_FULL_RATE_S = 1.5


def make_dataset(true_model: IdentifiedTransferFunction, excitation: ChannelExcitation, *,
                 seed: int, duration_scale: float) -> dict:
    """Composite excitation through the true model plus noise and stepping oscillation."""
    rng = np.random.default_rng(seed)
    schedule = CompositeSchedule(step_duration=200.0 * duration_scale,
                                 ramp_duration=200.0 * duration_scale,
                                 chirp_duration=100.0 * duration_scale)
    signal = composite_excitation(SAMPLE_RATE_HZ, amplitude_range=excitation.amplitude_range,
                                  nominal=excitation.nominal, rng=rng, schedule=schedule,
                                  name=excitation.name)
    timepts, inputs = signal.timepts, signal.values[:, 0]
    clean = _lti.simulate_tf(true_model.numerator, true_model.denominator, 1.0 / SAMPLE_RATE_HZ, inputs)
    phase = rng.uniform(0.0, 2.0 * np.pi)
    outputs = (clean + rng.normal(0.0, NOISE_SIGMA, timepts.size)
               + OSCILLATION_AMPLITUDE * np.sin(2.0 * np.pi * STEPPING_FREQUENCY_HZ * timepts + phase))
    return {"timepts": timepts, "inputs": inputs, "outputs": outputs, "clean": clean,
            "chirp": signal.chirp, "seed": seed}


def score(model: IdentifiedTransferFunction, true_model: IdentifiedTransferFunction, data: dict,
          *, output_offset: float, wall_time_s: float, method: str, extra_scores: bool) -> dict:
    """Free-run fit, pole errors and (optionally) 5-step / low-pass fits of a recovered model."""
    t, u, y = data["timepts"], data["inputs"], data["outputs"]
    predicted = simulate(model, t, u, output_offset=output_offset)
    true_fit = fit_percent(y, data["clean"])
    row = {
        "channel": true_model.output_name, "method": method,
        "fit_percent": fit_percent(y, predicted), "true_fit_percent": true_fit,
        "dominant_pole_error": float(np.max(pole_relative_errors(model.poles,
                                                                 dominant_poles(true_model)))),
        "significant_pole_error": float(np.max(pole_relative_errors(
            model.poles, significant_poles(true_model)))),
        "wall_time_s": wall_time_s,
        "poles": [[p.real, p.imag] for p in model.poles],
        "zeros": [[z.real, z.imag] for z in model.zeros],
        "is_stable": model.is_stable,
        "numerator": model.numerator.tolist(), "denominator": model.denominator.tolist(),
    }
    row["fit_gap"] = row["fit_percent"] - true_fit
    if extra_scores:
        k_step = k_step_ahead_prediction(model, t, u, y, PREDICTION_HORIZON_STEPS,
                                         output_offset=output_offset)
        row["five_step_fit_percent"] = fit_percent(y, k_step)
        row["lowpass_fit_percent"], _ = compare(model, t, u, y, output_offset=output_offset,
                                                lowpass_cutoff_hz=PAPER_LOWPASS_CUTOFF_HZ)
        row["true_lowpass_fit_percent"], _ = compare(true_model, t, u, y,
                                                     lowpass_cutoff_hz=PAPER_LOWPASS_CUTOFF_HZ)
    return row


def run_ours(true_model, data, *, fit_sample_rate_hz, repeats):
    """Our fit (SRIVC + output-error refinement); wall time = median over repeats."""
    times, cpu_times, result = [], [], None
    for _ in range(repeats):
        cpu_start = time.process_time()
        result = fit_transfer_function(data["timepts"], data["inputs"], data["outputs"],
                                       true_model.num_poles, true_model.num_zeros,
                                       fit_sample_rate_hz=fit_sample_rate_hz,
                                       input_name=true_model.input_name,
                                       output_name=true_model.output_name,
                                       provenance={"seed": data["seed"], "benchmark": "synthetic"})
        cpu_times.append(time.process_time() - cpu_start)
        times.append(result[1].wall_time_s)
    model, diagnostics = result
    label = "ours 100 Hz" if fit_sample_rate_hz else "ours 2 kHz"
    row = score(model, true_model, data, output_offset=diagnostics.output_offset,
                wall_time_s=statistics.median(times), method=label,
                extra_scores=fit_sample_rate_hz is not None)
    row["cpu_time_s"] = statistics.median(cpu_times)
    row["warnings"] = diagnostics.warnings
    return row, model, diagnostics


def _continuous_from_zoh(Ad, Bd, Cd, Dd, dt) -> IdentifiedTransferFunction | None:
    """Inverse ZOH (matrix logarithm) of a discrete model; None if it has no real logarithm."""
    eigenvalues = np.linalg.eigvals(Ad)
    if np.any((np.abs(eigenvalues.imag) < 1e-12) & (eigenvalues.real <= 0.0)):
        return None
    Ac = scipy.linalg.logm(Ad) / dt
    if np.max(np.abs(Ac.imag)) > 1e-6 * max(1.0, np.max(np.abs(Ac))):
        return None
    Ac = Ac.real
    Bc = np.linalg.solve(Ad - np.eye(Ad.shape[0]), Ac @ Bd)
    numerator, denominator = scipy.signal.ss2tf(Ac, Bc, Cd, Dd)
    return IdentifiedTransferFunction(numerator[0], denominator, "u", "y")


def _score_peer(model, true_model, data, wall_time, method, note, cpu_time):
    if model is None:
        return {"cpu_time_s": cpu_time, "channel": true_model.output_name, "method": method, "fit_percent": float("nan"),
                "true_fit_percent": fit_percent(data["outputs"], data["clean"]),
                "fit_gap": float("nan"), "dominant_pole_error": float("nan"),
                "significant_pole_error": float("nan"), "wall_time_s": wall_time,
                "note": "no continuous-time equivalent"}
    model.input_name, model.output_name = true_model.input_name, true_model.output_name
    free_run = simulate(model, data["timepts"], data["inputs"])
    offset = float(np.mean(data["outputs"] - free_run))   # best constant offset
    row = score(model, true_model, data, output_offset=offset, wall_time_s=wall_time,
                method=method, extra_scores=False)
    row["note"] = note
    row["cpu_time_s"] = cpu_time
    return row


def run_python_control(true_model, data, *, rate_hz=20.0, markov_length=200):
    """python-control: Markov parameters by least squares, then ERA of the model order."""
    import control
    factor = int(round(SAMPLE_RATE_HZ / rate_hz))
    start, cpu_start = time.perf_counter(), time.process_time()
    u = decimate(data["inputs"], factor)
    y = decimate(data["outputs"], factor)
    markov = control.markov(y - y[0], u - u[0], markov_length)
    half = markov_length // 2 - 1
    system, _ = control.eigensys_realization(markov, true_model.num_poles, m=half, n=half,
                                             dt=1.0 / rate_hz)
    wall_time, cpu_time = time.perf_counter() - start, time.process_time() - cpu_start
    model = _continuous_from_zoh(np.asarray(system.A), np.asarray(system.B), np.asarray(system.C),
                                 np.asarray(system.D), 1.0 / rate_hz)
    return _score_peer(model, true_model, data, wall_time, f"python-control ERA {rate_hz:g} Hz",
                       f"control {control.__version__}, {markov_length} Markov parameters", cpu_time)


def run_nfoursid(true_model, data, *, rate_hz=10.0, block_rows=20):
    """nfoursid: PO-MOESP subspace identification (memory ~ N^2, so a coarse rate)."""
    import nfoursid
    import pandas
    from nfoursid.nfoursid import NFourSID
    factor = int(round(SAMPLE_RATE_HZ / rate_hz))
    start, cpu_start = time.perf_counter(), time.process_time()
    u = decimate(data["inputs"], factor)
    y = decimate(data["outputs"], factor)
    frame = pandas.DataFrame({"u": u - u[0], "y": y - y[0]})
    identifier = NFourSID(frame, output_columns=["y"], input_columns=["u"], num_block_rows=block_rows)
    identifier.subspace_identification()
    system, _ = identifier.system_identification(rank=true_model.num_poles)
    wall_time, cpu_time = time.perf_counter() - start, time.process_time() - cpu_start
    model = _continuous_from_zoh(system.a, system.b, system.c, system.d, 1.0 / rate_hz)
    version = getattr(nfoursid, "__version__", "installed")
    return _score_peer(model, true_model, data, wall_time, f"nfoursid {rate_hz:g} Hz",
                       f"nfoursid {version}, {block_rows} block rows", cpu_time)


def format_table(rows) -> str:
    """Fixed-width results table."""
    header = (f"{'channel':<9} {'method':<24} {'fit %':>8} {'true %':>8} {'gap':>7} "
              f"{'dom.pole':>9} {'all poles':>9} {'5-step %':>9} {'LP5Hz %':>8} {'wall s':>7} {'cpu s':>6}")
    lines = [header, "-" * len(header)]
    for row in rows:
        def number(key, fmt):
            value = row.get(key)
            return format(value, fmt) if value is not None and np.isfinite(value) else "-"
        lines.append(
            f"{row['channel']:<9} {row['method']:<24} {number('fit_percent', '8.3f'):>8} "
            f"{number('true_fit_percent', '8.3f'):>8} {number('fit_gap', '+7.3f'):>7} "
            f"{number('dominant_pole_error', '8.2%'):>9} {number('significant_pole_error', '8.2%'):>9} "
            f"{number('five_step_fit_percent', '9.3f'):>9} {number('lowpass_fit_percent', '8.3f'):>8} "
            f"{number('wall_time_s', '7.3f'):>7} {number('cpu_time_s', '6.3f'):>6}")
    return "\n".join(lines)


def check_targets(rows) -> list[str]:
    """One PASS/FAIL line per target and channel for our two configurations.

    Time targets are judged on wall time, as the issue states; CPU time of
    the process is shown beside it because the machine is shared.
    """
    lines = []
    for row in rows:
        if not row["method"].startswith("ours"):
            continue
        time_target = TARGET_TIME_DECIMATED_S if "100 Hz" in row["method"] else TARGET_TIME_FULL_RATE_S
        checks = [
            (f"|fit gap| <= {TARGET_FIT_GAP}", abs(row["fit_gap"]) <= TARGET_FIT_GAP, ""),
            (f"dominant poles <= {TARGET_POLE_ERROR:.0%}",
             row["dominant_pole_error"] <= TARGET_POLE_ERROR, ""),
            (f"wall time <= {time_target} s", row["wall_time_s"] <= time_target,
             f" (cpu {row['cpu_time_s']:.3f} s: {'PASS' if row['cpu_time_s'] <= time_target else 'FAIL'})"),
        ]
        lines.append(f"{row['channel']:<9} {row['method']:<12} " + "  ".join(
            f"{name}: {'PASS' if ok else 'FAIL'}{extra}" for name, ok, extra in checks))
    return lines


DEMO_RATE_LIMIT = 2.0 * np.pi * PAPER_CUTOFF_FREQUENCY_HZ * 1.0   # m/s^2: a 1 m/s chirp saturates at 0.6 Hz
DEMO_COUPLING_GAIN = 0.2                                          # (m/s) per (rad/s), yaw rate -> vx


def decoupling_demo(paper, *, seed: int, sample_rate_hz: float = 100.0):
    """Decoupling test on a synthetic 4-channel walker with known defects.

    The walker is the paper's diagonal model plus two injected defects, so
    the table has something to find: a rate limit on vx_desired (linearity
    breaks above ~0.6 Hz for a 1 m/s chirp) and a coupling of
    yaw_rate_desired into vx through 0.2 * 2 / (s + 2). Outputs get the same
    noise and 1.25 Hz oscillation as the main benchmark.
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / sample_rate_hz
    channels = [EXCITATION[name] for name in paper.output_names]

    def walker(timepts, inputs):
        commands = inputs.copy()
        step = DEMO_RATE_LIMIT * dt
        limited = commands[:, 0].copy()
        for k in range(1, limited.size):
            limited[k] = limited[k - 1] + np.clip(commands[k, 0] - limited[k - 1], -step, step)
        commands[:, 0] = limited
        outputs = np.column_stack([
            _lti.simulate_tf(c.numerator, c.denominator, dt, commands[:, k])
            for k, c in enumerate(paper.channels)])
        outputs[:, 0] += DEMO_COUPLING_GAIN * _lti.simulate_tf([2.0], [1.0, 2.0], dt, commands[:, 3])
        phase = rng.uniform(0.0, 2.0 * np.pi, 4)
        outputs += rng.normal(0.0, NOISE_SIGMA, outputs.shape)
        outputs += OSCILLATION_AMPLITUDE * np.sin(2.0 * np.pi * STEPPING_FREQUENCY_HZ * timepts[:, None] + phase)
        return outputs

    orders = [(c.num_poles, c.num_zeros) for c in paper.channels]
    table, _ = run_decoupling_study(walker, channels, orders, sample_rate_hz=sample_rate_hz,
                                    duration=100.0, lead_in=5.0,
                                    output_names=paper.output_names)
    return table


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration-scale", type=float, default=1.0,
                        help="scale the 500 s record (1.0 = the issue's benchmark)")
    parser.add_argument("--seed", type=int, default=0, help="base seed (channel k uses seed + k)")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats per fit (median)")
    parser.add_argument("--skip-full-rate", action="store_true", help="skip the 2 kHz fits")
    parser.add_argument("--skip-peers", action="store_true", help="skip python-control / nfoursid")
    parser.add_argument("--skip-order-selection", action="store_true")
    parser.add_argument("--output", type=Path,
                        default=paths.REPOSITORY_ROOT / "results" / "benchmark_sysid.json")
    parser.add_argument("--diagrams", type=Path, default=paths.DIAGRAMS_DIR / "sysid",
                        help="where the PNGs go ('' to skip plots)")
    args = parser.parse_args(argv)

    paper = load_paper_cnn_model()
    rows, recovered, datasets, selections, cutoffs, curves = [], {}, {}, {}, {}, {}
    for index, true_model in enumerate(paper.channels):
        name = true_model.output_name
        data = make_dataset(true_model, EXCITATION[name], seed=args.seed + index,
                            duration_scale=args.duration_scale)
        datasets[name] = data
        row, model, diagnostics = run_ours(true_model, data, fit_sample_rate_hz=100.0,
                                           repeats=args.repeats)
        rows.append(row)
        recovered[name] = (model, diagnostics)
        if not args.skip_full_rate:
            rows.append(run_ours(true_model, data, fit_sample_rate_hz=None,
                                 repeats=args.repeats)[0])
        if not args.skip_peers:
            for peer in (run_python_control, run_nfoursid):
                try:
                    rows.append(peer(true_model, data))
                except ImportError as error:
                    print(f"[skip] {peer.__name__}: {error}")
        # Linearity versus frequency on the chirp segment (the data are linear:
        # any drop here comes from the falling signal-to-noise ratio).
        curve = fit_versus_frequency(model, data["timepts"], data["inputs"], data["outputs"],
                                     data["chirp"], window_duration=10.0 * args.duration_scale,
                                     output_offset=diagnostics.output_offset)
        curves[name] = curve
        cutoffs[name] = estimate_cutoff_frequency(curve)
        if not args.skip_order_selection:
            start = time.perf_counter()
            selection = select_order(data["timepts"], data["inputs"], data["outputs"], max_poles=5,
                                     input_name=true_model.input_name, output_name=name)
            selections[name] = {"table": selection.table(), "rows": selection.to_rows(),
                                "chosen": list(selection.chosen.structure),
                                "wall_time_s": time.perf_counter() - start}

    decoupling = decoupling_demo(paper, seed=args.seed + 100)
    table = format_table(rows)
    print(f"Synthetic data: {500 * args.duration_scale:g} s at {SAMPLE_RATE_HZ:g} Hz per channel, "
          f"white noise sigma {NOISE_SIGMA}, {OSCILLATION_AMPLITUDE} x sin(2 pi {STEPPING_FREQUENCY_HZ} t)")
    print("fit % = free-run (MATLAB compare); gap = fit - true model's fit; dom.pole / all poles = "
          "max relative error of the dominant / all significant true poles; 5-step = 2.5 ms ahead "
          "with Kalman reset; LP5Hz = measured output low-passed at 5 Hz")
    print(table)
    print()
    print("Targets:")
    for line in check_targets(rows):
        print("  " + line)
    print()
    print("Estimated linearity cutoff on the chirp (fit drop of 10 points; data are linear): " +
          ", ".join(f"{k}: {v:.2f} Hz" if np.isfinite(v) else f"{k}: none" for k, v in cutoffs.items()))
    for name, selection in selections.items():
        print(f"\nOrder selection, {name} (true: {paper.channel(name).num_poles} poles, "
              f"{paper.channel(name).num_zeros} zeros; {selection['wall_time_s']:.1f} s):")
        print(selection["table"])

    print("\nDecoupling demo (synthetic walker: paper model + rate limit on vx_desired + "
          f"{DEMO_COUPLING_GAIN} yaw_rate_desired -> vx coupling), fit %:")
    print(decoupling.format())
    print(decoupling.format(before_cutoff=True))

    results = {
        "description": "sysid benchmark on synthetic data from the paper's CNN-policy transfer functions",
        "settings": {"duration_s": 500 * args.duration_scale, "sample_rate_hz": SAMPLE_RATE_HZ,
                     "noise_sigma": NOISE_SIGMA, "oscillation_amplitude": OSCILLATION_AMPLITUDE,
                     "oscillation_hz": STEPPING_FREQUENCY_HZ, "seed": args.seed,
                     "excitation": {k: {"nominal": v.nominal, "amplitude_range": list(v.amplitude_range)}
                                    for k, v in EXCITATION.items()}},
        "environment": {"python": platform.python_version(), "numpy": np.__version__,
                        "scipy": scipy.__version__, "machine": platform.machine(),
                        "cpu_count": os.cpu_count()},
        "rows": rows, "table": table, "targets": check_targets(rows),
        "cutoff_hz": {k: (v if np.isfinite(v) else None) for k, v in cutoffs.items()},
        "fit_versus_frequency": {k: c.to_rows() for k, c in curves.items()},
        "order_selection": selections,
        "decoupling_demo": decoupling.to_dict(),
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2, default=float) + "\n")
    print(f"\nwrote {args.output}")

    if str(args.diagrams):
        write_plots(args.diagrams, paper, recovered, datasets, curves, cutoffs, decoupling)


def write_plots(directory: Path, paper, recovered, datasets, curves, cutoffs, decoupling):
    """The four figures of the issue, for the recovered models."""
    data, (model, diagnostics) = datasets["vx"], recovered["vx"]
    predicted = simulate(model, data["timepts"], data["inputs"], output_offset=diagnostics.output_offset)
    end = data["timepts"][-1]
    written = [
        plots.plot_measured_vs_predicted(
            data["timepts"], data["outputs"], predicted, directory / "measured_vs_predicted_vx.png",
            title="vx: synthetic measurement vs recovered model (ramps -> chirp)",
            fit_percent=diagnostics.fit_percent, output_label="vx (m/s)",
            time_window=(0.76 * end, 0.9 * end)),
    ]
    models, labels, styles = [], [], []
    for true_model in paper.channels:
        models += [true_model, recovered[true_model.output_name][0]]
        labels += [f"{true_model.output_name} paper", f"{true_model.output_name} recovered"]
        styles += ["-", "--"]
    written.append(plots.plot_pole_zero_map(
        models, directory / "pole_zero_map.png", labels=labels, group_size=2,
        title="Paper (x, o) vs recovered (+, square): poles, zeros"))
    written.append(plots.plot_bode(models, directory / "bode.png", labels=labels, styles=styles,
                                   title="Paper (solid) vs recovered (dashed)"))
    written.append(plots.plot_fit_versus_frequency(
        list(curves.values()), directory / "fit_vs_frequency.png", labels=list(curves),
        cutoffs_hz=[cutoffs[k] for k in curves], reference_cutoff_hz=PAPER_CUTOFF_FREQUENCY_HZ,
        title="Recovered models on 10 s chirp windows (linear synthetic data)"))
    written.append(plots.plot_decoupling_table(
        decoupling, directory / "decoupling_demo.png",
        title="Decoupling demo (injected yaw -> vx coupling)"))
    written.append(plots.plot_decoupling_table(
        decoupling, directory / "decoupling_demo_before_cutoff.png", before_cutoff=True,
        title=f"Decoupling demo, before the chirp reaches {decoupling.cutoff_hz:g} Hz"))
    for path in written:
        print(f"wrote {path} ({path.stat().st_size // 1024} kB)")


if __name__ == "__main__":
    main()
