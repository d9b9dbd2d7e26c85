"""Tests of hydrodrive.presets: the moog76-102 rig as data with provenance."""

from __future__ import annotations

import tomllib
from importlib import resources

import pytest

from hydrodrive import presets
from hydrodrive.errors import ParameterError
from hydrodrive.params import UNITS, Drive

NAME = "moog76-102"


def _toml() -> dict:
    text = resources.files("hydrodrive.presets").joinpath("moog76_102.toml").read_text("utf-8")
    return tomllib.loads(text)


def test_names_and_get():
    assert presets.names() == [NAME]
    d = presets.get(NAME)
    assert isinstance(d, Drive)
    assert presets.moog76_102() == d


def test_unknown_preset_lists_the_allowed_names():
    with pytest.raises(ParameterError) as info:
        presets.get("moog-76")
    assert NAME in str(info.value)
    with pytest.raises(ParameterError):
        presets.provenance("nope")


def test_every_field_is_covered_by_the_preset_or_explicitly_defaulted():
    data = _toml()
    given = {
        f"{comp}.{fld}"
        for comp, table in data.items()
        if comp not in ("preset", "defaulted")
        for fld in table
    }
    defaulted = set(data["defaulted"])
    assert given.isdisjoint(defaulted)
    assert given | defaulted == set(UNITS)
    # the defaulted ones are exactly those whose value TOML cannot hold (None)
    flat = presets.get(NAME).flat()
    assert defaulted == {path for path, value in flat.items() if value is None}
    assert set(presets.provenance(NAME)) == set(UNITS)


def test_units_agree_with_params_units():
    for comp, table in _toml().items():
        if comp in ("preset", "defaulted"):
            continue
        for fld, entry in table.items():
            assert entry["unit"] == UNITS[f"{comp}.{fld}"], (comp, fld)
    for path, (_, unit, _) in presets.provenance(NAME).items():
        assert unit == UNITS[path]


def test_sources_paper_or_assumed_with_reason():
    prov = presets.provenance(NAME)
    paper = {p for p, (_, _, src) in prov.items() if src == "paper"}
    # docs/specification.md §6: the paper's own numbers (order: the paper's valve is first order)
    assert paper == {
        "cylinder.a1", "cylinder.a2", "supply.ps", "supply.pt", "ports.underlap",
        "valve.order",
    }
    for path, (_, _, src) in prov.items():
        if path in paper:
            continue
        head, _, reason = src.partition(": ")
        assert head in ("assumed", "default"), (path, src)
        assert len(reason.strip()) > 5, (path, src)


def test_paper_values_at_their_published_precision():
    d = presets.get(NAME)
    # docs/specification.md §6 / the paper: A1 = 11.43 cm², A2 = 5.80 cm², Ps = 70 bar,
    # PT = 0, u = 4.5 µm
    assert d.cylinder.a1 == pytest.approx(11.43e-4, rel=1e-12)
    assert d.cylinder.a2 == pytest.approx(5.80e-4, rel=1e-12)
    assert round(d.gamma, 4) == 1.9707
    assert d.supply.ps == 70e5 and d.supply.pt == 0.0
    assert d.ports.underlap == pytest.approx(4.5e-6, rel=1e-12)
    assert d.ports.symmetric
    assert d.valve.order == 1


def test_assumed_values_of_spec_table():
    d = presets.get(NAME)
    assert d.valve.stroke == pytest.approx(2.54e-4)
    assert d.ports.w == pytest.approx(11.35e-3)
    assert d.fluid.cd == 0.61 and d.fluid.rho == 870.0 and d.fluid.nu == pytest.approx(32e-6)
    assert d.fluid.bulk == 1.0e9
    assert d.valve.tau == 5e-3
    assert d.valve.ka == 4e-3 and d.valve.ks == 6.35e-3
    assert d.valve.gain * 10.0 == pytest.approx(d.valve.stroke)  # 10 V -> full stroke
    assert d.cylinder.stroke == 0.25
    assert d.cylinder.v01 == d.cylinder.v02 == 5e-5
    assert d.load.mass == 20.0 and d.load.coulomb == 150.0 and d.load.viscous == 1000.0
    # the paper's model has no leakage: clearance off, the source says how to enable it
    value, unit, source = presets.provenance(NAME)["ports.radial_clearance"]
    assert value == 0.0 and unit == "m"
    assert "no leakage" in source and "2.5e-6" in source


def test_preset_matches_library_defaults():
    # Drive() is documented as the default rig
    assert presets.get(NAME) == Drive()


def test_provenance_values_equal_the_drive():
    flat = presets.get(NAME).flat()
    for path, (value, _, _) in presets.provenance(NAME).items():
        assert value == flat[path], path


def test_describe_rows_for_a_listing():
    rows = presets.describe(NAME)
    assert [r[0] for r in rows] == list(UNITS)
    assert all(len(r) == 5 and all(isinstance(c, str) for c in r) for r in rows)
    row = dict((r[0], r) for r in rows)["supply.ps"]
    assert row[1:4] == ("7e+06", "Pa", "paper")


def _entry(value, unit, source="assumed: test"):
    return {"value": value, "unit": unit, "source": source}


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"cylinder": {"a1": _entry(1e-3, "cm^2")}}, "unit must be 'm\\^2'"),
        ({"cylinder": {"a1": _entry(1e-3, "m^2", "guess")}}, "source must be"),
        ({"cylinder": {"a1": _entry(1e-3, "m^2", "assumed: ")}}, "source must be"),
        ({"cylinder": {"a9": _entry(1e-3, "m^2")}}, "not a parameter"),
        ({"cylinder": {"a1": {"value": 1e-3, "unit": "m^2"}}}, "value = "),
        ({"cylinder": {"a1": _entry(-1e-3, "m^2")}}, "cylinder.a1"),
        ({"defaulted": {"load.statik": "x"}}, "not a parameter"),
        ({"load": {"static": _entry(200.0, "N")}, "defaulted": {"load.static": "x"}},
         "also given"),
    ],
)
def test_loader_rejects_inconsistent_preset_data(data, match):
    with pytest.raises(ParameterError, match=match):
        presets._parse(data, "test.toml")
