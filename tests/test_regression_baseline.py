"""The CI regression on recoverable impulse (issue 5): the committed baseline's search is
re-run with the current controller; a recoverable impulse falling by more than one
resolution step fails the suite. After a deliberate change: `vhip-wbc regress
experiments/baselines/valkyrie_scale.json --update` and commit the new baseline."""

from __future__ import annotations

from vhip_wbc.cli import main
from vhip_wbc.paths import EXPERIMENTS_DIR

BASELINE = EXPERIMENTS_DIR / "baselines" / "valkyrie_scale.json"


def test_recoverable_impulse_not_regressed(capsys):
    rc = main(["regress", str(BASELINE), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0, out
