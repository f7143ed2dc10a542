"""The pendulum library is pure numpy: importing it loads neither MuJoCo nor Pinocchio."""

import subprocess
import sys


def test_pendulum_imports_no_simulator_or_dynamics_library():
    code = (
        "import sys, vhip_wbc.pendulum, vhip_wbc.pendulum.orbital_energy, vhip_wbc.cli.capture\n"
        "heavy = ('mujoco', 'pinocchio', 'pin', 'scipy')\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in heavy)\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == ""
