"""``pinflex config`` for every kind, and the one table machinery behind it (pinflex._tables)."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from pinflex._tables import METADATA, Key, keys_of, ranges_of, variant
from pinflex.params import PLAUSIBLE_RANGES, DeltaParameters, Platform
from pinflex.params_rotary import ROTARY_RANGES, ROTARY_SECTIONS, RotaryDeltaParameters
from pinflex.robot_file import load_robot_file
from pinflex.robot_keys import ROTARY_KEYS, commented_toml


def _key_lines(out: str, keys: dict[str, Key]) -> None:
    """Every key on a line of its table with its unit and meaning."""
    section = None
    for row in out.splitlines():
        if row.startswith("["):
            section = row[1:row.index("]")]
        elif " = " in row and section not in (None, "robot"):
            name = row.lstrip("# ").split(" = ")[0]
            key = keys[f"{section}.{name}"]
            assert f"# [{key.unit}] {key.meaning}" in row, row


def test_config_kind_rotary_prints_the_spec_robot_that_loads_back(cli, tmp_path):
    """--kind rotary_delta: every rotary key commented with its unit; loads back as the spec's."""
    status, out, err = cli("config", "--kind", "rotary_delta")
    assert status == 0 and err == ""
    assert out == commented_toml(RotaryDeltaParameters())
    _key_lines(out, ROTARY_KEYS)
    assert {f"{s}.{n}" for s, t in tomllib.loads(out).items() if s != "robot"
            for n in t} == set(ROTARY_KEYS)
    path = tmp_path / "rotary.toml"
    path.write_text(out)
    assert load_robot_file(path) == RotaryDeltaParameters()
    assert cli("config", "--kind", "linear_delta")[1] == cli("config")[1] == commented_toml()


def test_config_of_a_urdf_robot_shows_its_override_keys(cli, tmp_path):
    """A [robot] urdf file: overrides set, the URDF's values commented out; loads back."""
    rotary = tmp_path / "rotary.toml"
    rotary.write_text('[robot]\nkind = "rotary_delta"\n[drive]\ngear_ratio = 0.05\n')
    assert cli("urdf", "--config", rotary, "--out", tmp_path / "r.urdf")[0] == 0
    generic = tmp_path / "generic.toml"
    generic.write_text('[robot]\nurdf = "r.urdf"\n[control]\nkpp = 3000.0\n')
    status, out, err = cli("config", "--config", generic, "--kind", "urdf")
    assert status == 0 and err == ""
    assert "\nkpp = 3000.0 " in out  # the override, set
    assert "\n# gear_ratio = 0.05 " in out  # the URDF's value, commented out
    assert "transmission" not in out  # revolute drives have none
    copy = tmp_path / "copy.toml"
    copy.write_text(out)
    assert load_robot_file(copy) == load_robot_file(generic)


@pytest.mark.parametrize(("argv", "match"), [
    (("--kind", "urdf"), "--kind urdf: a URDF robot's file names its URDF"),
    (("--kind", "cartesian"), "invalid choice: 'cartesian'"),
])
def test_config_bad_kind_exits_2(cli, argv, match):
    """--kind urdf without a file, or an unknown kind: exit 2 naming it."""
    status, out, err = cli("config", *argv)
    assert status == 2 and out == "" and match in err


def test_config_kind_must_match_the_file(cli, tmp_path):
    """--kind with --config of another kind: exit 2 naming --kind."""
    path = tmp_path / "linear.toml"
    path.write_text("[rod]\nmass = 0.04\n")
    status, out, err = cli("config", "--config", path, "--kind", "rotary_delta")
    assert status == 2 and out == ""
    assert "--kind rotary_delta:" in err and "describes a robot of kind linear_delta" in err


def test_every_key_is_declared_once_with_its_unit_meaning_and_range():
    """Both kinds' tables: every key once, with its unit, meaning and range.

    The ranges the validation quotes are the tables'; the rotary tables shared with the
    linear Delta are its variants (other defaults, same keys).
    """
    for params in (DeltaParameters(), RotaryDeltaParameters()):
        for cls in params.SECTIONS.values():
            for f in dataclasses.fields(cls):
                key = f.metadata[METADATA]
                assert key.unit and key.meaning, (cls.__name__, f.name)
    assert PLAUSIBLE_RANGES == ranges_of(DeltaParameters.SECTIONS)
    assert ROTARY_RANGES == ranges_of(ROTARY_SECTIONS)
    assert ROTARY_RANGES["control.kpp"][2] == "(rad/s)/rad"
    assert PLAUSIBLE_RANGES["control.kpp"][2] == "(rad/s)/m"
    for name in ("rod", "platform", "control"):
        linear, rotary = DeltaParameters.SECTIONS[name], ROTARY_SECTIONS[name]
        assert issubclass(rotary, linear)
        assert [f.name for f in dataclasses.fields(rotary)] == [
            f.name for f in dataclasses.fields(linear)]
    assert set(keys_of(ROTARY_SECTIONS)) == set(ROTARY_KEYS)


def test_a_variant_names_only_keys_of_its_base():
    """variant: other defaults of the base's keys only; a subclass found in its module."""
    with pytest.raises(TypeError, match=r"\['height'\] are not keys of Platform"):
        variant(Platform, "Tall", __name__, "A platform.", {"height": 1.0})
    heavy = variant(Platform, "Heavy", __name__, "A heavy platform.", {"mass": 2.0})
    assert heavy().mass == 2.0 and heavy().inertia == Platform().inertia
    assert heavy.__module__ == __name__ and isinstance(heavy(), Platform)
