"""References resolve from the file that makes them: paths relative to it, bare names next to it, then the library."""

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from isot_cli import constants as C
from isot_cli.cli.app import app
from isot_cli.config.experiment import TaskFile
from isot_cli.config.references import candidates, locate, resolve, resolve_task, task_references
from isot_cli.config.source import load_yaml
from isot_cli.config.validation import load
from isot_cli.errors import InputError
from isot_cli.trial.plan import plan_trial, stack_files
from isot_cli.trial.runner import RunSpec, _manifest, config_hash, load_task

runner = CliRunner()


def study(root: Path) -> Path:
    """A researcher's folder: tasks/bolt_nut.yaml and its stacks in stacks/ (a copy of the bundled ones)."""
    (root / "tasks").mkdir(parents=True)
    shutil.copy(C.TASKS_DIR / "bolt_nut.yaml", root / "tasks" / "bolt_nut.yaml")
    shutil.copytree(C.STACKS_DIR, root / "stacks")
    return root / "tasks" / "bolt_nut.yaml"


def test_bare_name_lookup_order(tmp_path):
    folder = tmp_path / "study" / "tasks"
    order = [
        folder / "s.yaml",
        folder / "stacks" / "s.yaml",
        tmp_path / "study" / "stacks" / "s.yaml",
        C.STACKS_DIR / "s.yaml",
    ]
    assert candidates("s", "stack", folder) == order
    assert candidates("s.yml", "stack", folder)[0] == folder / "s.yml"  # a name with its suffix is taken as is
    assert candidates("workcell", "scene", folder)[-1] == C.SCENES_DIR / "workcell.xml"
    assert candidates("home", "stack", None) == [C.STACKS_DIR / "home.yaml"]  # a model read from no file
    assert locate("home", "stack", folder) == C.STACKS_DIR / "home.yaml"
    for path in reversed(order[:3]):  # each location shadows the ones after it
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("name: s\nlevels: [{tasks: [{name: r, type: regularization}]}]\n")
        assert locate("s", "stack", folder) == path


def test_path_references_are_relative_to_the_referring_file(tmp_path):
    folder = tmp_path / "a" / "tasks"
    assert candidates("../stacks/s", "stack", folder) == [folder / "../stacks/s.yaml"]
    assert candidates("../stacks/s.yml", "stack", folder) == [folder / "../stacks/s.yml"]
    assert candidates("../scenes/cell", "scene", folder) == [folder / "../scenes/cell.xml"]
    absolute = C.STACKS_DIR / "home.yaml"
    assert locate(str(absolute), "stack", folder) == absolute


def test_a_task_resolves_its_own_stacks_and_the_bundled_scene(tmp_path):
    path = study(tmp_path / "study")
    refs = {r.key: r.path for r in task_references(load(TaskFile, path))}
    assert refs[("states", "grasp", "stack")] == tmp_path / "study" / "stacks" / "grasp.yaml"
    assert refs[("scene",)] == C.SCENES_DIR / "bolt_nut.xml"
    text = path.read_text().replace("stack: grasp,", "stack: ../stacks/grasp.yaml,")
    path.write_text(text.replace("scene: bolt_nut", f"scene: {C.SCENES_DIR / 'bolt_nut.xml'}"))
    refs = {r.key: r.path for r in task_references(load(TaskFile, path))}
    assert refs[("states", "grasp", "stack")].resolve() == (tmp_path / "study" / "stacks" / "grasp.yaml").resolve()


def test_unresolved_reference_lists_the_candidates_and_the_names(tmp_path):
    path = study(tmp_path / "study")
    path.write_text(path.read_text().replace("stack: grasp,", "stack: grsp,"))
    task = load(TaskFile, path)
    with pytest.raises(InputError) as info:
        task_references(task)
    (problem,) = info.value.problems
    line = task.source.line(("states", "grasp", "stack"))
    assert str(problem).startswith(
        f"{path}:{line}: states.grasp.stack: no stack 'grsp'; did you mean 'grasp'? "
        f"(tried: {path.parent / 'grsp.yaml'}, {path.parent / 'stacks' / 'grsp.yaml'}, "
    )
    assert str(C.STACKS_DIR / "grsp.yaml") in str(problem)
    bundled = "grasp, home, manipulate, manipulate_hybrid, manipulate_shared, pregrasp, pregrasp_weighted, release"
    assert f"available: {bundled})" in str(problem)
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2 and result.stderr.strip() == str(problem)
    with pytest.raises(InputError) as info:
        resolve(load_yaml(path), ("scene",), "bolt_nt", "scene")
    assert "did you mean 'bolt_nut'?" in str(info.value) and "marker_cap, workcell" in str(info.value)


def test_validate_prints_where_each_reference_resolved(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = study(Path("study"))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "states.grasp.stack: grasp -> study/stacks/grasp.yaml" in result.output
    assert f"scene: bolt_nut -> {C.SCENES_DIR / 'bolt_nut.xml'}" in result.output


def test_loaded_task_holds_the_resolved_files_and_the_manifest_records_them(tmp_path):
    path = study(tmp_path / "study")
    task = load_task(path, ["perception.mode=ground_truth"])
    stack = tmp_path / "study" / "stacks" / "pregrasp.yaml"
    assert task.states["pregrasp"].stack == str(stack.resolve()) and Path(task.scene).is_absolute()
    assert stack_files(task)[str(stack.resolve())] == stack.resolve()
    worker = TaskFile.model_validate_json(task.model_dump_json(by_alias=True))  # what a trial worker gets
    assert stack_files(worker) == stack_files(task)
    manifest = _manifest(RunSpec(plan_trial(task, "hrc"), 1, 0, tmp_path / "run"))
    files = manifest["files"]
    assert files["task"]["path"] == str(path.resolve())
    assert files["stacks"]["pregrasp"] == {
        "reference": "pregrasp",
        "path": str(stack.resolve()),
        "sha256": hashlib.sha256(stack.read_bytes()).hexdigest(),
    }
    assert files["scene"]["path"] == str((C.SCENES_DIR / "bolt_nut.xml").resolve())
    json.dumps(manifest)


def test_config_hash_covers_the_stack_files_not_their_location(tmp_path):
    first, second = study(tmp_path / "one"), study(tmp_path / "two")
    assert config_hash(load_task(first)) == config_hash(load_task(second))
    stack = tmp_path / "two" / "stacks" / "grasp.yaml"
    stack.write_text(stack.read_text().replace("blend_time: 0.2", "blend_time: 0.3"))
    assert config_hash(load_task(first)) != config_hash(load_task(second))


def test_a_typo_in_a_stack_is_reported_against_the_stack_file(tmp_path):
    path = study(tmp_path / "study")
    stack = tmp_path / "study" / "stacks" / "pregrasp.yaml"
    stack.write_text(stack.read_text().replace("gain: 2.0", "gian: 2.0"))
    with pytest.raises(InputError) as info:
        load_task(path)
    (problem,) = info.value.problems
    assert problem.file == str(stack) and problem.key == "levels[0].tasks[0].gian"
    assert "did you mean 'gain'?" in problem.message


def test_a_scene_of_ones_own_is_checked_for_the_names_it_must_provide(tmp_path):
    path = study(tmp_path / "study")
    (tmp_path / "study" / "scenes").mkdir()
    shutil.copy(C.SCENES_DIR / "bolt_nut.xml", tmp_path / "study" / "scenes" / "bolt_nut.xml")
    shutil.copy(C.SCENES_DIR / "workcell.xml", tmp_path / "study" / "scenes" / "workcell.xml")
    shutil.copytree(C.ROBOTS_DIR / "panda", tmp_path / "study" / "robots" / "panda")
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "scene: bolt_nut -> " in result.output and "study/scenes/bolt_nut.xml" in result.output
    scene = tmp_path / "study" / "scenes" / "bolt_nut.xml"
    scene.write_text(scene.read_text().replace('name="nut_center"', 'name="nut_centre"'))
    cell = tmp_path / "study" / "scenes" / "workcell.xml"
    cell.write_text(cell.read_text().replace('name="tracking_camera"', 'name="tracker"'))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert any(line.startswith(f"{scene}: no camera 'tracking_camera' in {scene}") for line in lines)
    assert any(
        f"object.grasp_site: no site 'nut_center' in {scene}" in line and "did you mean 'nut_centre'?" in line
        for line in lines
    )


def test_resolve_task_of_a_model_read_from_no_file_uses_the_library():
    task = TaskFile.model_validate(load_yaml(C.TASKS_DIR / "marker_cap.yaml").data)
    resolved = resolve_task(task)
    assert resolved.scene == str((C.SCENES_DIR / "marker_cap.xml").resolve()) and "task" not in resolved.resolved


def test_validate_checks_each_states_stack_for_what_the_follower_needs(tmp_path):
    path = study(tmp_path / "study")
    stack = tmp_path / "study" / "stacks" / "grasp.yaml"
    stack.write_text(stack.read_text().replace("{name: ee,", "{name: hand,"))
    (tmp_path / "study" / "stacks" / "lift.yaml").write_text(
        "name: lift\nlevels:\n  - tasks: [{name: ee, type: orientation, frame: tcp}]\n"
    )
    path.write_text(path.read_text().replace("stack: manipulate,", "stack: lift,"))
    task = load(TaskFile, path)
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"{path}:{task.source.line(('states', 'grasp', 'stack'))}: states.grasp.stack: stack 'grasp' has no task "
        "named 'ee': in a grasp state the follower moves the hand with it, which must be a cartesian or position "
        f"task (stack file {stack})",
        f"{path}:{task.source.line(('states', 'manipulate', 'stack'))}: states.manipulate.stack: task 'ee' of "
        "stack 'lift' has type orientation: in a manipulate state the follower gives it position targets, so it "
        f"must be a cartesian or position task (stack file {stack.parent / 'lift.yaml'})",
    ]
    assert runner.invoke(app, ["validate", str(stack)]).exit_code == 0  # a stack without 'ee' is valid by itself
    ran = runner.invoke(app, ["run", str(path), "--trials", "1", "--out", str(tmp_path / "run")])
    assert ran.exit_code == 2 and ran.stderr.strip().splitlines() == result.stderr.strip().splitlines()
    assert not (tmp_path / "run").exists()  # refused before anything ran
