"""Independent oracles for the numbers the capture CLI and the ball push print (issue 19).

The CLI's fast closed-form capture position is checked against the thesis's own method
(RK4 integration of the VHIP and bisection, :func:`capture_position_search`), its inverse
against that integration at the printed velocity, the LIP bound against √(z0/g)·ẋ0; the
rope pendulum's drop height and momentum (Eq. 5-11/5-12) against the geometry
δz = l (1 − cos θ), sin θ = l_ball / l, and hand-computed numbers.
"""

from __future__ import annotations

import json
import math

import pytest

from vhip_wbc.cli import main
from vhip_wbc.pendulum.bangbang import capture_position_search
from vhip_wbc.pendulum.rope import dead_point_speed_mps, drop_height_m

G = 9.81


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(("z0", "zbound", "zdd", "xd0"), [(1.0, 1.065, 2.4, 0.7), (1.0, 0.935, 2.4, 0.4)])
def test_cli_capture_position_and_velocity_against_integration(capsys, z0, zbound, zdd, xd0):
    common = ["--z0", str(z0), "--zbound", str(zbound), "--zdd", str(zdd), "--json"]
    x_cp = _json(capsys, ["capture", "bangbang", *common, "--xd0", str(xd0)])["capture_position"]
    assert x_cp == pytest.approx(capture_position_search(z0, zbound, zdd, xd0, dt=1e-3), rel=1e-4)
    # the velocity whose capture position is 0.2 m, checked by integrating at that velocity
    v = _json(capsys, ["capture", "velocity", *common, "--x0", "0.2"])["capture_velocity"]
    assert capture_position_search(z0, zbound, zdd, v, dt=1e-3) == pytest.approx(0.2, rel=1e-4)


def test_cli_lip_bound_is_the_lip_capture_point(capsys):
    out = _json(capsys, ["capture", "bounds", "--z0", "1.1", "--zmin", "1.0", "--zmax", "1.2",
                         "--xd0", "0.8", "--json"])
    assert out["lip"] == pytest.approx(math.sqrt(1.1 / G) * 0.8, rel=1e-9)


def test_rope_pendulum_eq_5_11_5_12_from_geometry():
    """Thesis 5-2-3: 6.12 m rope, ball held 2.54 m aside: δz = 0.552 m, v = 3.291 m/s,
    13.6 kg · v = 44.76 N s (the thesis measured 44.4 N s)."""
    rope, offset = 6.12, 2.54
    theta = math.asin(offset / rope)
    dz = drop_height_m(rope, offset)
    assert dz == pytest.approx(rope * (1.0 - math.cos(theta)), rel=1e-12)
    assert dz == pytest.approx(0.55198, abs=1e-5)
    v = dead_point_speed_mps(rope, offset)
    assert v == pytest.approx(3.2909, abs=1e-4)
    assert 13.6 * v == pytest.approx(44.4, rel=0.01)
