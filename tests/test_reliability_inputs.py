"""Bad input of every kind: one line naming file, field and what is allowed, exit 2,
nothing written, no traceback — checked before anything runs (issue "Nothing lost")."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from search_helpers import FAKE_LOADER, FAKE_TRIAL, search_argv, tree_snapshot, write_scenario

from vhip_wbc.cli import main
from vhip_wbc.exceptions import ScenarioError
from vhip_wbc.paths import SCENARIOS_DIR
from vhip_wbc.scenario import (
    MAX_YAML_DEPTH,
    apply_overrides,
    load_scenario,
    load_yaml_text,
    read_scenario_mapping,
)

SCENARIO = SCENARIOS_DIR / "valkyrie_rear_default.yaml"


def one_line_exit_2(capsys, argv: list[str], *needles: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in err, err
    return err


# --------------------------------------------------------------------------- YAML files


@pytest.mark.parametrize(("content", "needle"), [
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "not UTF-8 text"),
    (b"robot: valkyrie_scale\x00\x00\x01", "binary file"),
    ("robot: caf\u00e9\n".encode("latin-1"), "not UTF-8 text"),
    (b"[" * 5000 + b"]" * 5000, "nested deeper than"),
    (b"a: " + b"{b: " * 3000 + b"1" + b"}" * 3000, "nested deeper than"),
    (b"robot: x\nrobot: y\n", "duplicate key 'robot' at line 2 (first at line 1)"),
    (b"push:\n  direction_deg: 0\n  direction_deg: 90\n", "duplicate key 'direction_deg'"),
    (b"robot: [unclosed\n", "malformed YAML (line"),
])
def test_bad_scenario_files(tmp_path, capsys, content, needle):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    out = tmp_path / "runs"
    one_line_exit_2(capsys, ["trial", str(path), "--out", str(out)], str(path), needle)
    assert not out.exists()


def alias_bomb(levels: int = 12) -> str:
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for k in range(1, levels):
        prev = f"*a{k - 1}"
        lines.append(f"a{k}: &a{k} [{', '.join([prev] * 10)}]")
    return "\n".join(lines) + "\nrobot: valkyrie_scale\n"


def test_alias_bomb_rejected_before_search_fingerprints(tmp_path, capsys):
    path = tmp_path / "bomb.yaml"
    path.write_text(alias_bomb())
    out = tmp_path / "s"
    # search fingerprints the raw file (scenario digest): bounded before that, too
    one_line_exit_2(capsys, ["search", str(path), "--out", str(out), "--quiet"],
                    "expands to more than 100000 values")
    assert not out.exists()
    with pytest.raises(ScenarioError, match="expands to more than"):
        read_scenario_mapping(path)


def test_depth_limit_is_generous_for_real_files():
    nested = "a: " + "{b: " * (MAX_YAML_DEPTH - 2) + "1" + "}" * (MAX_YAML_DEPTH - 2)
    expected: object = 1
    for _ in range(MAX_YAML_DEPTH - 2):
        expected = {"b": expected}
    assert load_yaml_text(nested, "x") == {"a": expected}  # read whole, to the innermost 1


def test_scientific_notation_is_a_number_in_files_and_set(tmp_path):
    assert load_yaml_text("[1e9, 2e-1, -3E+2, .5e1, 1.0e+7, 1_000e0, 0.25, abc1e5]", "x") == \
        [1e9, 0.2, -300.0, 5.0, 1e7, 1000.0, 0.25, "abc1e5"]
    text = SCENARIO.read_text().replace("normalized_impulse: 0.25", "normalized_impulse: 2e-1")
    path = tmp_path / "sci.yaml"
    path.write_text(text)
    assert load_scenario(path).push.normalized_impulse == 0.2
    s = load_scenario(SCENARIO, ["push.normalized_impulse=3e-1", "duration_s=5e0"])
    assert s.push.normalized_impulse == 0.3 and s.duration_s == 5.0


@pytest.mark.parametrize("item", ["push..direction_deg=90", ".push=1", "push.=1", "=1"])
def test_empty_key_segments_rejected(item):
    with pytest.raises(ScenarioError, match="empty key segment"):
        apply_overrides({"push": {}}, [item], "x")


def test_set_value_bounded_too():
    with pytest.raises(ScenarioError, match="--set: a: line 1: nested deeper"):
        apply_overrides({}, ["a=" + "[" * 100 + "]" * 100], "x")
    with pytest.raises(ScenarioError, match="duplicate key 'k'"):
        apply_overrides({}, ["a={k: 1, k: 2}"], "x")


# --------------------------------------------------------------------------- magnitudes


@pytest.mark.parametrize(("override", "field", "needle"), [
    ("push.normalized_impulse=1.0e+7", "push.normalized_impulse", "[0, 10] (m/s"),
    ("push.normalized_impulse=10.5", "push.normalized_impulse", "36 km/h"),
    ("push.impulse_ns=1e6", "push.impulse_ns", "[0, 2000] (N s"),
    ("push.force_n=1e9", "push.force_n", "[0, 20000] (N"),
    ("push.force_n=19000", "push.force_n", "impulse of 2850 N s"),
])
def test_absurd_pushes_rejected(tmp_path, capsys, override, field, needle):
    argv = ["trial", str(SCENARIO), "--out", str(tmp_path / "runs"), "--set", override]
    if override.startswith(("push.impulse_ns", "push.force_n")):
        argv += ["--set", "push.normalized_impulse=null"]
    one_line_exit_2(capsys, argv, f"{field}: ", needle)
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(("extra", "needle"), [
    (("--max-impulse", "50"), "max_impulse: expected at most 10 m/s"),
    (("--impulse-cap", "1e7"), "impulse_cap: expected at most 10 m/s"),
    (("--resolution", "1e-9"), "resolution: expected a number in [0.0001, 1] m/s"),
    (("--resolution", "5"), "resolution: expected a number in [0.0001, 1] m/s"),
])
def test_absurd_search_bracket_rejected(tmp_path, capsys, extra, needle):
    scen = write_scenario(tmp_path, sleep_s=0)
    out = tmp_path / "s"
    one_line_exit_2(capsys, search_argv(scen, out, *extra), needle)
    assert not out.exists()


@pytest.mark.parametrize("argv", [
    ["capture", "bangbang", "--z0", "1.0", "--zbound", "1.065", "--zdd", "1e308", "--xd0", "1"],
    ["capture", "velocity", "--z0", "1.0", "--zbound", "1.065", "--zdd", "2.4", "--x0", "inf"],
    ["capture", "bounds", "--z0", "1.0", "--zmin", "0.9", "--zmax", "1e300", "--xd0", "1"],
])
def test_capture_overflow_is_input_error(capsys, argv):
    one_line_exit_2(capsys, argv, "expected a finite number within ±10000")


def test_bench_repeats_zero(capsys):
    one_line_exit_2(capsys, ["bench", "--repeats", "0"], "--repeats must be an integer >= 1")


# --------------------------------------------------------------------------- baselines


@pytest.fixture()
def baseline(tmp_path, capsys):
    scen = write_scenario(tmp_path, sleep_s=0)
    path = tmp_path / "base.json"
    assert main(search_argv(scen, tmp_path / "s", "--directions", "0,180", "--rechecks", "0",
                            "--workers", "1", "--save-baseline", str(path))) == 0
    capsys.readouterr()
    return path


REGRESS = ["--workers", "1", "--quiet", "--trial-fn", FAKE_TRIAL,
           "--scenario-loader", FAKE_LOADER]


def edit(path: Path, fn) -> None:
    doc = json.loads(path.read_text())
    fn(doc)
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize(("change", "update", "needle"), [
    (lambda d: d["results"][0].update(direction_deg="abc"), False,
     "results[0].direction_deg: expected a number of degrees, got 'abc'"),
    (lambda d: d["results"][1].pop("direction_deg"), False,
     "results[1].direction_deg: expected a number of degrees, got 'nothing'"),
    (lambda d: d["results"][0].update(max_normalized_impulse="0.3"), False,
     "results[0].max_normalized_impulse: expected null or a number >= 0 (m/s), got '0.3'"),
    (lambda d: d.update(directions_deg=[]), True,
     "directions_deg: expected a non-empty list of degrees in [0, 360), got []"),
    (lambda d: d.update(directions_deg=["0"]), False, "directions_deg[0]: expected a number"),
    (lambda d: d["bracket"].update(max_normalized_impulse="0.5"), False,
     "max_normalized_impulse: expected a finite number, got '0.5'"),
    (lambda d: d["bracket"].update(rechecks="2"), False, "bracket.rechecks: expected an integer"),
    (lambda d: d.update(results={}), False, "results: expected a list of records"),
])
def test_malformed_baselines_refused_before_running(baseline, tmp_path, capsys, change,
                                                    update, needle):
    edit(baseline, change)
    before = tree_snapshot(tmp_path)
    argv = ["regress", str(baseline), *REGRESS, "--out", str(tmp_path / "rerun")]
    one_line_exit_2(capsys, argv + (["--update"] if update else []), str(baseline), needle)
    assert tree_snapshot(tmp_path) == before


@pytest.mark.parametrize(("content", "needle"), [
    (b"\xff\xfe\x00binary", "not UTF-8 text"),
    (b"[" * 100000, "nested too deeply"),
    (b'{"format": 1', "not JSON"),
])
def test_unreadable_baseline_files(tmp_path, capsys, content, needle):
    path = tmp_path / "base.json"
    path.write_bytes(content)
    one_line_exit_2(capsys, ["regress", str(path), *REGRESS], str(path), needle)


def test_baseline_cannot_choose_code_to_run(baseline, tmp_path, capsys):
    def others() -> dict:
        return {k: v for k, v in tree_snapshot(tmp_path).items() if k != "base.json"}

    edit(baseline, lambda d: d.update(trial_fn="os:getcwd"))
    before = others()
    one_line_exit_2(capsys, ["regress", str(baseline), *REGRESS],
                    "trial_fn: names 'os:getcwd'", "a data file does not choose code to run",
                    "pass --trial-fn os:getcwd")
    edit(baseline, lambda d: d.update(trial_fn=FAKE_TRIAL, scenario_loader="os:getcwd"))
    one_line_exit_2(capsys, ["regress", str(baseline), *REGRESS],
                    "scenario_loader: names 'os:getcwd'")
    # the default trial function is the only one a baseline may name without a flag
    edit(baseline, lambda d: d.update(scenario_loader=FAKE_LOADER))
    one_line_exit_2(capsys, ["regress", str(baseline), "--workers", "1"],
                    f"trial_fn: names '{FAKE_TRIAL}'")
    assert others() == before
