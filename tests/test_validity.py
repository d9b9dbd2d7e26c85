"""A finished run says when it left its model's validity (hydrodrive.validity).

Pressures outside [p_cav, Ps] and the piston outside [0, stroke], in either model, give a
ModelValidityWarning kept in Result.meta["warnings"] and summary(); end-stop contacts are
listed (when, which end, peak force). docs/models.md, "Validity limits".
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive import commands as c
from hydrodrive import validity
from hydrodrive.cli import main
from hydrodrive.physics.load import ENDSTOP_FADE, endstop

DRIVE = hd.presets.moog76_102()
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(drive, command, t_end, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", hd.ModelValidityWarning)
        r = hd.simulate(drive, command, t_end, **kw)
    notes = [str(w.message) for w in caught if issubclass(w.category, hd.ModelValidityWarning)]
    assert notes == r.meta["warnings"] == r.summary()["warnings"]
    return r, notes


def _jump_ratio(gamma: float) -> float:
    """P1/Ps of eq 21 with X = γ² at the PLE that holds the piston on the rod-end stop
    (P1 = Ps, P2 = 0 with X = 1: ½(1+γ)·PLE = γ·Ps, eqs 21-22)."""
    return gamma**2 * (1 + gamma) / (1 + gamma**3)


# ----------------------------------------------------------- pressure above supply (item 1)
def test_generalised_p1_above_supply_when_the_spool_reverses_on_the_end_stop():
    # issue reproducer: square.toml at 210 bar; the piston sits on the rod-end stop from
    # 0.77 s, PLE = 2γ/(1+γ)·Ps; the spool reverses at 1 s and eq 21 with X = γ² gives
    # P1 = γ²(1+γ)/(1+γ³)·Ps = 1.3332·Ps = 279.97 bar (279.6 in 1-ms samples)
    drive = DRIVE.replace(**{"supply.ps": 210e5})
    r, notes = _run(drive, c.square(5.0, 0.5), 2.0, output_dt=1e-3)
    assert r.p1.max() == pytest.approx(_jump_ratio(drive.gamma) * 210e5, rel=2e-3)
    assert r.p1.max() / 1e5 == pytest.approx(279.6, abs=0.05)
    above = [n for n in notes if "above the supply" in n]
    assert len(above) == 1
    assert above[0].startswith("generalised model: P1 = 279.6 bar (gauge) at t = 1.004 s")
    assert "supply.ps = 210 bar" in above[0] and "model='fundamental'" in above[0]
    # the fundamental model holds P1 at Ps on the stop and after the reversal: no
    # pressure warning, only the contact
    f, fnotes = _run(drive, c.square(5.0, 0.5), 2.0, model="fundamental", output_dt=1e-3)
    assert f.p1.max() <= 210e5 + validity.supply_margin(210e5)
    assert f.p1.max() == pytest.approx(210e5, rel=1e-6)
    assert len(fnotes) == 1 and fnotes[0].startswith("end stop hit: 1 contact with the rod end")


def test_sawtooth_60s_reaches_93_bar_and_says_so():
    # 70 bar, the 60-s sawtooth: P1 = 1.333·70 = 93 bar after every stop contact
    r, notes = _run(DRIVE, c.sawtooth(7.67, 0.5), 60.0, output_dt=1e-3)
    assert r.p1.max() / 1e5 == pytest.approx(93.0, abs=0.1)
    assert any(n.startswith("generalised model: P1 = ") and "above the supply" in n
               for n in notes)


def test_fundamental_pressure_outside_p_cav_ps_is_reported():
    # the fundamental model's states can be stepped past the cavitation floor (a loose
    # tolerance) or pushed above supply (a pressure peak); both are said
    t = np.linspace(0.0, 1.0, 5)
    ps, p_cav = DRIVE.supply.ps, DRIVE.fluid.p_cav
    cols = {"x": np.full(5, 0.1), "v": np.zeros(5),
            "p1": np.array([10e5, 10e5, p_cav - 2e3, 10e5, 10e5]),
            "p2": np.array([10e5, 10e5, 10e5, ps + 8e3, ps + 12e3])}
    notes, found = validity.check("fundamental", t, cols, DRIVE)
    assert found == [] and len(notes) == 2
    assert notes[0].startswith("fundamental model: P1 = -0.97 bar") and "t = 0.5 s" in notes[0]
    assert "cavitation" in notes[0] and "rtol" in notes[0]
    assert notes[1].startswith("fundamental model: P2 = 70.08 bar (gauge) at t = 0.75 s")
    assert "highest 70.12 bar at t = 1 s" in notes[1] and "0.1 % above" in notes[1]
    # within the margins (rounding of a chamber filled to Ps or emptied to p_cav): silent
    cols["p1"] = np.full(5, p_cav - 0.5 * validity.CAV_MARGIN)
    cols["p2"] = np.full(5, ps + 0.5 * validity.supply_margin(ps))
    assert validity.check("fundamental", t, cols, DRIVE) == ([], [])


def test_initial_state_that_cannot_hold_the_load_is_named():
    # pulling 1500 N at rest needs P2 >= 1500 N / A2 = 25.9 bar: above a 20-bar supply
    drive = DRIVE.replace(**{"load.force": -1500.0, "supply.ps": 20e5})
    _, notes = _run(drive, 0.0, 0.01, model="fundamental", output_dt=1e-3)
    assert notes[0].startswith("fundamental model: P2 = 25.86 bar (gauge) at t = 0 s")
    assert "initial state" in notes[0]


# --------------------------------------------------------------- piston outside the stroke
@pytest.mark.parametrize("model", ["generalised", "fundamental"])
def test_a_soft_end_stop_lets_the_piston_leave_the_stroke_and_it_is_said(model):
    # issue reproducer (with a stop of 1 kN/m instead of none): a 10 V step drives the piston
    # far past the 250 mm stroke, the rod-side volume V02 + A2·(L − x) goes negative at
    # x = L + V02/A2 = 336 mm
    drive = DRIVE.replace(**{"cylinder.endstop_stiffness": 1e3})
    r, notes = _run(drive, c.step(10.0), 2.0, model=model, output_dt=1e-3)
    assert r.x.max() > 0.25 + drive.cylinder.v02 / drive.cylinder.a2
    assert any(n.startswith("end stop hit: 1 contact with the rod end") for n in notes)
    vol = [n for n in notes if "chamber volume would be negative" in n]
    assert len(vol) == 1 and "rod-side V2" in vol[0] and "endstop_stiffness" in vol[0]
    (contact,) = r.meta["contacts"]
    assert contact["end"] == "rod" and contact["max_penetration"] == pytest.approx(
        r.x.max() - 0.25)


# ------------------------------------------------------------------- contacts (item 2)
def test_contacts_of_a_sampled_trajectory():
    k, cst, L = (DRIVE.cylinder.endstop_stiffness, DRIVE.cylinder.endstop_damping,
                 DRIVE.cylinder.stroke)
    t = np.arange(10) * 0.1
    # -5e-10 m at 0.3 s: rounding on the stop, below CONTACT_MIN = 1 nm, not a contact
    x = np.array([0.1, -1e-4, -3e-4, -5e-10, 0.1, L, L + 5e-5, L + 2e-4, 0.2, L + 1e-6])
    v = np.array([0, -0.1, 0.0, 0, 0, 0, 0.2, 0.0, 0, 0.0])
    found = validity.contacts(t, x, v, DRIVE)
    assert [(f.end, f.t_start, f.t_end) for f in found] == [
        ("cap", 0.1, 0.2), ("rod", pytest.approx(0.6), pytest.approx(0.7)),
        ("rod", pytest.approx(0.9), pytest.approx(0.9))]
    # cap: k·3e-4 at rest beats k·1e-4 + c·0.1·(1e-4/fade) ; rod: k·2e-4 at rest beats
    # k·5e-5 + c·0.2·(5e-5/fade) (physics/load.py)
    cap1 = k * 1e-4 + cst * 0.1 * min(1e-4 / ENDSTOP_FADE, 1.0)
    assert found[0].peak_force == pytest.approx(max(cap1, k * 3e-4))
    rod1 = k * 5e-5 + cst * 0.2 * min(5e-5 / ENDSTOP_FADE, 1.0)
    assert found[1].peak_force == pytest.approx(max(rod1, k * 2e-4))
    assert found[0].max_penetration == pytest.approx(3e-4)
    assert found[2].max_penetration == pytest.approx(1e-6)
    notes, _ = validity.check("generalised", t, {"x": x, "v": v, "p1": np.zeros(10),
                                                 "p2": np.zeros(10)}, DRIVE)
    assert notes == [
        "end stop hit: 2 contacts with the rod end (x > stroke = 250 mm), first at t = 0.6 s"
        " and 1 contact with the cap end (x < 0), first at t = 0.1 s; peak end-stop force "
        f"{max(cap1, k * 3e-4, rod1, k * 2e-4):.4g} N at the cap end, deepest penetration "
        "0.3 mm. The stops are penalty springs (cylinder.endstop_stiffness, endstop_damping):"
        " forces and pressures while in contact depend on that assumed stiffness; every "
        "contact is listed in Result.meta['contacts'] and summary.json 'contacts'"]


def test_sawtooth_60s_drifts_onto_the_stop_and_hits_it_every_cycle():
    # the 60-s sawtooth drifts onto the rod-end stop at about 12 s and hits it in every
    # 2-s period after (with a rebound each time), pressed by Ps·A1 = 8.0 kN
    r, _ = _run(DRIVE, c.sawtooth(7.67, 0.5), 60.0, output_dt=1e-3)
    contacts = r.meta["contacts"]
    assert r.summary()["contacts"] == contacts
    assert r.summary()["n_contacts"] == r.meta["n_contacts"] == len(contacts)
    assert {ct["end"] for ct in contacts} == {"rod"}
    assert 11.5 < contacts[0]["t_start"] < 12.5
    assert r.x[r.t < contacts[0]["t_start"]].max() <= DRIVE.cylinder.stroke
    periods = {int(ct["t_start"] // 2.0) for ct in contacts}
    assert periods == set(range(int(contacts[0]["t_start"] // 2.0), 30))
    peak = max(ct["peak_force"] for ct in contacts)
    assert peak == pytest.approx(DRIVE.supply.ps * DRIVE.cylinder.a1, rel=1e-3)


def test_a_run_inside_its_validity_is_silent():
    r, notes = _run(DRIVE, c.square(5.0, 0.5), 2.0, output_dt=1e-3)
    assert notes == [] and r.meta["contacts"] == [] and r.summary()["contacts"] == []


def test_cli_run_prints_and_saves_the_warnings_and_contacts(tmp_path, capsys):
    # the command: summary.json had max_p1 = 2.796e7 and "warnings": []; the issue's
    # square.toml ran at 0.5 Hz (the example is now the report's 1 Hz case, whose half period
    # is too short to reach the stop at 210 bar), so the frequency is set back here
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as info:
        main(["run", str(EXAMPLES / "square.toml"), "-o", str(out), "-q",
              "--set", 'supply.ps="210 bar"', "--set", 'command.frequency="0.5 Hz"'])
    assert info.value.code in (0, None)
    err = capsys.readouterr().err.splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["peaks"]["max_p1"] == pytest.approx(2.796e7, rel=1e-3)
    assert [f"warning: {w}" for w in summary["warnings"]] == err
    assert len(err) == 2 and "highest 279.6 bar" in err[0] and "above the supply" in err[0]
    # on the report's 0.5-ms grid the rebound after the reversal is a second, short contact
    assert err[1].startswith("warning: end stop hit: 2 contacts with the rod end")
    contact = max(summary["contacts"], key=lambda c: c["peak_force"])
    assert contact["end"] == "rod" and contact["t_start"] == pytest.approx(0.77, abs=5e-3)
    assert contact["peak_force"] == pytest.approx(210e5 * DRIVE.cylinder.a1, rel=1e-3)
    assert summary["units"]["peak_force"] == "N"


def test_stop_force_is_the_end_stop_kernel_vectorised():
    rng = np.random.default_rng(7)
    L = DRIVE.cylinder.stroke
    x = np.concatenate([rng.uniform(-3e-4, 3e-4, 500), L + rng.uniform(-3e-4, 3e-4, 500)])
    v = rng.uniform(-0.5, 0.5, x.size)
    cyl = DRIVE.cylinder
    ref = [abs(endstop(xi, vi, L, cyl.endstop_stiffness, cyl.endstop_damping))
           for xi, vi in zip(x, v, strict=True)]
    np.testing.assert_allclose(validity.stop_force(x, v, DRIVE), ref, rtol=1e-14, atol=0)
