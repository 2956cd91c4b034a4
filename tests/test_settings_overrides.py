"""``--set key=value`` parsing, typed from the settings dataclass' fields (presets and peers share it)."""

from dataclasses import dataclass

import pytest

from slamlens.peers.settings import PeerSettings
from slamlens.settings_overrides import parse_overrides


@dataclass
class Example:
    count: int = 3
    scale: float = 1.0
    enabled: bool = False
    name: str = "a"
    skip: int | None = None


def test_values_take_their_field_types():
    parsed = parse_overrides(Example, ["count=7", "scale=2.5", "enabled=yes", "name=b", "skip=4"])
    assert parsed == {"count": 7, "scale": 2.5, "enabled": True, "name": "b", "skip": 4}
    assert type(parsed["skip"]) is int


def test_an_optional_field_takes_none():
    assert parse_overrides(Example, ["skip=none"]) == {"skip": None}


@pytest.mark.parametrize("item,message", [("count=x", "expected an integer"), ("skip=1.5", "expected an integer"),
                                          ("enabled=maybe", "expected true or false"), ("nope=1", "unknown setting"),
                                          ("count", "expected key=value")])  # fmt: skip
def test_bad_values_are_named(item, message):
    with pytest.raises(ValueError, match=message):
        parse_overrides(Example, [item])


def test_the_peers_relinearize_skip_is_settable():
    """``--set relinearize_skip=1`` for gtsam-isam2 used to reach PeerSettings as the string '1' and be refused."""
    settings = PeerSettings.from_dict(parse_overrides(PeerSettings, ["relinearize_skip=1"]))
    assert settings.for_peer("gtsam-isam2").relinearize_skip == 1
    assert PeerSettings.from_dict({}).for_peer("gtsam-isam2").relinearize_skip == 10
