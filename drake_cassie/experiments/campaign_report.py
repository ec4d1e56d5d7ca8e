"""The campaign's Markdown report, written from its ``analysis.json`` files only.

    python -m drake_cassie.experiments.campaign_report results/campaign/*/analysis.json
        [--output diagrams/campaign/report.md]

(``drake-cassie campaign`` writes it at the end of a campaign.) One
section per actor and nominal command: the identified transfer functions
and their structure, fit % on the identification record and on the
validation records, the cutoff from the chirps, the decoupling table; then
a table across actors (fit %, cutoff, stable / minimum phase per channel)
to compare e.g. training stages. Every number is read from the files; a
figure the records could not support reads "n/c" with its reason listed
below the table.
"""

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_cassie import names, paper_figures
from drake_cassie.figures import save_figure_png
from drake_cassie.paths import DIAGRAMS_DIR
from drake_cassie.records import write_json_atomic

DEFAULT_REPORT_FILE = DIAGRAMS_DIR / "campaign" / "report.md"
NOT_COMPUTED_CELL = "n/c"


PAPER_NOT_REPORTED = "-"


def _published(value) -> str:
    return PAPER_NOT_REPORTED if value is None else f"{value:g}"


def _number(value, digits: int = 2) -> str:
    return NOT_COMPUTED_CELL if value is None else f"{value:.{digits}f}"


def _yes_no(value) -> str:
    return NOT_COMPUTED_CELL if value is None else ("yes" if value else "no")


def _roots(values) -> str:
    if not values:
        return "none"
    return ", ".join(f"{re:.3g}" if abs(im) < 1e-12 else f"{re:.3g}{im:+.3g}j"
                     for re, im in values)


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(row) + " |" for row in rows] + [""])


class _Notes:
    """Reasons for "n/c" cells, listed under the table they belong to."""

    def __init__(self):
        self.lines: list[str] = []

    def cell(self, figures: dict, text: str, where: str) -> str:
        if figures.get("status") == "ok":
            return text
        self.lines.append(f"- {where}: {figures.get('reason', 'not computed')}")
        return NOT_COMPUTED_CELL

    def flush(self) -> list[str]:
        lines, self.lines = self.lines + ([""] if self.lines else []), []
        return lines


def _identification_section(nominal: dict, notes: _Notes) -> list[str]:
    rows = []
    for channel in nominal["channels"]:
        figures = channel["identification"]
        where = f"{channel['channel']} identification"
        if figures["status"] != "ok":
            rows.append([channel["channel"], notes.cell(figures, "", where)]
                        + [NOT_COMPUTED_CELL] * 11)
            continue
        structure, fits = figures["structure"], figures["fit_percent"]
        cutoff = figures["composite_chirp_cutoff_hz"]
        cutoff_cell = _number(cutoff) if cutoff is not None else (
            f"{NOT_COMPUTED_CELL} ({figures['composite_chirp_cutoff_note']})"
            if figures["composite_chirp_cutoff_note"] else NOT_COMPUTED_CELL)
        rows.append([channel["channel"],
                     "no" if figures["fell_at"] is None else f"{figures['fell_at']:.1f} s",
                     f"`{structure['transfer_function']}`", _roots(structure["poles"]),
                     _roots(structure["zeros"]), _number(structure["dc_gain"], 3),
                     _number(structure["bandwidth_hz"], 3), _yes_no(structure["is_stable"]),
                     _yes_no(structure["is_minimum_phase"]), _number(fits["raw"]),
                     _number(fits["lowpassed"]), _number(fits["stride_averaged"]), cutoff_cell])
    header = ["channel", "fell", "G(s)", "poles (rad/s)", "zeros (rad/s)", "DC gain",
              "bandwidth (Hz)", "stable", "min. phase", "fit %", "5 Hz LP fit %",
              "stride fit %", "cutoff on its chirp (Hz)"]
    return (["**Identification** (composite record; free-run fit %)", ""]
            + _table(header, rows) + notes.flush())


def _validation_section(nominal: dict, notes: _Notes, horizon: int) -> list[str]:
    rows = []
    for channel in nominal["channels"]:
        for kind, study in channel["validation"].items():
            for record in study["records"]:
                where = f"{channel['channel']} {kind} seed {record['seed']}"
                if record["status"] != "ok":
                    rows.append([channel["channel"], kind, str(record["seed"]),
                                 notes.cell(record, "", where)] + [NOT_COMPUTED_CELL] * 3)
                    continue
                fits = record["fit_percent"]
                rows.append([channel["channel"], kind, str(record["seed"]),
                             _number(fits["raw"]), _number(fits["lowpassed"]),
                             _number(fits["stride_averaged"]),
                             _number(record["k_step_fit_percent"])])
    header = ["channel", "record", "seed", "fit %", "5 Hz LP fit %", "stride fit %",
              f"{horizon}-step-ahead fit %"]
    return (["**Validation** (fresh records never fitted)", ""] + _table(header, rows)
            + notes.flush())


def _chirp_section(nominal: dict, notes: _Notes) -> list[str]:
    rows, frequencies = [], None
    for channel in nominal["channels"]:
        summary = channel["chirps"]["summary"]
        where = f"{channel['channel']} chirps"
        for record in channel["chirps"]["per_seed"]:
            if record["status"] != "ok":
                notes.lines.append(f"- {channel['channel']} chirp seed {record['seed']}: "
                                   f"{record['reason']}")
        if summary["status"] != "ok":
            rows.append([channel["channel"], notes.cell(summary, "", where), NOT_COMPUTED_CELL,
                         NOT_COMPUTED_CELL])
            continue
        frequencies = frequencies or summary["frequency_hz"]
        mean, std = summary["cutoff_hz_mean"], summary["cutoff_hz_std"]
        cutoff = (f"{mean:.2f} ± {std:.2f}" if mean is not None else "none within the sweep")
        curve = ", ".join(f"{m:.0f}" if m is not None else NOT_COMPUTED_CELL
                          for m in summary["fit_percent_mean"])
        rows.append([channel["channel"], cutoff,
                     f"{summary['seeds_scored']} ({summary['seeds_without_cutoff']} without)",
                     curve])
    band = (f" at window centres {', '.join(f'{f:.2f}' for f in frequencies)} Hz"
            if frequencies else "")
    header = ["channel", "cutoff (Hz, mean ± std)", "seeds scored (no cutoff)",
              f"mean window fit %{band}"]
    return (["**Fit versus frequency** (chirps, 5 Hz LP)", ""] + _table(header, rows)
            + notes.flush())


def _decoupling_section(nominal: dict) -> list[str]:
    table = nominal["decoupling"]
    channels = table["channel_names"]
    paper = {(a, b): (paper_figures.PAPER_DECOUPLING_FIT_PERCENT[i][j],
                      paper_figures.PAPER_DECOUPLING_BEFORE_CUTOFF[i][j])
             for i, a in enumerate(paper_figures.PAPER_DECOUPLING_CHANNELS)
             for j, b in enumerate(paper_figures.PAPER_DECOUPLING_CHANNELS)}
    rows = []
    for i, name in enumerate(channels):
        cells = []
        for j in range(len(channels)):
            whole, before = table["fit_percent"][i][j], table["fit_percent_before_cutoff"][i][j]
            cells.append(f"{_number(whole)} ({_number(before)}*)")
            published, published_before = paper.get((name, channels[j]), (None, None))
            cells.append(_published(published) + ("" if published_before is None
                                                   else f" ({published_before:g}*)"))
        rows.append([name] + cells)
    header = ["fitted \\ extra chirp"] + [h for c in channels
                                           for h in (f"{c} chirp", "*paper*")]
    notes = [f"- ({i}, {j}) {channels[int(i)]} / {channels[int(j)]}: {reason}"
             for key, reason in sorted(table["not_computed"].items())
             for i, j in [key.split(",")]]
    scoring = "5 Hz low-passed" if table["lowpassed"] else "raw"
    return ([f"**Decoupling** (row: model fitted on its chirp alone; column: extra chirp "
             f"while scoring; diagonal: the fit itself; * before the sweep reaches "
             f"{table['cutoff_hz']:g} Hz; chirp seed {table['seed']}, {scoring} outputs; "
             "*paper*: the paper's Table I, CNN policy at its own nominal)", ""]
            + _table(header, rows) + notes + ([""] if notes else []))


def _cost_section(parts: dict | None) -> list[str]:
    """Simulation cost per campaign part (absent in analyses written before it was kept)."""
    if not parts:
        return []
    rows = [[part, str(v["runs"]), f"{v['simulated_s']:.0f}", f"{v['wall_s']:.0f}"]
            for part, v in parts.items()]
    total = {key: sum(v[key] for v in parts.values()) for key in ("runs", "simulated_s", "wall_s")}
    rows.append(["**all**", str(total["runs"]), f"{total['simulated_s']:.0f}",
                 f"{total['wall_s']:.0f}"])
    return (["**Simulation cost** per part (wall s summed over the workers: on 2 cores the "
             "campaign takes about half)", ""]
            + _table(["part", "runs", "simulated s", "wall s"], rows))


def _actor_section(data: dict) -> list[str]:
    horizon = data["config"]["validation"]["prediction_horizon_steps"]
    lines = [f"## {data['actor_name']}", "", f"Actor `{data['actor']}`; records in "
             f"`{data['records']}` ({data['simulations']['tasks']} simulations, "
             f"{len(data['simulations']['missing'])} missing).", ""]
    lines += _cost_section(data["simulations"].get("parts"))
    notes = _Notes()
    for nominal in data["nominals"]:
        command = ", ".join(f"{v:g}" for v in nominal["command"])
        lines += [f"### Nominal `{nominal['name']}`: [{command}] (m/s, m/s, m, rad/s)", ""]
        lines += _identification_section(nominal, notes)
        lines += _validation_section(nominal, notes, horizon)
        lines += _chirp_section(nominal, notes)
        lines += _decoupling_section(nominal)
    return lines


def _cross_actor_section(analyses: Sequence[dict]) -> list[str]:
    lines = ["## Across actors", "",
             "Per channel, then actor: fit % on the identification record (raw / 5 Hz LP / "
             "stride-averaged), mean validation fit % on steps, cutoff from the chirps "
             "(mean over seeds), stable and minimum phase.", ""]
    nominal_names = []
    for data in analyses:
        nominal_names += [n["name"] for n in data["nominals"] if n["name"] not in nominal_names]
    header = ["channel", "actor", "fit %", "5 Hz LP fit %", "stride fit %",
              "validation fit % (steps)", "cutoff (Hz)", "stable", "min. phase"]
    for nominal_name in nominal_names:
        rows = []
        for c, channel_name in enumerate(names.OUTPUT_CHANNELS):
            if not any(_studies(data, channel_name) for data in analyses):
                continue  # a campaign of a channel subset: rows only for studied channels
            for data in analyses:
                nominal = next((n for n in data["nominals"] if n["name"] == nominal_name), None)
                if nominal is None:
                    continue
                channel = nominal["channels"][c]
                identified = channel["identification"]
                if identified["status"] != "ok":
                    rows.append([channel_name, data["actor_name"]]
                                + [NOT_COMPUTED_CELL] * (len(header) - 2))
                    continue
                fits, structure = identified["fit_percent"], identified["structure"]
                steps = channel["validation"].get("steps", {}).get("mean", {})
                summary = channel["chirps"]["summary"]
                cutoff = (summary.get("cutoff_hz_mean") if summary["status"] == "ok" else None)
                rows.append([channel_name, data["actor_name"], _number(fits["raw"]),
                             _number(fits["lowpassed"]), _number(fits["stride_averaged"]),
                             _number(steps.get("raw")), _number(cutoff),
                             _yes_no(structure["is_stable"]),
                             _yes_no(structure["is_minimum_phase"])])
            for policy in paper_figures.PUBLISHED_POLICIES:
                published = policy.channels[channel_name]
                rows.append([channel_name, f"*{policy.name}*", _published(published.fit_percent),
                             _published(published.fit_percent_lp5), PAPER_NOT_REPORTED,
                             PAPER_NOT_REPORTED, _published(published.cutoff_hz),
                             _yes_no(published.stable), _yes_no(published.minimum_phase)])
        lines += [f"### Nominal `{nominal_name}`", ""] + _table(header, rows)
    lines += [f"*Italic* rows: the paper's published figures ({PAPER_NOT_REPORTED} = not "
              "reported; the paper's nominal is vx = vy = yaw rate = 0, z = 0.98 m, its "
              "policies trained on about 400 M samples).", ""]
    return lines


def _studies(data: dict, channel_name: str) -> bool:
    channels = data["config"].get("channels")
    return channels is None or channel_name in channels


def _cutoff_of(data: dict) -> float:
    return float(data["config"]["decoupling"]["cutoff_hz"])


def chirp_fit_split(channel: dict, cutoff_hz: float) -> tuple[float | None, float | None]:
    """Mean window fit % of the chirps (mean over seeds) below and at/above ``cutoff_hz``."""
    summary = channel["chirps"]["summary"]
    if summary.get("status") != "ok":
        return None, None
    frequency = np.asarray(summary["frequency_hz"], dtype=float)
    fit = np.asarray([np.nan if v is None else v for v in summary["fit_percent_mean"]],
                     dtype=float)

    def mean(mask):
        values = fit[mask & np.isfinite(fit)]
        return float(values.mean()) if values.size else None
    return mean(frequency < cutoff_hz), mean(frequency >= cutoff_hz)


def _samples(data: dict):
    return (data.get("training") or {}).get("samples")


def _algorithm(training: dict | None) -> str:
    """The training algorithm of a stage (DAgger unless its sidecar names another)."""
    return (training or {}).get("algorithm") or "dagger"


def stage_rows(analyses: Sequence[dict], nominal_name: str) -> list[dict]:
    """Per actor and studied channel: training samples, fits, chirp fit below / above cutoff."""
    rows = []
    ordered = sorted(analyses, key=lambda d: (_samples(d) is None,
                                              _algorithm(d.get("training")) != "dagger",
                                              _samples(d) or 0))
    for data in ordered:
        nominal = next((n for n in data["nominals"] if n["name"] == nominal_name), None)
        if nominal is None:
            continue
        for channel in nominal["channels"]:
            identified = channel["identification"]
            if identified["status"] != "ok":
                continue
            below, above = chirp_fit_split(channel, _cutoff_of(data))
            summary = channel["chirps"]["summary"]
            rows.append({"actor": data["actor_name"], "channel": channel["channel"],
                         "training": data.get("training"), "samples": _samples(data),
                         "fit": identified["fit_percent"]["raw"],
                         "stride_fit": identified["fit_percent"]["stride_averaged"],
                         "below_cutoff": below, "above_cutoff": above,
                         "cutoff_hz": summary.get("cutoff_hz_mean")
                         if summary.get("status") == "ok" else None})
    return rows


def _stage_section(analyses: Sequence[dict], plot_name: str) -> list[str]:
    if sum(_samples(d) is not None for d in analyses) < 2:
        return []
    cutoff = _cutoff_of(analyses[0])
    lines = ["## Linearity by training stage", "",
             "Actors ordered by training algorithm and the samples they were trained on "
             "(a PPO stage's samples are its fine-tuning samples, on top of its starting "
             "policy's; the expert and untrained-for actors last). Fit % on the "
             "identification record (raw / "
             f"stride-averaged) and the chirps' mean window fit % (5 Hz LP, mean over seeds) "
             f"below and at or above f_c = {cutoff:g} Hz. The paper's cross-policy test (vy): "
             "linear fits hold below f_c for its converged policies (about 100-400 M "
             "samples), worst for a mid-training one (30 M).", ""]
    nominal_names = []
    for data in analyses:
        nominal_names += [n["name"] for n in data["nominals"] if n["name"] not in nominal_names]
    header = ["channel", "actor", "training", "samples", "fit %", "stride fit %",
              f"chirp fit % < {cutoff:g} Hz", f"chirp fit % >= {cutoff:g} Hz", "cutoff (Hz)"]
    for nominal_name in nominal_names:
        rows = sorted(stage_rows(analyses, nominal_name),
                      key=lambda r: names.OUTPUT_CHANNELS.index(r["channel"]))
        table = []
        for r in rows:
            training = r["training"]
            kind = ("-" if training is None else
                    f"{_algorithm(training)}"
                    + (" + refit" if training.get("refit") else "")
                    + (f", excitation {training['excitation_share']:g}"
                       if training.get("excitation_share") else ""))
            table.append([r["channel"], r["actor"], kind,
                          "-" if r["samples"] is None else f"{r['samples']:,}",
                          _number(r["fit"]), _number(r["stride_fit"]),
                          _number(r["below_cutoff"]), _number(r["above_cutoff"]),
                          _number(r["cutoff_hz"])])
        lines += [f"### Nominal `{nominal_name}`", ""] + _table(header, table)
    lines += [f"![fit % against training samples]({plot_name})", ""]
    return lines


def plot_stages(analyses: Sequence[dict], output: Path) -> Path | None:
    """Fit % below / above the cutoff against training samples, one panel per channel
    (first nominal); None when fewer than two actors carry training samples."""
    if sum(_samples(d) is not None for d in analyses) < 2:
        return None
    from matplotlib.figure import Figure
    nominal_name = analyses[0]["nominals"][0]["name"]
    rows = [r for r in stage_rows(analyses, nominal_name) if r["samples"] is not None]
    channels = [c for c in names.OUTPUT_CHANNELS if any(r["channel"] == c for r in rows)]
    cutoff = _cutoff_of(analyses[0])
    figure = Figure(figsize=(4.2 * len(channels), 3.4))
    for axes, channel in zip(np.atleast_1d(figure.subplots(1, len(channels))), channels):
        algorithms = sorted({_algorithm(r["training"]) for r in rows},
                            key=lambda a: (a != "dagger", a))
        for number, algorithm in enumerate(algorithms):
            mine = sorted((r for r in rows if r["channel"] == channel
                           and _algorithm(r["training"]) == algorithm),
                          key=lambda r: r["samples"])
            x = [r["samples"] for r in mine]
            prefix = "" if len(algorithms) == 1 else f"{algorithm.split()[0]}: "
            for key, style, label in (("below_cutoff", "o-", f"chirp < {cutoff:g} Hz"),
                                      ("above_cutoff", "s--", f"chirp >= {cutoff:g} Hz"),
                                      ("fit", "^:", "identification record")):
                axes.plot(x, [np.nan if r[key] is None else r[key] for r in mine], style,
                          color=f"C{number}", label=prefix + label)
        axes.set(xscale="log", xlabel="training samples", ylabel="fit %",
                 title=f"{channel} (nominal {nominal_name})")
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize=7)
    figure.tight_layout()
    return save_figure_png(figure, output, dpi=100)


def format_report(analyses: Sequence[dict], sources: Sequence[str] = (), *,
                  stage_plot: str = "report_linearity_by_stage.png") -> str:
    """The Markdown report of the analysis records (``campaign.analyze_actor``'s)."""
    lines = ["# System-identification campaign", ""]
    if sources:
        lines += ["Generated from " + ", ".join(f"`{s}`" for s in sources) + ".", ""]
    if analyses:
        definitions = analyses[0]["definitions"]
        lines += [f"Units: {', '.join(f'{k} {v}' for k, v in analyses[0]['units'].items())}; "
                  "poles and zeros in rad/s; frequencies in Hz. "
                  f"Fit % = {definitions['fit_percent']}; LP: {definitions['lowpassed']}; "
                  f"stride: {definitions['stride_averaged']}; k-step: {definitions['k_step']}; "
                  f"cutoff: {definitions['cutoff_hz']}. "
                  f"{NOT_COMPUTED_CELL} = not computed (reason listed).", ""]
    lines += _cross_actor_section(analyses)
    lines += _stage_section(analyses, stage_plot)
    for data in analyses:
        lines += _actor_section(data)
    return "\n".join(lines).rstrip() + "\n"


REPORT_DATA_FORMAT = "drake_cassie.campaign_report"


def _channel_figures(channel: dict) -> dict:
    identified = channel["identification"]
    figures = {"channel": channel["channel"], "status": identified["status"],
               "fell_at": identified.get("fell_at")}
    if identified["status"] == "ok":
        fits, structure = identified["fit_percent"], identified["structure"]
        figures.update(numerator=identified["model"]["numerator"],
                       denominator=identified["model"]["denominator"],
                       fit_percent=fits["raw"], fit_percent_lp5=fits["lowpassed"],
                       fit_percent_stride=fits["stride_averaged"],
                       stable=structure["is_stable"],
                       minimum_phase=structure["is_minimum_phase"],
                       dc_gain=structure["dc_gain"], bandwidth_hz=structure["bandwidth_hz"])
    figures["validation_fit_percent"] = {
        kind: study.get("mean", {}).get("raw") for kind, study in channel["validation"].items()}
    figures["k_step_fit_percent"] = {
        kind: study.get("mean", {}).get("k_step")
        for kind, study in channel["validation"].items()}
    summary = channel["chirps"]["summary"]
    ok = summary.get("status") == "ok"
    figures["cutoff_hz"] = summary.get("cutoff_hz_mean") if ok else None
    figures["cutoff_hz_std"] = summary.get("cutoff_hz_std") if ok else None
    return figures


def report_data(analyses: Sequence[dict], sources: Sequence[str] = ()) -> dict:
    """The report's figures as data: per actor its training and, per nominal, per channel
    the transfer function and fit %, validation, cutoff, structure, and the decoupling
    tables; the paper's published figures beside them."""
    actors = []
    for data in analyses:
        nominals = []
        for nominal in data["nominals"]:
            decoupling = nominal.get("decoupling") or {}
            nominals.append({
                "name": nominal["name"], "command": nominal["command"],
                "channels": [_channel_figures(c) for c in nominal["channels"]],
                "decoupling": decoupling.get("fit_percent"),
                "decoupling_before_cutoff": decoupling.get("fit_percent_before_cutoff"),
                "decoupling_channels": decoupling.get("channel_names")})
        actors.append({"actor": data["actor"], "actor_name": data["actor_name"],
                       "training_samples": _samples(data), "training": data.get("training"),
                       "nominals": nominals})
    return {"format": REPORT_DATA_FORMAT, "version": 1, "sources": list(sources),
            "actors": actors, "paper": paper_figures.as_dict()}


def write_report(analysis_files: Sequence[Path], output: Path) -> Path:
    """Read the analysis files, write the report to ``output`` (Markdown), its figures
    beside it (``<output stem>.json``) and the stage plot; returns the report's path."""
    analyses = [json.loads(Path(f).read_text()) for f in analysis_files]
    sources = [str(f) for f in analysis_files]
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    plot = output.with_name(f"{output.stem}_linearity_by_stage.png")
    output.write_text(format_report(analyses, sources, stage_plot=plot.name))
    write_json_atomic(output.with_suffix(".json"), report_data(analyses, sources))
    plot_stages(analyses, plot)
    return output


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="campaign_report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("analysis_files", type=Path, nargs="+")
    parser.add_argument("--output", type=Path, default=DEFAULT_REPORT_FILE)
    args = parser.parse_args(argv)
    missing = [str(f) for f in args.analysis_files if not f.is_file()]
    if missing:
        print(f"campaign_report: error: analysis files {missing} do not exist", file=sys.stderr)
        return 2
    print(f"wrote {write_report(args.analysis_files, args.output)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
