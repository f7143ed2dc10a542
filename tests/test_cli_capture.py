"""``vhip-wbc capture``: JSON outputs and one-line errors with exit code 2."""

import json

import pytest

from vhip_wbc import pendulum
from vhip_wbc.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_bounds_json(capsys):
    out = _json(
        capsys,
        [
            "capture",
            "bounds",
            "--z0",
            "1.0",
            "--zmin",
            "0.935",
            "--zmax",
            "1.065",
            "--xd0",
            "1.0",
            "--json",
        ],
    )
    assert set(out) == {"lip", "ballistic", "zmax_bound", "zmin_bound"}  # the --json keys
    # oracles: the LIP capture point √(z0/g)·ẋ0 (Eq. 2-8), the unsupported CoM landing
    # after √(2 z0/g) (Eq. 3-6), and Lemma 1 (every bang-bang capture of RK4 + bisection,
    # up to z_max or down to z_min, lies inside [zmax_bound, zmin_bound])
    assert out["lip"] == pytest.approx((1.0 / 9.81) ** 0.5, rel=1e-12)
    assert out["ballistic"] == pytest.approx((2.0 / 9.81) ** 0.5, rel=1e-12)
    assert out["zmax_bound"] < out["lip"] < out["zmin_bound"] < out["ballistic"]
    for zdd in (2.4, 50.0):
        assert out["zmax_bound"] < pendulum.capture_position_search(1.0, 1.065, zdd, 1.0) < out["lip"]
        assert out["lip"] < pendulum.capture_position_search(1.0, 0.935, zdd, 1.0) < out["zmin_bound"]
    # the impulsive limit reaches the bounds (Fig. 3-3)
    assert pendulum.capture_position_search(1.0, 1.065, 5000.0, 1.0) == pytest.approx(
        out["zmax_bound"], rel=0.02)


def test_bangbang_and_velocity_json(capsys):
    out = _json(
        capsys,
        [
            "capture",
            "bangbang",
            "--z0",
            "1.0",
            "--zbound",
            "1.065",
            "--zdd",
            "2.4",
            "--xd0",
            "1.0",
            "--json",
        ],
    )
    # the thesis method (RK4 + bisection), not the closed form the CLI itself calls
    assert out["capture_position"] == pytest.approx(
        pendulum.capture_position_search(1.0, 1.065, 2.4, 1.0, dt=1e-3), rel=1e-4)
    # the velocity command: integrating the thesis's method at the printed velocity
    # captures at the requested distance (not the round trip x0/gain = 1 for x0 = gain)
    back = _json(capsys, ["capture", "velocity", "--z0", "1.0", "--zbound", "1.065", "--zdd",
                          "2.4", "--x0", "0.25", "--json"])
    assert pendulum.capture_position_search(1.0, 1.065, 2.4, back["capture_velocity"],
                                            dt=1e-3) == pytest.approx(0.25, rel=1e-4)


def test_g_option_changes_the_answer(capsys):
    moon = _json(
        capsys,
        [
            "capture",
            "bangbang",
            "--z0",
            "1",
            "--zbound",
            "0.9",
            "--zdd",
            "1",
            "--xd0",
            "1",
            "--g",
            "1.62",
            "--json",
        ],
    )
    earth = _json(
        capsys,
        [
            "capture",
            "bangbang",
            "--z0",
            "1",
            "--zbound",
            "0.9",
            "--zdd",
            "1",
            "--xd0",
            "1",
            "--json",
        ],
    )
    assert moon["capture_position"] > 2 * earth["capture_position"]
    # each against the thesis's integration + bisection with its own g
    assert moon["capture_position"] == pytest.approx(
        pendulum.capture_position_search(1.0, 0.9, 1.0, 1.0, g=1.62, dt=1e-3), rel=1e-4)
    assert earth["capture_position"] == pytest.approx(
        pendulum.capture_position_search(1.0, 0.9, 1.0, 1.0, dt=1e-3), rel=1e-4)


def test_human_readable_output(capsys):
    assert (
        main(["capture", "bounds", "--z0", "1", "--zmin", "0.9", "--zmax", "1.1", "--xd0", "1"])
        == 0
    )
    printed = {k: float(v) for k, v, _ in (line.split() for line in capsys.readouterr().out.splitlines())}
    # LIP capture point √(z0/g)·ẋ0; ballistic: the unsupported CoM lands after √(2 z0/g)
    assert printed["lip"] == pytest.approx((1 / 9.81) ** 0.5, abs=1e-6)
    assert printed["ballistic"] == pytest.approx((2 / 9.81) ** 0.5, abs=1e-6)
    assert printed["zmax_bound"] < printed["lip"] < printed["zmin_bound"] < printed["ballistic"]


@pytest.mark.parametrize(
    "argv,message",
    [
        (
            ["bounds", "--z0", "1.0", "--zmin", "1.2", "--zmax", "1.1", "--xd0", "1"],
            "--zmin: must be below --z0 (1.0 m), got 1.2",
        ),
        (
            ["bounds", "--z0", "1.0", "--zmin", "0.9", "--zmax", "0.95", "--xd0", "1"],
            "--zmax: must be above --z0 (1.0 m), got 0.95",
        ),
        (
            ["bounds", "--z0", "-1", "--zmin", "0.9", "--zmax", "1.1", "--xd0", "1"],
            "--z0: must be positive (m), got -1.0",
        ),
        (
            ["bounds", "--z0", "1", "--zmin", "0.9", "--zmax", "1.1", "--xd0", "0"],
            "--xd0: must be positive (m/s), got 0.0",
        ),
        (
            ["bangbang", "--z0", "1", "--zbound", "1", "--zdd", "2", "--xd0", "1"],
            "--zbound: must differ from --z0 (1.0 m)",
        ),
        (
            ["bangbang", "--z0", "1", "--zbound", "1.1", "--zdd", "-2", "--xd0", "1"],
            "--zdd: must be positive (m/s²), got -2.0",
        ),
        (
            ["bangbang", "--z0", "1", "--zbound", "1.1", "--zdd", "2", "--xd0", "1", "--g", "0"],
            "--g: must be positive (m/s²), got 0.0",
        ),
        (
            ["velocity", "--z0", "1", "--zbound", "0", "--zdd", "2", "--x0", "0.3"],
            "--zbound: must be positive (m), got 0.0",
        ),
        (
            ["velocity", "--z0", "1", "--zbound", "1.1", "--zdd", "2", "--x0", "-0.3"],
            "--x0: must be positive (m), got -0.3",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    assert main(["capture", *argv, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("vhip-wbc capture: error: " + message)


def test_missing_argument_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["capture", "bangbang", "--z0", "1"])
    assert info.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
