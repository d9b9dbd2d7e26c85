"""End-to-end tests of ``hydrodrive reproduce``: files, a self-contained HTML, captions, and
the report's numbers against the API's.

The report is built once per module by running the CLI in a subprocess (``--repeats 1``);
the bad-input tests run in-process and stop before anything is computed.
"""

from __future__ import annotations

import base64
import json
import os
import re
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from _cli import cli
from hydrodrive import paper as cases
from hydrodrive import xfactor
from hydrodrive.reproduce import compute as C
from hydrodrive.reproduce.report import FIGURES, REPORT_ID, build_report
from hydrodrive.simulation import simulate

PNG = b"\x89PNG\r\n\x1a\n"
FILES = {"report.html", "report.md", "report.json", *(f for _, f, _ in FIGURES)}
ON_DISK = FILES | {".hydrodrive-output"}  # the marker of hydrodrive's own output folders
PAPER_FIGS = {"Fig 10", "Fig 11", "Fig 14", "Fig 15", "Fig 16", "Fig 17", "Fig 18"}
LINEAR_FIGS = ("linear_omega_h", "linear_bode_null", "linear_bode_90mms")
# beyond the paper: captions say "Extends the paper's ..."
EXTRA_FIGS = {"load", *LINEAR_FIGS}


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hydrodrive", "reproduce", *args],
                          capture_output=True, text=True, timeout=600)



@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    """One end-to-end run of the CLI; returns paths, output and the parsed report.json."""
    base = tmp_path_factory.mktemp("reproduce")
    out = base / "paper-report"
    proc = run_cli("-o", str(out), "--repeats", "1")
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    return {"base": base, "out": out, "proc": proc, "data": data}


# ------------------------------------------------------------------------ the files
@pytest.mark.slow
def test_files_and_no_leftovers(report) -> None:
    out = report["out"]
    assert set(os.listdir(out)) == ON_DISK
    assert [p for p in os.listdir(report["base"]) if p.startswith(".")] == []
    for _, fname, _ in FIGURES:
        assert (out / fname).read_bytes()[:8] == PNG
    assert report["data"]["report"] == REPORT_ID
    assert report["data"]["files"] and set(report["data"]["files"]) == FILES


@pytest.mark.slow
def test_progress_and_summary_printed(report) -> None:
    proc = report["proc"]
    assert "100%" in proc.stderr and "report written" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert str(report["out"] / "report.html") in proc.stdout


class _Links(HTMLParser):
    """Collects every URL-valued attribute, the figures, and the tags used."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[tuple[str, str, str]] = []
        self.tags: set[str] = set()
        self.figures: list[dict] = []
        self._in_caption = False

    def handle_starttag(self, tag, attrs) -> None:
        self.tags.add(tag)
        for name, value in attrs:
            if name in ("src", "href", "srcset", "data", "action", "poster", "background"):
                self.urls.append((tag, name, value or ""))
        if tag == "figure":
            self.figures.append({"id": dict(attrs).get("id"), "img": [], "caption": ""})
        elif tag == "img" and self.figures:
            self.figures[-1]["img"].append(dict(attrs).get("src", ""))
        elif tag == "figcaption":
            self._in_caption = True

    def handle_endtag(self, tag) -> None:
        if tag == "figcaption":
            self._in_caption = False

    def handle_data(self, data) -> None:
        if self._in_caption and self.figures:
            self.figures[-1]["caption"] += data


@pytest.fixture(scope="module")
def html_doc(report) -> tuple[str, _Links]:
    text = (report["out"] / "report.html").read_text(encoding="utf-8")
    parser = _Links()
    parser.feed(text)
    return text, parser


@pytest.mark.slow
def test_html_is_self_contained(html_doc) -> None:
    text, p = html_doc
    assert p.urls, "no images found"
    for tag, name, value in p.urls:
        assert value.startswith("data:"), (tag, name, value[:60])
    assert not ({"script", "link", "iframe", "object", "embed"} & p.tags)
    assert "url(" not in text and "@import" not in text


@pytest.mark.slow
def test_every_figure_embedded_and_captioned(html_doc, report) -> None:
    _, p = html_doc
    assert [f["id"] for f in p.figures] == [k for k, _, _ in FIGURES]
    named = set()
    for fig, (key, fname, paper) in zip(p.figures, FIGURES, strict=True):
        assert len(fig["img"]) == 1
        src = fig["img"][0]
        assert src.startswith("data:image/png;base64,")
        png = base64.b64decode(src.split(",", 1)[1])
        assert png == (report["out"] / fname).read_bytes()
        assert "Differs from the paper" in fig["caption"] or key in EXTRA_FIGS
        if key in EXTRA_FIGS:
            assert fig["caption"].startswith(f"{paper} —")
            assert "Extends the paper's" in fig["caption"]
            continue
        m = re.search(r"Reproduces the paper's (Figs? \d+)", fig["caption"])
        assert m, fig["caption"][:200]
        assert m.group(1) == paper
        named.add(m.group(1))
        assert "Differs from the paper" in fig["caption"]
        caption = report["data"]["figures"][key]["caption"].replace("`", "")
        assert " ".join(caption.split()) in " ".join(fig["caption"].split())
    assert named == PAPER_FIGS


@pytest.mark.slow
def test_markdown_references_the_pngs(report) -> None:
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert refs == [f for _, f, _ in FIGURES]
    for ref in refs:
        assert (report["out"] / ref).is_file()
    for key, _, paper in FIGURES:
        assert report["data"]["figures"][key]["caption"] in md
        if key not in EXTRA_FIGS:
            assert f"Reproduces the paper's {paper}" in md
    for heading in ("Table 1", "Table 2", "Table 3"):
        assert f"## {heading}" in md


@pytest.mark.slow
def test_header(report, html_doc) -> None:
    data = report["data"]
    text, _ = html_doc
    from hydrodrive import __version__

    assert data["hydrodrive_version"] == __version__
    assert data["machine"]["cpu_count"] >= 1
    assert data["elapsed_s"]["total_compute"] > 0
    assert data["preset"]["counts"]["paper"] >= 1 and data["preset"]["counts"]["assumed"] >= 1
    for needle in (__version__, data["created"], "hydrodrive presets moog76-102",
                   data["machine"]["platform"]):
        assert needle in text


# -------------------------------------------------------------- numbers == the API's
@pytest.mark.slow
def test_table1_is_the_api(report, html_doc) -> None:
    rows = report["data"]["table1"]["rows"]
    assert rows == xfactor.table1()
    text, _ = html_doc
    for r in rows:  # the HTML shows the same numbers
        assert format(r["X_exact"], ".10f") in text
        assert format(r["X_paper"], ".10g") in text


@pytest.mark.slow
def test_table2_is_the_api(report, html_doc) -> None:
    rows = report["data"]["table2"]["rows"]
    assert rows == xfactor.table2()
    text, _ = html_doc
    for r in rows:
        assert f"{100 * r['exact_share_x4']:.2f} %" in text
        assert f"{100 * r['paper_share_x4']:.2f} %" in text


@pytest.mark.slow
def test_fig14_steady_velocity_is_a_fresh_simulation(report) -> None:
    n = report["data"]["figures"]["fig14"]["numbers"]
    case = cases.velocity_90(volts=n["volts"])
    lo, hi = n["steady_window_s"]
    for model in ("generalised", "fundamental"):
        res = simulate(case.drive, case.command, case.t_end, model=model,
                       output_dt=n["output_dt_s"])
        sel = (res.t >= lo) & (res.t <= hi)
        v = float(np.mean(res.v[sel]))
        assert v == pytest.approx(n[model]["steady_velocity_m_s"], rel=1e-12, abs=0.0)
        assert abs(v - 0.090) < 2e-5  # tuned to 90 mm/s within 0.02 mm/s
    assert report["data"]["figures"]["fig14"]["why"] == case.why
    assert f"{n['volts']:.4f} V" in report["data"]["figures"]["fig14"]["caption"]


@pytest.mark.slow
def test_fig18_numerical_and_exact_coincide_as_recomputed(report) -> None:
    n = report["data"]["figures"]["fig18"]["numbers"]
    case = cases.underlap_sine()
    ex, num = (simulate(case.drive, case.command, case.t_end, x_factor=m,
                        output_dt=n["output_dt_s"]) for m in ("exact", "numerical"))
    d1 = float(np.max(np.abs(num.p1 - ex.p1))) / 1e5
    assert d1 == pytest.approx(n["differences"]["numerical"]["max_p1_bar"], rel=1e-9,
                               abs=1e-15)
    assert d1 < 1e-6  # bar: the two X methods coincide
    assert float(np.mean(np.abs(ex.xs) < case.drive.ports.underlap)) == 1.0


@pytest.mark.slow
def test_fig10_quasi_static_jump_is_gamma_squared(report) -> None:
    # eqs 21-22 at PLE = 0: P1 = X·Ps/(1+γ³), P2 = γ·P1, with X = γ² at xs = −u and X = 1
    # at +u (eqs 17, 19): P1 jumps by γ² across the underlap
    n = report["data"]["figures"]["fig10"]["numbers"]
    d = cases.null_crossing().drive
    g, ps = d.gamma, d.supply.ps / 1e5
    assert d.supply.pt == 0.0
    assert n["quasi_static_p1_bar_at_minus_u"] == pytest.approx(g * g * ps / (1 + g**3),
                                                               rel=1e-9)
    assert n["quasi_static_p1_bar_at_plus_u"] == pytest.approx(ps / (1 + g**3), rel=1e-9)
    assert n["quasi_static_p2_bar_at_minus_u"] == pytest.approx(g**3 * ps / (1 + g**3),
                                                               rel=1e-9)
    assert n["quasi_static_p2_bar_at_plus_u"] == pytest.approx(g * ps / (1 + g**3), rel=1e-9)


@pytest.mark.slow
def test_table3_rows(report, html_doc) -> None:
    t3 = report["data"]["table3"]
    rows = t3["rows"]
    assert {r["case"] for r in rows} == {"square", "sawtooth", "underlap-sine"}
    # every X method of the paper side by side: numerical, quartic + eq 48, exact
    assert {r["variant"] for r in rows} == {
        "generalised-numerical", "generalised-quartic", "generalised-quartic-polished",
        "generalised-exact", "fundamental"}
    text, _ = html_doc
    for r in rows:
        assert 0 < r["wall_s"] <= r["wall_median_s"] <= r["wall_worst_s"]
        assert format(r["wall_s"] * 1e3, ".3f") in text
    best = {(r["case"], r["variant"]): r["wall_s"] for r in rows}
    # the paper's Table 3, in seconds: numerical X, analytical X
    paper = {"square": (5.49, 1.07), "sawtooth": (8.26, 1.23),
             "underlap-sine": (1647.17, 8.50)}
    for s in t3["summary"]:
        # the summary is the rows' best times, not another measurement
        for col, variant in (("numerical_s", "numerical"), ("quartic_s", "quartic"),
                             ("exact_s", "exact")):
            assert s[col] == best[(s["case"], f"generalised-{variant}")]
        assert s["fundamental_s"] == best[(s["case"], "fundamental")]
        assert (s["paper_numerical_s"], s["paper_analytical_s"]) == paper[s["case"]]
        assert f"{s['paper_numerical_s']:.2f}" in text
        assert "speedup_vs_paper_exact" not in s
    # the cross-machine column is gone, and the report says why
    assert "paper's analytical / now exact" not in text
    assert "not divided into a speed-up" in text
    assert report["data"]["machine"]["platform"] in text


@pytest.mark.slow
def test_reconstructions_are_listed(report, html_doc) -> None:
    text, _ = html_doc
    by = {c["name"]: c for c in report["data"]["cases"]}
    assert set(by) == {"square", "sawtooth", "underlap-sine", "velocity-90", "null-crossing"}
    assert "2.31 %" in by["sawtooth"]["from_paper"]
    assert "frequency 1 Hz" in by["sawtooth"]["reconstructed"]
    assert "tolerances" in " ".join(report["data"]["not_given"])
    assert "reconstructed here" in text


@pytest.mark.slow
def test_paper_method_is_simulated_beside_the_exact(report) -> None:
    # the paper's quartic + eq 48 on the underlap sine: final position 0.69 µm and P2 up to
    # 0.36 bar from the exact X, almost all of it the root choice of the eq 48 band
    d = report["data"]["figures"]["fig18"]["numbers"]["differences"]
    assert round(d["quartic"]["final_x_um"], 2) == 0.69
    assert round(d["quartic"]["max_p2_bar"], 2) == 0.36
    assert round(d["root_choice"]["max_p2_bar"], 2) == 0.36
    assert d["numerical"]["max_p2_bar"] < 1e-6
    cap = report["data"]["figures"]["fig18"]["caption"]
    assert "root choice" in cap and "rounding" in cap


@pytest.mark.slow
def test_fig11_band_is_sampled_and_both_errors_stated(report) -> None:
    f = report["data"]["figures"]["fig11"]
    n = f["numbers"]
    assert n["grid_points_in_band"] == 0 and n["band_points"] >= 1000
    assert round(n["max_abs_band_error"], 3) == 0.024
    assert round(n["max_rel_band_error"], 4) == 0.0082
    assert round(n["max_abs_rounding_on_grid"], 5) == 0.00154
    assert round(n["s_max_rounding_on_grid"], 3) == -0.990
    assert "2.4e-02 absolute (8.2e-03 relative)" in f["caption"]
    assert "is rounding, not root choice" in f["caption"]


@pytest.mark.slow
def test_fig14_creep_is_settled(report) -> None:
    n = report["data"]["figures"]["fig14"]["numbers"]
    g, f = n["generalised"]["creep_velocity_mm_s"], n["fundamental"]["creep_velocity_mm_s"]
    assert round(g, 3) == 0.943 and round(f, 3) == 0.918
    assert round(100 * (g / f - 1), 1) == 2.7
    # the early window of the old report was still settling (0.76 mm/s, ~24 % apart)
    assert n["fundamental"]["creep_velocity_early_mm_s"] < 0.85 * f
    case = cases.velocity_90(volts=n["volts"])
    res = simulate(case.drive, case.command, case.t_end, model="fundamental",
                   output_dt=n["output_dt_s"])
    late = C.steady_velocity(res, (2.5, 3.0))
    assert abs(late * 1e3 - f) < 1e-3 * f  # settled: the window before agrees to 0.1 %


# --------------------------------------------------------------------- --force etc.
@pytest.mark.slow
def test_force_replaces_a_previous_report(report, tmp_path) -> None:
    import shutil

    out = tmp_path / "rep"
    shutil.copytree(report["out"], out)
    (out / "fig10.png").write_bytes(b"an older figure")  # listed by the marker: replaced
    before = json.loads((out / "report.json").read_text())["created"]
    time.sleep(1.1)  # "created" has one-second resolution
    proc = run_cli("-o", str(out), "--force", "--repeats", "1", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
    assert set(os.listdir(out)) == ON_DISK
    assert json.loads((out / "report.json").read_text())["created"] != before
    assert [p for p in os.listdir(tmp_path) if p.startswith(".")] == []


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_existing_folder_without_force_is_untouched(tmp_path, capsys) -> None:
    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.json").write_text(json.dumps({"report": REPORT_ID}))
    (out / "keep.txt").write_text("keep me")
    before = _snapshot(out)
    code, stdout, err = cli(["reproduce", "-o", out, "--quiet"], capsys)
    assert code == 2
    assert "exists" in err and "--force" in err and "Traceback" not in err
    assert _snapshot(out) == before
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_force_never_deletes_a_folder_that_is_not_a_report(tmp_path, capsys) -> None:
    out = tmp_path / "documents"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    before = _snapshot(out)
    code, _, err = cli(["reproduce", "-o", out, "--force", "--quiet"], capsys)
    assert code == 2 and "not a hydrodrive report" in err
    assert _snapshot(out) == before


def test_output_is_a_file(tmp_path, capsys) -> None:
    f = tmp_path / "report"
    f.write_text("a file")
    code, _, err = cli(["reproduce", "-o", f, "--force", "--quiet"], capsys)
    assert code == 2 and "not a folder" in err and "Traceback" not in err
    assert f.read_text() == "a file"


def test_parent_is_a_file(tmp_path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = cli(["reproduce", "-o", f / "rep", "--quiet"], capsys)
    assert code == 2 and "Not a directory" in err and "Traceback" not in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="root ignores folder permissions")
def test_unwritable_parent(tmp_path, capsys) -> None:
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        code, _, err = cli(["reproduce", "-o", parent / "rep", "--quiet"], capsys)
    finally:
        parent.chmod(0o700)
    assert code == 2 and "not writable" in err


def test_current_folder_is_refused(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "report.json").write_text(json.dumps({"report": REPORT_ID}))
    code, _, err = cli(["reproduce", "-o", ".", "--force", "--quiet"], capsys)
    assert code == 2 and "current folder" in err
    assert (tmp_path / "report.json").exists()


def test_bad_repeats(tmp_path, capsys) -> None:
    code, _, err = cli(["reproduce", "-o", tmp_path / "r", "--repeats", "0"], capsys)
    assert code == 2 and "repeats" in err
    assert not (tmp_path / "r").exists()
    with pytest.raises(ValueError, match="repeats"):
        build_report(tmp_path / "r", repeats=0)


def test_failed_build_leaves_the_old_report(tmp_path, monkeypatch) -> None:
    """A failure after the computation started: old report intact, no temporary folder."""
    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.json").write_text(json.dumps({"report": REPORT_ID, "old": True}))
    before = _snapshot(out)

    def boom(*_a, **_k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(C, "compute_table3", boom)
    with pytest.raises(RuntimeError, match="disk on fire"):
        build_report(out, repeats=1, force=True)
    assert _snapshot(out) == before
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_failed_write_leaves_the_old_report(tmp_path, monkeypatch) -> None:
    """A failure while the files are being written (in the temporary folder)."""
    from hydrodrive.reproduce import render

    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.json").write_text(json.dumps({"report": REPORT_ID, "old": True}))
    before = _snapshot(out)
    monkeypatch.setattr(C, "compute_table3", _fake_table3)

    def boom(*_a, **_k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(render, "render_html", boom)
    seen = []
    with pytest.raises(OSError, match="No space"):
        build_report(out, repeats=1, force=True,
                     progress=lambda done, total, label: seen.append((done, total, label)))
    assert _snapshot(out) == before
    assert sorted(os.listdir(tmp_path)) == ["rep"]
    # every stage up to the write was reported, the linear analysis among them, on one
    # growing scale
    labels = [s[2] for s in seen]
    assert any(lab.startswith("linear analysis") for lab in labels)
    assert labels.index("figures drawn") > max(i for i, lab in enumerate(labels)
                                               if lab.startswith("linear analysis"))
    assert len({s[1] for s in seen}) == 1
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:], strict=False))


def _fake_table3(repeats, progress=None):
    """A quick stand-in for Table 3 in the write-failure test (nothing is timed there)."""
    from hydrodrive.timing import machine

    return {"rows": [], "summary": [], "machine": machine(),
            "numbers": {"repeats": repeats, "rtol": 1e-6, "min_spread": 1.0,
                        "max_spread": 1.0, "median_spread": 1.0}}


def test_steady_velocity_window() -> None:
    class R:
        t = np.array([0.0, 0.6, 0.7, 1.2])
        v = np.array([5.0, 1.0, 3.0, 7.0])

    assert C.steady_velocity(R()) == 2.0
    with pytest.raises(ValueError):
        C.steady_velocity(R(), (2.0, 3.0))


@pytest.mark.parametrize("make", [cases.square, cases.sawtooth, cases.underlap_sine,
                                  cases.velocity_90, cases.null_crossing])
@pytest.mark.parametrize("x_method", ["exact", "numerical"])
def test_paper_cases_stay_valid_in_the_generalised_model(make, x_method) -> None:
    # the paper's cases never take the algebraic P1, P2 below p_cav (lowest: −0.49 bar in
    # the sawtooth, p_cav = −0.95 bar), so none of them raises a ModelValidityWarning
    import warnings

    from hydrodrive.errors import ModelValidityWarning

    case = make()
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelValidityWarning)
        r = simulate(case.drive, case.command, case.t_end, x_factor=x_method)
    assert r.meta["warnings"] == []
    assert min(r.p1.min(), r.p2.min()) > case.drive.fluid.p_cav


# ------------------------------------------------------------------ figure details
@pytest.fixture(scope="module")
def fig14_data() -> dict:
    return C.compute_fig14_15()


def test_fig15_p1_and_p2_have_their_own_colours_and_legend_entries(fig14_data) -> None:
    from hydrodrive.reproduce import figures

    fig = figures.fig15(fig14_data)
    ax = fig.axes[0]
    colour = {ln.get_label(): ln.get_color() for ln in ax.get_lines()}
    for model in ("generalised (exact X)", "fundamental"):
        assert f"P1 {model}" in colour and f"P2 {model}" in colour
        assert colour[f"P1 {model}"] != colour[f"P2 {model}"]
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert {"P1 generalised (exact X)", "P2 generalised (exact X)", "P1 fundamental",
            "P2 fundamental"} <= set(labels)


def test_fig10_spool_settles_before_the_ramp_and_the_band_is_a_time_span() -> None:
    from hydrodrive.reproduce import figures

    d = C.compute_fig10()
    r = d["series"]["results"]["generalised"]
    case = d["case"]
    u = case.drive.ports.underlap
    hold = float(case.command.t[1])
    before = r.t <= hold
    # the spool moves from null straight to -3u and is there when the ramp starts (before:
    # the ramp began while it was still on its way, and it dipped on to -10 µm afterwards)
    assert np.all(np.diff(r.xs[before]) <= 1e-12)
    assert abs(r.xs[before][-1] / (-3 * u) - 1) < 1e-3
    assert r.xs.min() > -3 * u * (1 + 1e-3)
    fig = figures.fig10(d)
    twin = fig.axes[-1]  # the spool axis on the right of (b)
    assert twin.get_ylabel().startswith("spool xs")
    assert not twin.patches  # no ±u band drawn on the spool axis over the pressures
    assert len(fig.axes[1].patches) == 1  # the crossing, as a time span on (b)


# -------------------------------------------------------------------- the examples
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _example_run(name: str, **kw):
    from hydrodrive.scenario import load_scenario

    s = load_scenario(EXAMPLES / name)
    settings = {**s.settings, **kw}
    return s, simulate(s.drive, s.command, s.t_end, model=settings["model"],
                       x_factor=settings["x_factor"], rtol=settings["rtol"],
                       output_dt=settings["output_dt"])


def _numeric_fields(obj, prefix=""):
    import dataclasses

    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            yield from _numeric_fields(v, prefix + f.name + ".")
        else:
            yield prefix + f.name, v


@pytest.mark.parametrize("make", [c for c in cases.ALL_CASES if c().example])
def test_examples_are_the_report_cases(make) -> None:
    from hydrodrive.scenario import load_scenario

    case = make()
    s = load_scenario(EXAMPLES / case.example)
    assert s.t_end == case.t_end
    assert s.settings["output_dt"] == (case.output_dt or C.FIG_OUTPUT_DT
                                       if case.name != "velocity-90" else 1e-3)
    for (key, a), (_, b) in zip(_numeric_fields(s.drive), _numeric_fields(case.drive),
                                strict=True):
        if isinstance(a, float) and isinstance(b, float):
            assert a == pytest.approx(b, rel=1e-12, abs=0.0), key
        else:
            assert a == b, key
    t = np.linspace(0.0, case.t_end, 20001)
    np.testing.assert_allclose(s.command(t), case.command(t), rtol=1e-12, atol=0.0)


def test_examples_claims() -> None:
    """The numbers the examples' comments state, at the precision they are stated."""
    _, r = _example_run("square.toml")

    def at(res, t):
        return int(np.searchsorted(res.t, t - 1e-9))

    v_ext, v_ret = r.v[at(r, 0.49)] * 1e3, r.v[at(r, 0.99)] * 1e3
    assert (round(v_ext, 1), round(v_ret, 1)) == (93.6, -65.9)
    g = cases.GAMMA
    assert abs(-v_ret / v_ext - 1 / np.sqrt(g)) < 0.02  # eqs 17-20, friction aside
    assert round((r.x[at(r, 1.0)] - r.x[0]) * 1e3) == 14
    assert round(r.x[-1] * 1e3, 1) == 152.8
    _, r = _example_run("sawtooth.toml")
    assert (round(r.x.min() * 1e3, 1), round(r.x.max() * 1e3, 1)) == (99.5, 145.6)
    assert round(r.v.max() * 1e3, 1) == 139.9
    _, r = _example_run("underlap_sine.toml")
    _, q = _example_run("underlap_sine.toml", x_factor="quartic")
    _, qp = _example_run("underlap_sine.toml", x_factor="quartic-polished")
    assert [round(v / 1e5, 1) for v in (r.p1.min(), r.p1.max(), r.p2.min(), r.p2.max())] == [
        12.0, 28.6, 20.0, 59.6]
    assert 0.58 <= round(abs(q.x[-1] - r.x[-1]) * 1e6, 2) <= 0.70
    assert round(abs(qp.x[-1] - r.x[-1]) * 1e6, 2) == 0.59
    assert round(float(np.max(np.abs(q.p2 - r.p2))) / 1e5, 2) == 0.36
    _, r = _example_run("velocity_90mms.toml")
    assert round(C.steady_velocity(r) * 1e3, 2) == 90.00
    assert round(C.steady_velocity(r, C.CREEP_WINDOW) * 1e3, 3) == 0.943
    assert round(r.x[-1] * 1e3, 1) == 217.4


@pytest.mark.slow
def test_load_figure_numbers(report) -> None:
    n = report["data"]["figures"]["load"]["numbers"]
    st, sim = n["load"]["steady"], n["load"]["simulated"]
    assert n["load"]["check_force_N"] == 1000.0
    # +1000 N at null: the paper's X creeps at 0.672 mm/s against the fundamental 0.443
    assert round(st["generalised_paper_x"]["creep_mm_s"], 3) == 0.672
    assert round(st["fundamental"]["creep_mm_s"], 3) == 0.443
    assert (round(st["generalised_paper_x"]["p1_bar"], 2),
            round(st["fundamental"]["p1_bar"], 2)) == (29.76, 28.69)
    # the loaded X puts the generalised steady state on the fundamental one
    assert abs(st["generalised_loaded_x"]["creep_mm_s"] - st["fundamental"]["creep_mm_s"]) < 1e-5
    assert n["load"]["max_abs_diff_loaded_x_vs_fundamental_mm_s"] < 1e-4
    assert n["load"]["max_abs_diff_paper_x_vs_fundamental_mm_s"] > 0.1
    # the steady-state equations are the simulator's: long runs agree to 0.5 %
    for k in ("fundamental", "generalised_paper_x"):
        assert sim[k]["creep_mm_s"] == pytest.approx(st[k]["creep_mm_s"], rel=5e-3)
    # the X-rate term widens the square wave's gap (24 -> 63 mm/s), narrows the sine's
    sq, sn = n["x_rate"]["square"]["max_abs_v_gap_mm_s"], n["x_rate"]["underlap-sine"][
        "max_abs_v_gap_mm_s"]
    assert (round(sq["without"]), round(sq["with"])) == (24, 63)
    assert (round(sn["without"], 1), round(sn["with"], 1)) == (2.0, 1.7)


@pytest.mark.slow
def test_table1_splits_rounding_from_root_choice(report) -> None:
    t = report["data"]["table1"]
    assert t["xs_mm_max_rounding_quartic"] == -0.004404
    assert round(t["max_abs_rounding_quartic"], 6) == 5.2e-5
    assert t["max_rel_root_choice_quartic"] == pytest.approx(
        t["max_rel_err_quartic_eq48_vs_exact"], rel=1e-3)  # the band row dominates


# ------------------------------------------------------------ the linear-analysis section
@pytest.mark.slow
def test_linear_section_files_and_place(report, html_doc) -> None:
    out, data = report["out"], report["data"]
    for key in LINEAR_FIGS:
        assert (out / f"{key}.png").read_bytes()[:8] == PNG
        assert f"{key}.png" in data["files"]
        assert data["figures"][key]["file"] == f"{key}.png"
        assert data["figures"][key]["numbers"]
    text, p = html_doc
    # one section, after the load figure and before the table of cases, holding its table
    # and its three figures
    start = text.index('<h2 id="linear-analysis">Linear analysis</h2>')
    assert text.index('<figure id="load">') < start < text.index('id="cases"')
    section = text[start:text.index('id="cases"')]
    assert [f'<figure id="{k}">' in section for k in LINEAR_FIGS] == [True] * 3
    assert "<th>Kp load [bar/µm]</th>" in section and "<td>hydraulic null xs = " in section
    md = (out / "report.md").read_text(encoding="utf-8")
    assert md.count("## Linear analysis") == 1
    assert md.index("## Linear analysis") < md.index("(linear_omega_h.png)")
    assert "linear analysis: " in text  # its run time in the header
    assert data["elapsed_s"]["linear"] > 0


@pytest.mark.slow
def test_linear_captions_name_the_method(report) -> None:
    figs = report["data"]["figures"]
    cap = figs["linear_omega_h"]["caption"]
    assert "Merritt" in cap and "eq 24" in cap and "`hydrodrive.natural_frequency`" in cap
    for key in ("linear_bode_null", "linear_bode_90mms"):
        cap = figs[key]["caption"]
        for needle in ("`hydrodrive.linearize`", "fundamental (two-chamber) model",
                       "Richardson extrapolation", "stepped sines on `simulate()`",
                       "least squares", "python-control"):
            assert needle in cap, (key, needle)
        n = figs[key]["numbers"]
        assert f"{n['max_abs_diff_db']:.3f} dB and {n['max_abs_diff_deg']:.2f}°" in cap
        f = n["measured_frequencies_hz"]
        assert f"{len(f)} points from {f[0]:.3g} to {f[-1]:.3g} Hz" in cap


@pytest.mark.slow
def test_linear_numbers_are_the_api(report, html_doc) -> None:
    import hydrodrive as hd

    lin = report["data"]["linear"]
    d = hd.presets.moog76_102()
    null = hd.linear.operating_point(d, v=0.0)
    assert lin["null"]["xs_m"] == pytest.approx(null.xs, rel=1e-12, abs=0.0)
    text, _ = html_doc
    for name, xs in (("geometric_centre", 0.0), ("hydraulic_null", null.xs)):
        k = hd.valve_coefficients(d, xs).as_dict()
        got = lin["coefficients"][name]
        assert set(got) == set(k)
        for field, value in k.items():
            assert got[field] == pytest.approx(value, rel=1e-12, abs=1e-300), (name, field)
        # the section's table shows them in engineering units
        row = (f"{k['kq1'] * 60:.4g} / {k['kq2'] * 60:.4g}</td><td>{k['kc1'] * 6e9:.4g} / "
               f"{k['kc2'] * 6e9:.4g}</td><td>{k['kq'] * 60:.4g}</td><td>"
               f"{k['kc'] * 6e9:.4g}</td><td>{k['kp'] * 1e-11:.4g}</td>")
        assert row in text, name
    # the asymmetric null: chamber pressures Ps/(1+γ) and γ·Ps/(1+γ) (docs/linear.md)
    g, ps = d.gamma, d.supply.ps
    kn = lin["coefficients"]["hydraulic_null"]
    assert kn["p1"] == pytest.approx(ps / (1 + g), rel=1e-6)
    assert kn["p2"] == pytest.approx(g * ps / (1 + g), rel=1e-6)
    for model in ("fundamental", "generalised"):
        nf = hd.natural_frequency(d, model=model)
        low = lin["omega_h_lowest"][model]
        assert low["omega_min_rad_s"] == pytest.approx(nf.omega_min, rel=1e-12)
        assert low["x_min_m"] == pytest.approx(nf.x_min, rel=1e-9)
        assert f"{nf.omega_min / (2 * np.pi):.4g} Hz at x = {nf.x_min * 1e3:.4g} mm" in (
            report["data"]["figures"]["linear_omega_h"]["caption"])
    # the generalised model's stiffness falls towards full extension: lowest at x = L
    assert lin["omega_h_lowest"]["generalised"]["x_min_m"] == pytest.approx(d.cylinder.stroke)
    # the values docs/reproduce.md states, at the precision it states them
    low_f, low_g = lin["omega_h_lowest"]["fundamental"], lin["omega_h_lowest"]["generalised"]
    assert round(null.xs * 1e6, 3) == -0.756
    assert (round(kn["p1"] / 1e5, 2), round(kn["p2"] / 1e5, 2)) == (23.56, 46.44)
    assert (round(low_f["omega_min_hz"], 1), round(low_f["x_min_m"] * 1e3, 1)) == (105.7, 178.1)
    assert round(low_g["omega_min_hz"], 2) == 89.93
    for key, v in (("null", 0.0), ("90mms", 0.09)):
        b = lin["bode"][key]
        op = hd.linear.operating_point(d, v=v)
        assert b["operating_point"]["xs_m"] == pytest.approx(op.xs, rel=1e-12, abs=0.0)
        assert b["operating_point"]["v_m_s"] == pytest.approx(v, abs=1e-12)
        wh = float(hd.natural_frequency(d, op.x, xs=op.xs).omega_h)
        assert b["operating_point"]["omega_h_rad_s"] == pytest.approx(wh, rel=1e-12)
        # simulated and linear agree within docs/linear.md's 0.5 dB / 3° at every point,
        # all of them below ω_h
        assert b["max_abs_diff_db"] < 0.5 and b["max_abs_diff_deg"] < 3.0
        assert len(b["measured_frequencies_hz"]) >= 5
        assert max(b["measured_frequencies_hz"]) < wh / (2 * np.pi)


def test_linear_section_segments() -> None:
    from hydrodrive.reproduce.linear import segments

    md = "## Linear analysis\n\ntext\n\n![a](one.png)\n\nmore | text\n![b](two.png)\n"
    assert segments(md) == [("text", "## Linear analysis\n\ntext"), ("figure", "one"),
                            ("text", "more | text"), ("figure", "two")]
    assert segments("no figures") == [("text", "no figures")]
