"""Tests of hydrodrive.params: defaults, every validation rule, replace, dicts, units."""

from __future__ import annotations

import dataclasses
import json
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydrodrive.errors import ParameterError
from hydrodrive.params import (
    DESCRIPTIONS,
    UNITS,
    Cylinder,
    Drive,
    Fluid,
    Load,
    Ports,
    Supply,
    Valve,
)

COMPONENTS = {
    "valve": Valve,
    "ports": Ports,
    "fluid": Fluid,
    "cylinder": Cylinder,
    "load": Load,
    "supply": Supply,
}

# The table of docs/architecture.md: (component.field, unit, default). Field names, units and
# defaults are a contract other layers code against.
ARCHITECTURE_TABLE = [
    ("valve.ka", "A/V", 4e-3),
    ("valve.ks", "m/A", 6.35e-3),
    ("valve.tau", "s", 5e-3),
    ("valve.stroke", "m", 2.54e-4),
    ("valve.order", "-", 1),
    ("valve.wn", "rad/s", 2 * math.pi * 100),
    ("valve.zeta", "-", 0.7),
    ("valve.stages", "-", None),
    ("ports.w", "m", 11.35e-3),
    ("ports.underlap", "m", 4.5e-6),
    ("ports.laps", "m", None),
    ("ports.radial_clearance", "m", 0.0),
    ("fluid.rho", "kg/m^3", 870.0),
    ("fluid.nu", "m^2/s", 32e-6),
    ("fluid.cd", "-", 0.61),
    ("fluid.bulk", "Pa", 1.0e9),
    ("fluid.air_fraction", "-", 0.0),
    ("fluid.p_cav", "Pa", -0.95e5),
    ("fluid.p_transition", "Pa", 1e4),
    ("fluid.re_critical", "-", 10.0),
    ("fluid.nuclei_fraction", "-", 1e-5),
    ("cylinder.a1", "m^2", 11.43e-4),
    ("cylinder.a2", "m^2", 5.80e-4),
    ("cylinder.stroke", "m", 0.25),
    ("cylinder.v01", "m^3", 5e-5),
    ("cylinder.v02", "m^3", 5e-5),
    ("cylinder.leakage", "m^3/(s*Pa)", 0.0),
    ("cylinder.endstop_stiffness", "N/m", 1e8),
    ("cylinder.endstop_damping", "N*s/m", 6e4),
    ("load.mass", "kg", 20.0),
    ("load.viscous", "N*s/m", 1000.0),
    ("load.coulomb", "N", 150.0),
    ("load.static", "N", None),
    ("load.v_stribeck", "m/s", 5e-3),
    ("load.v_smooth", "m/s", 1e-3),
    ("load.force", "N", 0.0),
    ("supply.ps", "Pa", 70e5),
    ("supply.pt", "Pa", 0.0),
]


class FakeSignal:
    """Stands in for a hydrodrive.commands signal (duck-typed: pack + breakpoints)."""

    def pack(self):
        return np.array([1.0, 2.0])

    def breakpoints(self, t_end):
        return [0.5]

    def __repr__(self):
        return "FakeSignal()"


# ------------------------------------------------------------------------------ defaults
def test_defaults_are_the_architecture_table():
    flat = Drive().flat()
    assert list(flat) == [row[0] for row in ARCHITECTURE_TABLE]
    for path, unit, default in ARCHITECTURE_TABLE:
        assert UNITS[path] == unit, path
        if default is None:
            assert flat[path] is None, path
        else:
            assert flat[path] == pytest.approx(default, rel=1e-15), path


def test_units_and_descriptions_cover_every_field():
    paths = {f"{c}.{f.name}" for c, cls in COMPONENTS.items() for f in dataclasses.fields(cls)}
    assert set(UNITS) == paths
    assert set(DESCRIPTIONS) == paths
    assert all(isinstance(u, str) and u for u in UNITS.values())
    assert all(isinstance(d, str) and len(d) > 3 for d in DESCRIPTIONS.values())


def test_docstrings_give_every_field_with_a_unit():
    for comp, cls in COMPONENTS.items():
        doc = cls.__doc__
        for f in dataclasses.fields(cls):
            unit = UNITS[f"{comp}.{f.name}"]
            assert f"{f.name} :" in doc, (cls.__name__, f.name)
            block = doc.split(f"{f.name} :", 1)[1].split(" : ", 1)[0]
            assert f"[{unit}]" in block, (cls.__name__, f.name, unit)


def test_frozen_slots_hashable_picklable():
    d = Drive()
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.supply.ps = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.supply = Supply()  # type: ignore[misc]
    assert not hasattr(d.cylinder, "__dict__")
    assert hash(d) == hash(Drive())
    assert pickle.loads(pickle.dumps(d)) == d


def test_values_are_normalised_to_float():
    c = Cylinder(a1=1, a2=1, stroke=np.float32(0.5))
    assert type(c.a1) is float and type(c.a2) is float and type(c.stroke) is float
    assert Valve(order=2.0).order == 2 and type(Valve(order=2.0).order) is int
    assert Ports(laps=[1e-6, 2e-6, 0, -1e-6]).laps == (1e-6, 2e-6, 0.0, -1e-6)


# ---------------------------------------------------------------------------- validation
NAN, INF = float("nan"), float("inf")

INVALID = [
    # (component class, kwargs, expected field path)
    (Valve, {"ka": 0.0}, "valve.ka"),
    (Valve, {"ka": -1.0}, "valve.ka"),
    (Valve, {"ks": 0.0}, "valve.ks"),
    (Valve, {"tau": 0.0}, "valve.tau"),
    (Valve, {"tau": -1e-3}, "valve.tau"),
    (Valve, {"stroke": 0.0}, "valve.stroke"),
    (Valve, {"order": 3}, "valve.order"),
    (Valve, {"order": 0}, "valve.order"),
    (Valve, {"order": 1.5}, "valve.order"),
    (Valve, {"order": True}, "valve.order"),
    (Valve, {"order": "1"}, "valve.order"),
    (Valve, {"wn": 0.0}, "valve.wn"),
    (Valve, {"zeta": 0.0}, "valve.zeta"),
    (Valve, {"zeta": -0.1}, "valve.zeta"),
    (Ports, {"w": 0.0}, "ports.w"),
    (Ports, {"w": -1e-3}, "ports.w"),
    (Ports, {"underlap": NAN}, "ports.underlap"),
    (Ports, {"laps": (1e-6, 1e-6, 1e-6)}, "ports.laps"),
    (Ports, {"laps": (1e-6,) * 5}, "ports.laps"),
    (Ports, {"laps": 1e-6}, "ports.laps"),
    (Ports, {"laps": "abcd"}, "ports.laps"),
    (Ports, {"laps": (1e-6, NAN, 1e-6, 1e-6)}, "ports.laps[1]"),
    (Ports, {"laps": (1e-6, 1e-6, 1e-6, INF)}, "ports.laps[3]"),
    (Ports, {"laps": (1e-6, True, 1e-6, 1e-6)}, "ports.laps[1]"),
    (Ports, {"radial_clearance": -1e-9}, "ports.radial_clearance"),
    (Fluid, {"rho": 0.0}, "fluid.rho"),
    (Fluid, {"nu": 0.0}, "fluid.nu"),
    (Fluid, {"cd": 0.0}, "fluid.cd"),
    (Fluid, {"cd": 1.01}, "fluid.cd"),
    (Fluid, {"bulk": 0.0}, "fluid.bulk"),
    (Fluid, {"bulk": -1e9}, "fluid.bulk"),
    (Fluid, {"air_fraction": -0.01}, "fluid.air_fraction"),
    (Fluid, {"air_fraction": 1.0}, "fluid.air_fraction"),
    (Fluid, {"p_cav": -2e5}, "fluid.p_cav"),
    (Fluid, {"p_transition": 0.0}, "fluid.p_transition"),
    (Cylinder, {"a1": 0.0}, "cylinder.a1"),
    (Cylinder, {"a1": -1.0}, "cylinder.a1"),
    (Cylinder, {"a2": 0.0}, "cylinder.a2"),
    (Cylinder, {"stroke": 0.0}, "cylinder.stroke"),
    (Cylinder, {"v01": -1e-9}, "cylinder.v01"),
    (Cylinder, {"v02": -1e-9}, "cylinder.v02"),
    (Cylinder, {"leakage": -1e-15}, "cylinder.leakage"),
    (Cylinder, {"endstop_stiffness": -1.0}, "cylinder.endstop_stiffness"),
    (Cylinder, {"endstop_damping": -1.0}, "cylinder.endstop_damping"),
    (Load, {"mass": 0.0}, "load.mass"),
    (Load, {"viscous": -1.0}, "load.viscous"),
    (Load, {"coulomb": -1.0}, "load.coulomb"),
    (Load, {"static": 100.0}, "load.static"),
    (Load, {"static": -1.0, "coulomb": 0.0}, "load.static"),
    (Load, {"static": NAN}, "load.static"),
    (Load, {"v_stribeck": 0.0}, "load.v_stribeck"),
    (Load, {"v_smooth": 0.0}, "load.v_smooth"),
    (Load, {"v_smooth": -1e-3}, "load.v_smooth"),
    (Load, {"force": INF}, "load.force"),
    (Load, {"force": "1 kN"}, "load.force"),
    (Load, {"force": object()}, "load.force"),
    (Load, {"force": True}, "load.force"),
    (Supply, {"ps": 0.0}, "supply.ps"),
    (Supply, {"ps": 1e5, "pt": 2e5}, "supply.ps"),
    (Supply, {"ps": 1e5, "pt": 1e5}, "supply.ps"),
    (Supply, {"pt": NAN}, "supply.pt"),
]


@pytest.mark.parametrize(("cls", "kwargs", "path"), INVALID)
def test_invalid_value_raises_with_field_path(cls, kwargs, path):
    with pytest.raises(ParameterError) as info:
        cls(**kwargs)
    assert info.value.field == path
    assert str(info.value).startswith(path + " = ")
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("path", [p for p, _, d in ARCHITECTURE_TABLE if isinstance(d, float)])
@pytest.mark.parametrize("bad", [NAN, INF, -INF, True, False, "1.0", None, 1j])
def test_non_finite_bool_and_non_numbers_rejected_everywhere(path, bad):
    comp, name = path.split(".")
    if name in ("static", "p_transition") and bad is None:  # the documented "unset" value
        return
    if name == "force" and bad is None:
        bad = "none"
    with pytest.raises(ParameterError) as info:
        COMPONENTS[comp](**{name: bad})
    assert info.value.field == path
    assert UNITS[path] in str(info.value) or UNITS[path] == "-"


def test_error_message_carries_value_rule_and_unit():
    with pytest.raises(ParameterError) as info:
        Cylinder(a1=-1.0)
    assert str(info.value) == "cylinder.a1 = -1.0 m^2: must be > 0"
    assert (info.value.value, info.value.unit) == (-1.0, "m^2")
    with pytest.raises(ParameterError, match="load.coulomb = 150"):
        Load(static=100.0)
    with pytest.raises(ParameterError, match="supply.pt = 200000"):
        Supply(ps=1e5, pt=2e5)


def test_boundary_values_accepted():
    assert Fluid(cd=1.0).cd == 1.0
    assert Fluid(air_fraction=0.0).air_fraction == 0.0
    assert Cylinder(v01=0.0, v02=0.0, leakage=0.0).v01 == 0.0
    assert Ports(radial_clearance=0.0, underlap=-5e-6).underlap == -5e-6
    assert Ports(underlap=0.0).underlap == 0.0
    assert Load(static=150.0).static == 150.0
    assert Load(coulomb=0.0, viscous=0.0).coulomb == 0.0
    assert Supply(ps=1.0, pt=0.0).ps == 1.0
    assert Supply(ps=-1e4, pt=-2e4).pt == -2e4
    assert Valve(order=2).order == 2


def test_cross_component_tank_above_cavitation():
    with pytest.raises(ParameterError) as info:
        Drive(supply=Supply(ps=1e5, pt=-0.96e5))
    assert info.value.field == "supply.pt"
    assert "fluid.p_cav" in str(info.value)
    with pytest.raises(ParameterError):
        Drive(supply=Supply(ps=1e5, pt=-0.95e5))  # equal is not above
    assert Drive(supply=Supply(ps=1e5, pt=-0.5e5)).supply.pt == -0.5e5
    # the same check through replace, in either component
    with pytest.raises(ParameterError, match="supply.pt"):
        Drive().replace(**{"supply.pt": -0.96e5})
    with pytest.raises(ParameterError, match="supply.pt"):
        Drive(supply=Supply(ps=1e5, pt=-0.5e5)).replace(**{"fluid.p_cav": -0.4e5})


def test_cavitation_pressure_is_below_atmospheric():
    # the gas model takes −p_cav as the gas pressure at 0 bar gauge: p_cav >= 0 is meaningless
    for bad in (0.0, 1e3):
        with pytest.raises(ParameterError, match="fluid.p_cav") as info:
            Drive().replace(**{"fluid.p_cav": bad})
        assert "< 0" in str(info.value)


@pytest.mark.parametrize("comp", list(COMPONENTS))
def test_drive_rejects_wrong_component_types(comp):
    wrong = Valve() if comp != "valve" else Ports()
    with pytest.raises(ParameterError) as info:
        Drive(**{comp: wrong})
    assert info.value.field == comp
    with pytest.raises(ParameterError):
        Drive(**{comp: {}})


# ------------------------------------------------------------------------- derived values
def test_valve_gain_and_from_rated():
    v = Valve()
    assert v.gain == pytest.approx(4e-3 * 6.35e-3)
    r = Valve.from_rated(40e-3, 2.54e-4)
    assert r.ka == pytest.approx(4e-3) and r.ks == pytest.approx(6.35e-3)
    assert r.stroke == 2.54e-4
    assert r.gain * 10.0 == pytest.approx(r.stroke)  # rated voltage gives full stroke
    r2 = Valve.from_rated(0.1, 5e-4, rated_voltage=5.0, tau=2e-3, order=2)
    assert r2.ka == pytest.approx(0.02) and r2.gain * 5.0 == pytest.approx(5e-4)
    assert (r2.tau, r2.order) == (2e-3, 2)
    with pytest.raises(ParameterError, match="valve.rated_current"):
        Valve.from_rated(0.0, 2.54e-4)
    with pytest.raises(ParameterError, match="valve.rated_voltage"):
        Valve.from_rated(0.04, 2.54e-4, rated_voltage=-1.0)
    with pytest.raises(ParameterError, match="valve.ka"):
        Valve.from_rated(0.04, 2.54e-4, ka=1.0)
    with pytest.raises(ParameterError, match="did you mean 'tau'"):
        Valve.from_rated(0.04, 2.54e-4, tua=1.0)


def test_ports_edge_laps_and_symmetry():
    p = Ports(underlap=3e-6)
    assert p.edge_laps == (3e-6,) * 4 and p.symmetric
    q = Ports(underlap=3e-6, laps=(1e-6, 2e-6, 3e-6, 4e-6))
    assert q.edge_laps == (1e-6, 2e-6, 3e-6, 4e-6) and not q.symmetric
    assert Ports(laps=(2e-6,) * 4).symmetric


def test_gamma_and_volumes():
    d = Drive()
    assert d.gamma == pytest.approx(11.43 / 5.80)
    assert d.cylinder.gamma == d.gamma
    c = Cylinder(a1=2e-3, a2=1e-3, stroke=0.5, v01=1e-4, v02=2e-4)
    v1, v2 = c.volumes(0.0)
    assert (v1, v2) == pytest.approx((1e-4, 2e-4 + 1e-3 * 0.5))
    v1, v2 = c.volumes(0.5)
    assert (v1, v2) == pytest.approx((1e-4 + 1e-3, 2e-4))
    x = np.linspace(0, 0.5, 5)
    v1, v2 = c.volumes(x)
    np.testing.assert_allclose(v1, 1e-4 + 2e-3 * x)
    np.testing.assert_allclose(v2, 2e-4 + 1e-3 * (0.5 - x))


def test_load_force_signal_accepted_duck_typed():
    sig = FakeSignal()
    load = Load(force=sig)
    assert load.force is sig and load.force_is_signal
    assert not Load().force_is_signal
    assert Load(static=None).static_force == 150.0
    assert Load(static=200.0).static_force == 200.0
    d = Drive(load=load)
    assert d.to_dict()["load"]["force"] == "FakeSignal()"
    json.dumps(d.to_dict())
    with pytest.raises(ParameterError, match="load.force"):
        Drive.from_dict(d.to_dict())


# ---------------------------------------------------------------------------------- replace
def test_component_replace():
    c = Cylinder()
    c2 = c.replace(a1=2e-3, stroke=0.3)
    assert (c2.a1, c2.stroke, c2.a2) == (2e-3, 0.3, c.a2)
    assert c.a1 == 11.43e-4  # original untouched
    with pytest.raises(ParameterError) as info:
        c.replace(a3=1.0)
    assert info.value.field == "cylinder.a3"
    assert "did you mean 'a1'" in str(info.value) or "did you mean 'a2'" in str(info.value)
    assert "a1, a2, stroke" in str(info.value)
    with pytest.raises(ParameterError, match="cylinder.a1"):
        c.replace(a1=-1.0)


def test_drive_replace_component_and_dotted():
    d = Drive()
    d1 = d.replace(supply=Supply(ps=1e7))
    assert d1.supply.ps == 1e7 and d1.cylinder is d.cylinder
    d2 = d.replace(**{"supply.ps": 1e7, "cylinder.a1": 2e-3})
    assert d2.supply.ps == 1e7 and d2.cylinder.a1 == 2e-3
    assert d2.gamma == pytest.approx(2e-3 / 5.8e-4)
    d3 = d.replace(load={"mass": 50.0})
    assert d3.load.mass == 50.0
    # a whole component, then dotted paths on top of it
    d4 = d.replace(supply=Supply(ps=1e7, pt=1e5), **{"supply.pt": 2e5})
    assert (d4.supply.ps, d4.supply.pt) == (1e7, 2e5)
    # cross checks run on the final result: both sides of the tank/cavitation rule at once
    d5 = d.replace(**{"fluid.p_cav": -0.5e5, "supply.pt": -0.4e5})
    assert d5.supply.pt == -0.4e5
    assert d == Drive()  # untouched


def test_drive_replace_errors():
    d = Drive()
    with pytest.raises(ParameterError) as info:
        d.replace(**{"supply.pss": 1e7})
    assert info.value.field == "supply.pss"
    assert "did you mean 'ps'" in str(info.value)
    with pytest.raises(ParameterError) as info:
        d.replace(**{"suply.ps": 1e7})
    assert "did you mean 'supply'" in str(info.value)
    assert "valve, ports, fluid, cylinder, load, supply" in str(info.value)
    with pytest.raises(ParameterError, match="cylinder"):
        d.replace(cylinder=Supply())
    with pytest.raises(ParameterError, match="supply.ps"):
        d.replace(**{"supply.ps": -1.0})
    with pytest.raises(ParameterError):
        d.replace(**{"supply.": 1.0})


# ------------------------------------------------------------------------------------ dicts
def test_to_dict_is_plain_json_and_round_trips():
    d = Drive(
        ports=Ports(laps=(1e-6, 2e-6, -1e-6, 0.0), radial_clearance=2.5e-6),
        load=Load(static=300.0, force=-500.0),
        valve=Valve(order=2, wn=900.0),
    )
    data = d.to_dict()
    assert set(data) == set(COMPONENTS)
    text = json.dumps(data, allow_nan=False)
    back = Drive.from_dict(json.loads(text))
    assert back == d
    assert back.ports.laps == (1e-6, 2e-6, -1e-6, 0.0)
    for comp, sub in data.items():
        assert list(sub) == [f.name for f in dataclasses.fields(COMPONENTS[comp])]


def test_from_dict_defaults_and_unknown_keys():
    assert Drive.from_dict({}) == Drive()
    assert Drive.from_dict({"supply": {"ps": 1e7}}).supply == Supply(ps=1e7)
    with pytest.raises(ParameterError) as info:
        Drive.from_dict({"cylindre": {}})
    assert "did you mean 'cylinder'" in str(info.value)
    with pytest.raises(ParameterError) as info:
        Drive.from_dict({"cylinder": {"aa1": 1.0}})
    assert info.value.field == "cylinder.aa1"
    assert "did you mean 'a1'" in str(info.value)
    with pytest.raises(ParameterError):
        Drive.from_dict({"cylinder": 3.0})
    with pytest.raises(ParameterError):
        Drive.from_dict([1, 2])
    assert Cylinder.from_dict({"a1": 1e-3}) == Cylinder(a1=1e-3)


# ------------------------------------------------------------------------------- hypothesis
def _pos(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _drive(valve, ports, fluid, cyl, load, ps, pt, gamma, vfrac, a1):
    # within the cross-field bounds: gamma = a1/a2 in [1, 50], dead volumes above the end
    # stop's squeeze ps·a1·a2/k, the constant force within 10·ps·a1 (params.Drive)
    a2 = a1 / gamma
    squeeze = (pt + ps) * a1 * a2 / cyl.endstop_stiffness
    cyl = cyl.replace(a1=a1, a2=a2, v01=cyl.v01 + (1 + vfrac) * squeeze,
                      v02=cyl.v02 + (1 + vfrac) * squeeze)
    load = load.replace(force=max(-10 * (pt + ps) * a1, min(load.force, 10 * (pt + ps) * a1)))
    return Drive(valve=valve, ports=ports, fluid=fluid, cylinder=cyl, load=load,
                 supply=Supply(ps=pt + ps, pt=pt))


valid_drives = st.builds(
    _drive,
    st.builds(Valve, ka=_pos(1e-6, 1.0), ks=_pos(1e-6, 1.0), tau=_pos(1e-5, 1.0),
              stroke=_pos(1e-6, 1e-2), order=st.sampled_from([1, 2]), wn=_pos(1.0, 1e5),
              zeta=_pos(1e-3, 10.0)),
    st.builds(Ports, w=_pos(1e-5, 1.0), underlap=_pos(-1e-4, 1e-4),
              laps=st.none() | st.tuples(*[_pos(-1e-4, 1e-4)] * 4),
              radial_clearance=_pos(0.0, 1e-5)),
    st.builds(Fluid, rho=_pos(100.0, 2000.0), nu=_pos(1e-7, 1e-3), cd=_pos(1e-3, 1.0),
              bulk=_pos(1e7, 1e10), air_fraction=_pos(0.0, 0.5), p_cav=_pos(-1e5, -1e3),
              p_transition=_pos(1.0, 1e6)),
    st.builds(Cylinder, a1=st.just(1.0), a2=st.just(1.0), stroke=_pos(1e-3, 10.0),
              v01=_pos(0.0, 1e-2), v02=_pos(0.0, 1e-2), leakage=_pos(0.0, 1e-9),
              endstop_stiffness=_pos(1e3, 1e10), endstop_damping=_pos(0.0, 1e7)),
    st.builds(Load, mass=_pos(1e-3, 1e5), viscous=_pos(0.0, 1e6), coulomb=_pos(0.0, 1e4),
              static=st.none(), v_stribeck=_pos(1e-6, 1.0), v_smooth=_pos(1e-7, 1.0),
              force=_pos(-1e6, 1e6)),
    _pos(1.0, 1e8),
    _pos(0.0, 1e6),
    _pos(1.0, 50.0),
    _pos(0.01, 10.0),
    _pos(1e-6, 1.0),
)


@settings(max_examples=150, deadline=None)
@given(valid_drives)
def test_random_valid_parameter_sets_construct_and_round_trip(d):
    assert Drive.from_dict(json.loads(json.dumps(d.to_dict()))) == d
    assert d.gamma > 0
    assert d.replace(**{"load.mass": d.load.mass * 2}).load.mass == d.load.mass * 2


# every rule as (path, strategy of invalid values)
_bad_number = st.sampled_from([NAN, INF, -INF, True, "x"])
INVALID_STRATEGIES = {
    "valve.ka": _pos(-1e3, 0.0) | _bad_number,
    "valve.tau": _pos(-1.0, 0.0) | _bad_number,
    "valve.order": st.integers().filter(lambda n: n not in (1, 2)) | _bad_number,
    "valve.zeta": _pos(-10.0, 0.0) | _bad_number,
    "ports.w": _pos(-1.0, 0.0) | _bad_number,
    "ports.radial_clearance": _pos(-1.0, -1e-300) | _bad_number,
    "fluid.cd": _pos(-1.0, 0.0) | _pos(1.0 + 1e-12, 1e3) | _bad_number,
    "fluid.bulk": _pos(-1e10, 0.0) | _bad_number,
    "fluid.air_fraction": _pos(-1.0, -1e-300) | _pos(1.0, 10.0) | _bad_number,
    "cylinder.a1": _pos(-1.0, 0.0) | _bad_number,
    "cylinder.v02": _pos(-1.0, -1e-300) | _bad_number,
    "load.mass": _pos(-1e3, 0.0) | _bad_number,
    "load.coulomb": _pos(-1e3, -1e-300) | _bad_number,
    "load.v_smooth": _pos(-1.0, 0.0) | _bad_number,
    "supply.ps": _pos(-1e8, 0.0) | _bad_number,
}


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(INVALID_STRATEGIES)).flatmap(
    lambda p: st.tuples(st.just(p), INVALID_STRATEGIES[p])))
def test_random_invalid_values_raise_with_field_path(case):
    path, bad = case
    with pytest.raises(ParameterError) as info:
        Drive().replace(**{path: bad})
    assert path in str(info.value)
    assert info.value.field == path


# ------------------------------------------------- physically impossible or meaningless values
@pytest.mark.parametrize("changes, field, text", [
    # k = 0 let a 10 V step drive the piston to x = 1.038 m on a 0.25 m stroke
    ({"cylinder.endstop_stiffness": 0.0}, "cylinder.endstop_stiffness", "leave the stroke"),
    # no dead volume: the end stop's penetration empties the chamber (x = -40.6 um)
    ({"cylinder.v01": 0.0}, "cylinder.v01", "supply.ps*a1*a2/endstop_stiffness"),
    ({"cylinder.v02": 0.0}, "cylinder.v02", "supply.ps*a1*a2/endstop_stiffness"),
    ({"cylinder.a2": 12e-4}, "cylinder.a2", "must be <= cylinder.a1"),  # A2 > A1
    ({"cylinder.a2": 2e-5}, "cylinder.a2", "gamma = A1/A2 <= 50"),
    ({"cylinder.a1": 1e308, "cylinder.a2": 1e-308}, "cylinder.a1", "<= 10"),
    ({"fluid.bulk": 1e-300}, "fluid.bulk", ">= 1e+07"),
    ({"supply.ps": 1e300}, "supply.ps", "<= 1e+09"),
    ({"load.force": 1e300}, "load.force", "stall force"),
    ({"load.force": -1e6}, "load.force", "stall force"),
])
def test_meaningless_values_are_refused(changes, field, text):
    with pytest.raises(ParameterError) as info:
        Drive().replace(**changes)
    assert info.value.field == field
    assert text in str(info.value)


def test_symmetric_limit_and_bound_edges_accepted():
    d = Drive().replace(**{"cylinder.a2": 11.43e-4})  # gamma = 1: a rod of vanishing area
    assert d.gamma == 1.0
    assert Drive().replace(**{"cylinder.a2": 11.43e-4 / 50}).gamma == pytest.approx(50.0)
    f = 10 * 70e5 * 11.43e-4
    assert Drive().replace(**{"load.force": -f}).load.force == -f


def test_controller_as_a_force_is_refused():
    from hydrodrive import commands

    with pytest.raises(ParameterError) as info:
        Load(force=commands.position_control(0.1, kp=10.0))
    assert info.value.field == "load.force" and "Controller" in str(info.value)
    assert Load(force=commands.step(100.0)).force_is_signal


def test_reynolds_coefficient_uses_nu_only_without_a_fixed_transition():
    d = Drive()
    assert d.orifice_reynolds_k == 0.0
    d2 = d.replace(**{"fluid.p_transition": None})
    fl = d2.fluid
    assert d2.orifice_reynolds_k == pytest.approx(
        0.5 * fl.rho * (fl.re_critical * fl.nu * d2.ports.w / (2 * fl.cd)) ** 2, rel=1e-15)
    assert d2.replace(**{"fluid.nu": 2 * fl.nu}).orifice_reynolds_k == pytest.approx(
        4 * d2.orifice_reynolds_k, rel=1e-15)


def test_architecture_doc_parameter_table_is_generated_from_the_metadata():
    from pathlib import Path

    from hydrodrive.params import markdown_table

    doc = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text(encoding="utf-8")
    start = doc.index("<!-- params-table:start -->\n") + len("<!-- params-table:start -->\n")
    end = doc.index("<!-- params-table:end -->")
    assert doc[start:end] == markdown_table()


def test_valve_stages_round_trip_through_json():
    d = Drive().replace(**{"valve.stages": ("lag", "second-order")})
    back = Drive.from_dict(json.loads(json.dumps(d.to_dict())))
    assert back == d and back.valve.chain == ("lag", "second-order")
