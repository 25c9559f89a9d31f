"""Bad input: one line per problem, ``file:line: dotted.key: message``, with did-you-mean."""

import pytest
from conftest import write

from isot_cli.config.source import dotted, load_yaml
from isot_cli.config.stack import StackSpec
from isot_cli.config.validation import load
from isot_cli.errors import InputError

GOOD = """\
name: s
resolution: lexicographic
levels:
  - tasks:
      - {name: ee, type: cartesian, frame: tcp, orientation_mask: [1, 1, 0]}
  - tasks:
      - name: m
        type: manipulability
        form: paper_eq7
constraints:
  - {type: velocity_limits, scale: 0.8}
"""


def problems(path):
    with pytest.raises(InputError) as info:
        load(StackSpec, path)
    return [str(p) for p in info.value.problems]


def test_good_stack_loads(tmp_path):
    spec = load(StackSpec, write(tmp_path, "s.yaml", GOOD))
    assert spec.levels[0].tasks[0].orientation_mask == [1, 1, 0]
    assert spec.source.line(("levels", 1, "tasks", 0, "form")) == 9


def test_unknown_key_has_line_and_did_you_mean(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("form: paper_eq7", "from: paper_eq7"))
    assert problems(path) == [f"{path}:9: levels[1].tasks[0].from: unknown key; did you mean 'form'?"]


def test_unknown_top_level_key(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD + "resolutoin: weighted\n")
    assert problems(path) == [f"{path}:12: resolutoin: unknown key; did you mean 'resolution'?"]


def test_unknown_task_type_did_you_mean(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("type: cartesian", "type: cartesain"))
    (line,) = problems(path)
    assert line.startswith(f"{path}:5: levels[0].tasks[0]: unknown type 'cartesain'; did you mean 'cartesian'?")


def test_literal_value_did_you_mean(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("resolution: lexicographic", "resolution: weigthed"))
    (line,) = problems(path)
    assert line.startswith(f"{path}:2: resolution: 'weigthed' is not valid; did you mean 'weighted'?")


def test_wrong_type_and_range(tmp_path):
    text = GOOD.replace("scale: 0.8", "scale: fast").replace(
        "orientation_mask: [1, 1, 0]", "orientation_mask: [1, 1, 0], gain: -2"
    )
    lines = problems(write(tmp_path, "s.yaml", text))
    assert any(":5: levels[0].tasks[0].gain: input should be greater than 0" in p for p in lines)
    assert any(":11: constraints[0].scale: input should be a valid number" in p for p in lines)
    assert len(lines) == 2


def test_missing_required_key(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("name: s\n", ""))
    assert problems(path) == [f"{path}:1: name: required key is missing"]


def test_duplicate_task_names(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("name: m", "name: ee"))
    (line,) = problems(path)
    assert "task names must be unique; repeated: ee" in line


def test_yaml_syntax_error_has_line(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD.replace("  - tasks:\n      - name: m", "  - tasks:\n      - name: [m"))
    (line,) = problems(path)
    assert line.startswith(f"{path}:") and "YAML syntax error" in line
    assert int(line.split(":")[1]) >= 7


def test_duplicate_yaml_key(tmp_path):
    path = write(tmp_path, "s.yaml", GOOD + "name: t\n")
    assert problems(path) == [f"{path}:12: name: duplicate key"]


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    assert problems(path) == [f"{path}: no such file"]


def test_empty_and_non_mapping(tmp_path):
    assert problems(write(tmp_path, "e.yaml", "")) == [f"{tmp_path / 'e.yaml'}:1: empty file"]
    (line,) = problems(write(tmp_path, "l.yaml", "- a\n- b\n"))
    assert "expected a mapping at the top level" in line


def test_dotted_and_line_lookup(tmp_path):
    assert dotted(("levels", 0, "tasks", 1, "gain")) == "levels[0].tasks[1].gain"
    source = load_yaml(write(tmp_path, "s.yaml", GOOD))
    assert source.line(("levels", 0, "tasks", 0, "frame")) == 5
    assert source.line(("levels", 0, "tasks", 0, "not_there")) == 5
