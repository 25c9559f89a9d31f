"""config/overrides.py: ``--set dotted.key=value`` parsed, checked against the schema (with and without the file's
data), applied to a copy in order, and validated with its problems reported against ``--set``."""

import pytest
from conftest import write
from test_config import GOOD  # the valid stack the config tests start from

from isot_cli import constants as C
from isot_cli.config.experiment import TaskFile
from isot_cli.config.overrides import apply_overrides, check_key, parse_key, parse_override, validate_overridden
from isot_cli.config.source import load_yaml
from isot_cli.config.stack import StackSpec
from isot_cli.errors import InputError

NO_CONSTRAINTS = GOOD[: GOOD.index("constraints:")]


def _override_problems(source, overrides, model=StackSpec):
    with pytest.raises(InputError) as info:
        apply_overrides(source, overrides, model)
    return [str(p) for p in info.value.problems]


def test_overrides_index_lists_and_parse_values_as_yaml(tmp_path):
    source = load_yaml(write(tmp_path, "s.yaml", GOOD))
    out = apply_overrides(
        source,
        ["levels[1].tasks[0].gain=2", "constraints[0].scale=0.5", "levels[0].tasks[0].orientation_mask=[1, 1, 1]"],
        StackSpec,
    )
    assert out.data["levels"][1]["tasks"][0]["gain"] == 2 and out.data["constraints"][0]["scale"] == 0.5
    assert out.data["levels"][0]["tasks"][0]["orientation_mask"] == [1, 1, 1]
    assert "gain" not in source.data["levels"][1]["tasks"][0]  # the source itself is left as it was
    task = load_yaml(C.TASKS_DIR / "bolt_nut.yaml")
    out = apply_overrides(
        task, ["transitions[3].when[0].for=0.5", "states.grasp.retries=5", "perception.detection.window=8"]
    )
    assert out.data["transitions"][3]["when"][0]["for"] == 0.5 and out.data["states"]["grasp"]["retries"] == 5
    assert out.data["perception"]["detection"]["window"] == 8  # an optional field the file leaves out


def test_bad_overrides_name_the_nearest_key(tmp_path):
    source = load_yaml(write(tmp_path, "s.yaml", GOOD))
    assert _override_problems(
        source,
        [
            "levels[1].tasks[0].gian=2",
            "levels[5].tasks[0].gain=1",
            "constraints[0].scale.x=1",
            "levels[0]tasks=1",
            "resolution",
        ],
    ) == [
        "--set: levels[1].tasks[0].gian: unknown key; did you mean 'gain'?",
        "--set: levels[5]: index 5 out of range (levels has 2 items)",
        "--set: constraints[0].scale.x: constraints[0].scale is not a mapping",
        "--set: levels[0]tasks: not a dotted key (e.g. states.grasp.retries or transitions[3].when[0].for)",
        "--set: resolution: expected dotted.key=value",
    ]
    task = load_yaml(C.TASKS_DIR / "bolt_nut.yaml")
    assert _override_problems(task, ["states.grsp.retries=5", "transitions[3].when[0].fro=1"], TaskFile) == [
        "--set: states.grsp: unknown key; did you mean 'grasp'?",  # a state is a name, never created
        "--set: transitions[3].when[0].fro: unknown key; did you mean 'for'?",
    ]


def test_an_override_is_validated_like_the_file_and_reported_against_set():
    source = load_yaml(C.TASKS_DIR / "bolt_nut.yaml")
    with pytest.raises(InputError) as info:
        validate_overridden(TaskFile, source, ["states.grasp.retries=-1", "perception.mode=oracle"])
    lines = [str(p) for p in info.value.problems]
    assert "--set: states.grasp.retries: input should be greater than or equal to 0" in lines
    assert any(line.startswith("--set: perception.mode: 'oracle' is not valid") for line in lines)
    task = validate_overridden(TaskFile, source, ["states.grasp.retries=5"])
    assert task.states["grasp"].retries == 5 and task.source.path == source.path


def test_check_key_against_the_schema_without_a_value():
    assert check_key("levels[0].tasks[1].gain", StackSpec) == ("levels", 0, "tasks", 1, "gain")
    assert check_key("states.any_state.retries") == ("states", "any_state", "retries")
    assert check_key("human_follower.transitions[2].when[0].for")[-1] == "for"
    with pytest.raises(InputError) as info:
        check_key("states.grasp.retrys")
    assert str(info.value) == "--set: states.grasp.retrys: unknown key; did you mean 'retries'?"
    with pytest.raises(InputError) as info:
        check_key("perception.tracking.rate[0]")
    assert "perception.tracking.rate is not a list" in str(info.value)


def test_keys_and_values_are_parsed():
    assert parse_key("levels[0].tasks[12].gain") == ("levels", 0, "tasks", 12, "gain")
    assert parse_key("transitions[3].when[0].for") == ("transitions", 3, "when", 0, "for")
    for bad in ("levels..gain", "levels[x].gain", ".gain", "levels[0", "a b"):
        with pytest.raises(InputError, match="not a dotted key"):
            parse_key(bad)
    values = {
        "a=2": 2,
        "a=2.5": 2.5,
        "a=true": True,
        "a=null": None,
        "a=[1, 2]": [1, 2],
        "a={b: 1}": {"b": 1},
        "a='2'": "2",
        "a=x=y": "x=y",
        "a=": None,
        "a= lexicographic ": "lexicographic",
    }
    for text, value in values.items():
        assert parse_override(text).value == value, text
    assert parse_override(" a.b = 1").key == ("a", "b")
    with pytest.raises(InputError) as info:
        parse_override("a=[1, 2")
    assert str(info.value).startswith("--set: a: value is not YAML:")


def test_overrides_apply_in_order_to_a_copy_that_keeps_the_file_lines(tmp_path):
    source = load_yaml(write(tmp_path, "s.yaml", GOOD))
    out = apply_overrides(
        source,
        [
            "constraints[0].scale=0.5",
            "constraints[0].scale=0.6",
            "levels[0].tasks[0]={name: p, type: position, frame: tcp}",
            "levels[0].tasks[0].gain=3",
        ],
        StackSpec,
    )
    assert out.data["constraints"][0]["scale"] == 0.6  # the last one wins
    assert out.data["levels"][0]["tasks"][0] == {"name": "p", "type": "position", "frame": "tcp", "gain": 3}
    assert source.data["constraints"][0]["scale"] == 0.8 and source.data["levels"][0]["tasks"][0]["name"] == "ee"
    assert out.path == source.path and out.line(("levels", 1, "tasks", 0, "form")) == 9
    assert apply_overrides(source, [], StackSpec).data == source.data


def test_an_override_creates_optional_sections_never_list_items(tmp_path):
    task = load_yaml(C.TASKS_DIR / "bolt_nut.yaml")
    assert "log" not in task.data
    assert apply_overrides(task, ["log.replay_rate=50"]).data["log"] == {"replay_rate": 50}
    source = load_yaml(write(tmp_path, "s.yaml", NO_CONSTRAINTS))
    with pytest.raises(InputError) as info:
        apply_overrides(source, ["constraints[0].scale=0.5", "levels[2].tasks[0].gain=1"], StackSpec)
    assert [str(p) for p in info.value.problems] == [
        "--set: constraints[0]: constraints is not in the file: no item 0 to set",
        "--set: levels[2]: index 2 out of range (levels has 2 items)",
    ]


def test_a_key_of_another_task_type_is_unknown(tmp_path):
    """``levels[i].tasks[j]`` is a union tagged by ``type``: only the keys of the task's own type exist."""
    source = load_yaml(write(tmp_path, "s.yaml", GOOD))
    assert apply_overrides(source, ["levels[1].tasks[0].form=paper_eq7"], StackSpec).data == source.data
    with pytest.raises(InputError) as info:
        apply_overrides(source, ["levels[0].tasks[0].form=paper_eq7"], StackSpec)
    assert str(info.value) == "--set: levels[0].tasks[0].form: unknown key; did you mean 'frame'?"


def test_only_problems_under_an_override_are_reported_against_set(tmp_path):
    """A problem below an overridden key (here a whole state replaced) is --set's; one elsewhere keeps the file's
    line."""
    text = (C.TASKS_DIR / "bolt_nut.yaml").read_text()
    text = text.replace("height_factor: 4.0,", "height_factor: -4.0,")
    path = write(tmp_path, "t.yaml", text)
    line = 1 + text[: text.index("height_factor: -4.0")].count("\n")
    with pytest.raises(InputError) as info:
        validate_overridden(
            TaskFile, load_yaml(path), ["states.release={kind: release, stack: release, move_time: -1}"]
        )
    lines = [str(p) for p in info.value.problems]
    assert len(lines) == 2, lines
    assert lines[0].startswith(f"{path}:{line}: states.pregrasp.height_factor: input should be greater than 0")
    assert lines[1].startswith("--set: states.release.move_time: input should be greater than 0")
