"""End-to-end tests of ``hydrodrive reproduce``: files, a self-contained HTML, captions, and
the report's numbers against the API's (issue 4, points 3 and 5).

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

from hydrodrive import xfactor
from hydrodrive.bench.sim import ROW_KEYS
from hydrodrive.cli import main
from hydrodrive.reproduce import cases
from hydrodrive.reproduce import compute as C
from hydrodrive.reproduce.report import FIGURES, REPORT_ID, build_report
from hydrodrive.simulation import simulate

PNG = b"\x89PNG\r\n\x1a\n"
FILES = {"report.html", "report.md", "report.json", *(f for _, f, _ in FIGURES)}
ON_DISK = FILES | {".hydrodrive-output"}  # the marker of hydrodrive's own output folders
PAPER_FIGS = {"Fig 10", "Fig 11", "Fig 14", "Fig 15", "Fig 16", "Fig 17", "Fig 18"}


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hydrodrive", "reproduce", *args],
                          capture_output=True, text=True, timeout=600)


def cli(args: list, capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in args])
    out = capsys.readouterr()
    code = info.value.code
    return (0 if code is None else int(code)), out.out, out.err


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    """One end-to-end run of the CLI; returns paths, output and the parsed report.json."""
    base = tmp_path_factory.mktemp("reproduce")
    out = base / "paper-report"
    t0 = time.perf_counter()
    proc = run_cli("-o", str(out), "--repeats", "1")
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    return {"base": base, "out": out, "proc": proc, "wall": wall, "data": data}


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
    assert report["wall"] < 120.0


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
    assert d1 == pytest.approx(n["max_abs_p1_numerical_minus_exact_bar"], rel=1e-9, abs=1e-15)
    assert d1 < 1e-6  # bar: the two X methods coincide
    assert float(np.mean(np.abs(ex.xs) < case.drive.ports.underlap)) == 1.0


@pytest.mark.slow
def test_fig10_quasi_static_jump_is_gamma_squared(report) -> None:
    n = report["data"]["figures"]["fig10"]["numbers"]
    g = cases.null_crossing().drive.gamma
    assert n["quasi_static_p1_bar_at_minus_u"] / n["quasi_static_p1_bar_at_plus_u"] == (
        pytest.approx(g * g, rel=1e-12))
    assert n["gamma_squared"] == pytest.approx(g * g)
    assert n["spool_speed_mm_s"] > 0


@pytest.mark.slow
def test_table3_rows(report, html_doc) -> None:
    t3 = report["data"]["table3"]
    rows = t3["rows"]
    assert {r["case"] for r in rows} == {"square", "sawtooth", "underlap-sine"}
    text, _ = html_doc
    for r in rows:
        assert set(r) == set(ROW_KEYS)
        assert r["wall_s"] > 0 and r["call_s"] > 0 and r["realtime_factor"] > 0
        assert r["repeats"] == 1
        assert format(r["wall_s"] * 1e3, ".3f") in text
        if r["variant"] in ("generalised-exact", "generalised-numerical"):
            paper = cases.PAPER_TABLE3[r["case"]]
            assert r["paper_s"] == (paper[1] if r["x_factor"] == "exact" else paper[0])
    for s in t3["summary"]:
        assert s["ratio_numerical_exact"] == pytest.approx(s["numerical_s"] / s["exact_s"])
        pn, pe = cases.PAPER_TABLE3[s["case"]]
        assert s["paper_ratio_numerical_exact"] == pytest.approx(pn / pe)
    assert report["data"]["machine"]["platform"] in text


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
    with pytest.raises(OSError, match="No space"):
        build_report(out, repeats=1, force=True)
    assert _snapshot(out) == before
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def _fake_table3(repeats, progress=None):
    """A quick stand-in for Table 3 in the write-failure test (nothing is timed there)."""
    from hydrodrive.bench.sim import machine

    return {"rows": [], "summary": [], "machine": machine(),
            "numbers": {"repeats": repeats, "rtol": 1e-6, "reference_rtol": 1e-11}}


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
