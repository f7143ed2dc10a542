import pytest

from vhip_wbc.exceptions import SearchInputError
from vhip_wbc.search.directions import parse_controllers, parse_directions


def test_list_and_range():
    assert parse_directions("0,90,180") == (0.0, 90.0, 180.0)
    r = parse_directions("0:360:5")
    assert len(r) == 72 and r[0] == 0.0 and r[-1] == 355.0
    assert parse_directions("0:180:45, 270") == (0.0, 45.0, 90.0, 135.0, 270.0)
    assert parse_directions("0:1:0.1")[-1] == pytest.approx(0.9)
    assert len(parse_directions("0:1:0.1")) == 10


@pytest.mark.parametrize("text,needle", [
    ("a,b", "expected a number"),
    ("0:360", "start:stop:step"),
    ("0:360:0", "step must be > 0"),
    ("90:0:5", "empty"),
    ("0,,90", "empty item"),
    ("360", "outside [0, 360)"),
    ("-5", "outside"),
    ("0,90,0", "twice"),
    ("nan", "finite"),
    ("", "at least one"),
])
def test_bad_directions(text, needle):
    with pytest.raises(SearchInputError, match=r"^--directions: ") as exc:
        parse_directions(text)
    assert needle in str(exc.value)


def test_controllers():
    assert parse_controllers("default,vertical_motion") == ("default", "vertical_motion")
    assert parse_controllers(" vertical_motion ") == ("vertical_motion",)
    with pytest.raises(SearchInputError, match="unknown controller 'mpc'"):
        parse_controllers("default,mpc")
    with pytest.raises(SearchInputError, match="twice"):
        parse_controllers("default,default")
