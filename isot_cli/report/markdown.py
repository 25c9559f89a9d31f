"""Table-I-style Markdown report of one or more run directories."""

from __future__ import annotations

from pathlib import Path

from isot_cli.metrics.table1 import CUES
from isot_cli.report.figures import write_figures
from isot_cli.trial.runner import load_run

#: Table I of the paper: (condition, task) -> values.
PAPER = {
    ("HHC", "bolt_nut"): dict(dr=(0.5961, 0.0052), dtheta=(0.1414, 0.0025), latency=3.8, correction=18.9048,
                              deviation=5.0929, C=0.6102),
    ("HHC", "marker_cap"): dict(dr=(0.6388, 0.0034), dtheta=(0.1992, 0.0036), latency=2.7, correction=16.1376,
                                deviation=3.8655, C=0.6612),
    ("HRC", "bolt_nut"): dict(dr=(0.6112, 0.0021), dtheta=(0.1396, 0.0014), latency=27.8, correction=1.955,
                              deviation=0.1169, C=0.9142),
    ("HRC", "marker_cap"): dict(dr=(0.6525, 0.0071), dtheta=(0.1921, 0.0033), latency=23.0, correction=1.181,
                                deviation=0.0993, C=0.9607),
}
COLUMNS = (("HHC", "bolt_nut"), ("HHC", "marker_cap"), ("HRC", "bolt_nut"), ("HRC", "marker_cap"))
TASK_LABELS = {"bolt_nut": "Task 1", "marker_cap": "Task 2"}


def find_runs(directory: Path) -> list[Path]:
    if (directory / "metrics.json").exists():
        return [directory]
    return sorted(p.parent for p in directory.glob("*/metrics.json"))


def _f(value, digits=4) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _cell(summary: dict | None, paper: dict, row: str) -> str:
    if row == "approach":
        ours = "not run" if summary is None else (
            f"Δr: μ={_f(summary['approach_dr_mean_m'])}, σ={_f(summary['approach_dr_std_m'])}<br>"
            f"Δθ: μ={_f(summary['approach_dtheta_mean_rad'])}, σ={_f(summary['approach_dtheta_std_rad'])}")
        theirs = (f"Δr: μ={paper['dr'][0]}, σ={paper['dr'][1]}<br>Δθ: μ={paper['dtheta'][0]}, "
                  f"σ={paper['dtheta'][1]}")
        return f"{ours}<br>*paper: {theirs}*"
    key, digits, paper_key = {"latency": ("latency_s", 2, "latency"),
                              "correction": ("grasp_correction_mm", 3, "correction"),
                              "deviation": ("posture_deviation_pct", 4, "deviation"),
                              "C": ("repeatability_C", 4, "C")}[row]
    ours = "not run" if summary is None else _f(summary[key], digits)
    return f"{ours} *(paper: {paper[paper_key]})*"


def render(directory: Path) -> str:
    runs = {}
    for run in find_runs(directory):
        manifest, metrics, trials = load_run(run)
        runs[(manifest["condition"], manifest["task"])] = (run, manifest, metrics, trials)
    figures = write_figures(directory / "figures", {k: v[3] for k, v in runs.items()})
    lines = ["# isot report", "",
             f"Runs: {', '.join(f'{c} {t} ({len(v[3])} trials)' for (c, t), v in runs.items())}. "
             "Perception: " + ", ".join(sorted({v[1]['perception'] for v in runs.values()})) +
             " (ground_truth is the declared oracle mode). Paper values (Table I of Katyara et al.) in italics.", ""]
    if any(c == "HHC" for c, _ in runs):
        lines += ["**The HHC follower is a model**, not a person: a second simulated human whose left arm follows "
                  "the paper's Section V instructions with a visual reaction time, Fitts'-law reach durations, "
                  "signal-dependent endpoint noise, pinch placement noise and a load-coupled grip force; its "
                  "parameters are literature values (see the task files), none fitted to the paper's Table I.", ""]
    header = "| Evaluation metric | " + " | ".join(f"{c} {TASK_LABELS.get(t, t)}" for c, t in COLUMNS) + " |"
    lines += ["## Table I", "", header, "|" + "---|" * (len(COLUMNS) + 1)]
    for row, label in (("approach", "Approach adaptation (m & rad)"), ("latency", "Task coordination latency (s)"),
                       ("correction", "Grasp correction (mm)"), ("deviation", "Cumulative posture deviation (%)"),
                       ("C", "Task repeatability (C)")):
        cells = [_cell(runs[c][2]["summary"] if c in runs else None, PAPER[c], row) for c in COLUMNS]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "## Success and failures", "", "| run | success rate | failures |", "|---|---|---|"]
    for (condition, task), (_, _, metrics, _) in runs.items():
        failures = [f"trial {t['index']}: {t['failure']}" for t in metrics["trials"] if not t["success"]]
        lines.append(f"| {condition} {task} | {metrics['summary']['success_rate']:.2f} | "
                     f"{'; '.join(failures) or '—'} |")
    lines += ["", "## Task coordination latency per cue (s, mean over successful trials)", "",
              "| run | " + " | ".join(name for name, _, _ in CUES) + " |", "|---|" + "---|" * len(CUES)]
    for (condition, task), (_, _, metrics, _) in runs.items():
        cues = metrics["summary"]["latency_cues_s"]
        lines.append(f"| {condition} {task} | " + " | ".join(_f(cues[name], 2) for name, _, _ in CUES) + " |")
    lines += ["", "## Figures", ""]
    for caption, path in figures:
        lines += [f"![{caption}](figures/{path.name})", "", f"*{caption}*", ""]
    lines += ["## Timing", "", "| run | wall time (s) | real-time factor per trial |", "|---|---|---|"]
    for (condition, task), (_, manifest, _, _) in runs.items():
        factors = ", ".join(_f(x, 2) for x in manifest.get("real_time_factor", []))
        lines.append(f"| {condition} {task} | {_f(manifest.get('wall_time_s'), 1)} | {factors} |")
    lines.append("")
    return "\n".join(lines)
