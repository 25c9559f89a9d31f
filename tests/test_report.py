"""The report's figures and videos on one short real run (marker_cap, HRC, ground truth, 1 trial)."""

import re
from pathlib import Path

import pytest

from isot_cli import constants as C
from isot_cli.report import figures
from isot_cli.report.figure_style import RunData, state_colours
from isot_cli.report.markdown import render
from isot_cli.report.replay_figures import snapshot_instants
from isot_cli.report.video import REPORT_GIF_BYTES, report_gif
from isot_cli.trial.plan import plan_trial
from isot_cli.trial.replay import load_replay
from isot_cli.trial.runner import load_task, run_condition


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    task = load_task(C.TASKS_DIR / "marker_cap.yaml", ["perception.mode=ground_truth"])
    run_condition(plan_trial(task, "hrc"), 1, 0, out, jobs=1)
    return out, render(out)


@pytest.mark.slow
def test_report_shows_the_new_figures_and_its_links_resolve(report):
    directory, text = report
    links = re.findall(r"\]\(([^)]+)\)", text)
    assert all((directory / link).is_file() for link in links), [
        link for link in links if not (directory / link).is_file()
    ]
    assert {
        "figures/snapshots_HRC_marker_cap.png",
        "figures/detection_HRC_marker_cap.png",
        "figures/tracking_HRC_marker_cap.png",
        "figures/ee_trajectories.png",
        "figures/grasp_force.png",
        "figures/manipulability_joint_deviation.png",
        "videos/HRC_marker_cap.gif",
    } <= set(links)
    assert (directory / "videos/HRC_marker_cap.gif").stat().st_size <= REPORT_GIF_BYTES
    captions = re.findall(r"^\*(.+)\*$", text, flags=re.M)
    figures = [c for c in captions if "Counterpart of the paper's" in c]
    assert len(figures) == 6
    for paper in ("Fig. 5", "Fig. 8", "Fig. 10", "Fig. 11", "Fig. 12", "Fig. 7(c)"):
        assert any(paper in c for c in figures), paper


@pytest.mark.slow
def test_report_gif_is_kept_while_newer_than_the_log(report):
    directory, _ = report
    gif = directory / "videos/HRC_marker_cap.gif"
    before = gif.stat().st_mtime_ns
    assert report_gif(directory, 0, gif) == gif and gif.stat().st_mtime_ns == before


@pytest.mark.slow
def test_snapshots_at_the_start_each_state_end_and_the_end(report):
    replay = load_replay(report[0])
    times = snapshot_instants(replay)
    assert times[0] == 0.0 and times[-1] == replay.end
    assert len(times) == len(replay.trial["transitions"]) + 2 and times == sorted(times)


def test_one_colour_per_state_across_runs():
    def run(states):
        return RunData(Path("."), {"config": {"states": dict.fromkeys(states, {})}}, [])

    colours = state_colours(
        {("HRC", "a"): run(["home", "pregrasp", "grasp"]), ("HHC", "b"): run(["home", "grasp", "release"])}
    )
    assert list(colours) == ["home", "pregrasp", "grasp", "release"]
    assert len(set(colours.values())) == 4


def test_the_measurement_section_sets_both_sources_and_their_verdicts_side_by_side():
    from isot_cli.metrics.measurement import MeasurementChain
    from isot_cli.metrics.run import run_metrics
    from isot_cli.report.markdown import CHAIN_ROWS, _measurement_section
    from tests.test_measurement import chain
    from tests.test_metrics import synthetic_trial

    def summary(shift, seed):
        trials = [synthetic_trial(k, shift=(shift * k, 0.0, 0.0)) for k in range(4)]
        noisy = MeasurementChain("truth", chain(pixel_noise=0.5, depth_noise=0.004), seed)
        return run_metrics(trials, False, None, noisy)

    runs = {
        ("HRC", "bolt_nut"): (None, {}, summary(0.001, 1), []),
        ("HHC", "bolt_nut"): (None, {}, summary(0.02, 2), []),
    }
    lines = _measurement_section(runs)
    table = [line for line in lines if line.startswith("| ") and "truth → tracker" in line]
    assert len(table) == len(CHAIN_ROWS) and all(line.count(" → ") == 3 for line in table)  # label + 2 runs
    verdicts = [line for line in lines if "| Task 1 |" in line]
    assert len(verdicts) == 4  # the four claims that read the wrist, for the one task with both conditions
    assert all(line.split("|")[3].strip() and line.split("|")[4].strip() for line in verdicts)
    assert _measurement_section({("HRC", "bolt_nut"): (None, {}, {"summary": {}}, [])}) == []


def test_figures_of_runs_whose_trials_all_failed_without_a_log(tmp_path):
    """A trial that raised keeps its cause in its JSON and has no log: the figures are drawn empty, not refused."""
    failed = ({"index": 0, "success": False, "failure": "exception: ValueError: bad"}, {})
    runs = {("HRC", "bolt_nut"): RunData(tmp_path, {"config": {"states": ["home", "grasp"]}}, [failed])}
    colours = state_colours(runs)
    for draw in (figures.grasp_force, figures.trajectories, figures.manipulability):
        figure = draw(tmp_path, runs, colours)
        assert figure is None or figure.path.is_file()
