import json

from typer.testing import CliRunner

from conftest import write
from isot_cli import __version__
from isot_cli.cli.app import app

runner = CliRunner()


def test_version():
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"isot {__version__}"


def test_validate_bundled_files():
    result = runner.invoke(app, ["validate"])
    assert result.exit_code == 0, result.output
    assert "pregrasp.yaml (stack)" in result.output and "workcell.xml (mjcf)" in result.output


def test_validate_bad_stack_one_line_per_problem_exit_2(tmp_path):
    path = write(tmp_path, "bad.yaml", "name: s\nresolution: weigthed\nlevels:\n  - tasks:\n"
                                       "      - {name: ee, type: cartesian, frame: tcp, gian: 2}\n")
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines == [f"{path}:2: resolution: 'weigthed' is not valid; did you mean 'weighted'? "
                     f"(valid: weighted, lexicographic)",
                     f"{path}:5: levels[0].tasks[0].gian: unknown key; did you mean 'gain'?"]
    assert "Traceback" not in result.output


def test_validate_unknown_frame_and_missing_file(tmp_path):
    path = write(tmp_path, "s.yaml", "name: s\nlevels:\n  - tasks: [{name: ee, type: position, frame: hnad}]\n")
    result = runner.invoke(app, ["validate", str(path), str(tmp_path / "missing.yaml")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines[0].startswith(f"{path}:3: levels[0].tasks[0].frame: unknown frame 'hnad'; did you mean 'hand'?")
    assert lines[1] == f"{tmp_path / 'missing.yaml'}: no such file"


def test_validate_yaml_syntax_error_and_broken_mjcf(tmp_path):
    path = write(tmp_path, "s.yaml", "name: s\nlevels: [\n")
    xml = write(tmp_path, "m.xml", "<mujoco>\n  <worldbody>\n    <geom type='sphere'/>\n  </worldbdy>\n</mujoco>\n")
    result = runner.invoke(app, ["validate", str(path), str(xml)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines[0].startswith(f"{path}:") and "YAML syntax error" in lines[0]
    assert lines[1].startswith(f"{xml}:") and "MuJoCo:" in lines[1]


def test_validate_unknown_kind(tmp_path):
    result = runner.invoke(app, ["validate", str(write(tmp_path, "x.yaml", "foo: 1\n"))])
    assert result.exit_code == 2 and "cannot tell what kind of file this is" in result.stderr


def test_schema():
    result = runner.invoke(app, ["schema", "stack"])
    assert result.exit_code == 0
    schema = json.loads(result.output)
    assert schema["title"] == "StackSpec" and "levels" in schema["properties"]
    bad = runner.invoke(app, ["schema", "stak"])
    assert bad.exit_code == 2 and "did you mean 'stack'?" in bad.stderr


def test_reach_command_prints_json_last():
    result = runner.invoke(app, ["reach", "--duration", "3"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output.strip().splitlines()[-1])
    assert summary["converged"] and summary["within_limits"] and summary["ticks"] == 3000


def test_reach_bad_target_exit_2():
    result = runner.invoke(app, ["reach", "--target", "2", "0", "0"])
    assert result.exit_code == 2 and "out of the Panda's reach" in result.stderr
