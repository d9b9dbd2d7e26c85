"""Rendering of the report's data as self-contained HTML and as Markdown.

Both renderers take the ``report.json`` dict (see :mod:`hydrodrive.reproduce.report`) and the
figure list; tables are defined once here (column key, header, format) and drawn into both
formats from the same numbers. The HTML embeds the PNG figures as base64 data URIs and
references nothing outside itself; the Markdown references the PNG files beside it.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Sequence

__all__ = ["render_html", "render_markdown", "tables"]

Fmt = Callable[[object], str]


def _num(spec: str) -> Fmt:
    def f(v: object) -> str:
        if v is None:
            return "–"
        if isinstance(v, str):
            return v
        return format(v, spec)
    return f


def _pct(digits: int) -> Fmt:
    def f(v: object) -> str:
        return "–" if v is None else f"{100 * float(v):.{digits}f} %"
    return f


def _scaled(factor: float, spec: str) -> Fmt:
    def f(v: object) -> str:
        return "–" if v is None else format(float(v) * factor, spec)
    return f


def _text(v: object) -> str:
    return "–" if v is None else str(v)


# (key, header, formatter) per table
_T1 = [
    ("xs_mm", "xs [mm]", _num(".6g")),
    ("X_paper", "X, paper (fsolve)", _num(".10g")),
    ("paper_root", "paper's root", _text),
    ("X_exact", "X exact (closed form)", _num(".10f")),
    ("rel_err_exact", "|exact − paper| / paper", _num(".1e")),
    ("X_numerical", "X numerical (eq 25)", _num(".10f")),
    ("X_quartic", "X quartic + eq 48 (float64)", _num(".10f")),
    ("X_quartic-polished", "X quartic + eq 48, polished", _num(".10f")),
    ("quartic_root", "eq 48 root", _text),
    ("X_quartic-exact", "X quartic + exact switch", _num(".10f")),
    ("exact_root", "exact root", _text),
]
_T2 = [
    ("gamma", "γ", _num(".5g")),
    ("paper_share_x4", "X4 share, paper", _pct(2)),
    ("eq48_share_x4", "X4 share, eq 48", _pct(2)),
    ("exact_share_x4", "X4 share, exact 1/(1+√γ)", _pct(2)),
    ("paper_share_x1", "X1 share, paper", _pct(2)),
    ("eq48_share_x1", "X1 share, eq 48", _pct(2)),
    ("exact_share_x1", "X1 share, exact", _pct(2)),
    ("s_star", "exact switch s*", _num(".5f")),
    ("s_eq48", "eq 48 switch", _num(".5f")),
]
_T3_SUMMARY = [
    ("case", "case", _text),
    ("paper_numerical_s", "paper: numerical X [s]", _num(".2f")),
    ("paper_analytical_s", "paper: analytical X (quartic + eq 48) [s]", _num(".2f")),
    ("paper_ratio_numerical_analytical", "paper: ratio", _num(".1f")),
    ("numerical_s", "now: numerical X [ms]", _scaled(1e3, ".3f")),
    ("quartic_s", "now: quartic + eq 48 [ms]", _scaled(1e3, ".3f")),
    ("ratio_numerical_quartic", "now: ratio numerical / quartic", _num(".2f")),
    ("quartic-polished_s", "now: quartic polished [ms]", _scaled(1e3, ".3f")),
    ("exact_s", "now: exact X [ms]", _scaled(1e3, ".3f")),
    ("ratio_numerical_exact", "now: ratio numerical / exact", _num(".2f")),
    ("fundamental_s", "now: fundamental [ms]", _scaled(1e3, ".3f")),
    ("max_spread", "worst/best of the runs", _num(".2f")),
]
_T3_ROWS = [
    ("case", "case", _text),
    ("variant", "variant", _text),
    ("solver", "solver", _text),
    ("wall_s", "best [ms]", _scaled(1e3, ".3f")),
    ("wall_median_s", "median [ms]", _scaled(1e3, ".3f")),
    ("wall_worst_s", "worst [ms]", _scaled(1e3, ".3f")),
    ("spread", "worst / best", _num(".2f")),
    ("realtime_factor", "× real time", _num(".0f")),
    ("n_steps", "steps", _num("d")),
    ("n_rejected", "rejected", _num("d")),
    ("x_final_m", "final position [mm]", _scaled(1e3, ".6f")),
]
_CASES = [
    ("name", "case", _text),
    ("figure", "reproduces", _text),
    ("from_paper", "given by the paper", _text),
    ("reconstructed", "reconstructed here", _text),
    ("example", "example scenario", _text),
]


def _machine_line(m: dict) -> str:
    cpu = m.get("cpu_model") or m.get("processor") or m.get("machine") or "unknown CPU"
    return (f"{cpu}, {m.get('cpu_count')} logical CPUs ({m.get('cpu_affinity')} usable), "
            f"{m.get('platform')}; Python {m.get('python')}, numba {m.get('numba')}, numpy "
            f"{m.get('numpy')}, scipy {m.get('scipy')}")


def _preset_line(p: dict) -> str:
    c = p["counts"]
    return (f"{p['name']}: {c.get('paper', 0)} of {p['fields']} values from the paper "
            f"({', '.join(p['from_paper'])}), {c.get('assumed', 0)} assumed, "
            f"{c.get('default', 0)} library defaults — every value with its source: "
            f"`hydrodrive presets {p['name']}`")


def _table1_note(data: dict) -> str:
    t = data["table1"]
    rows = t["rows"]
    note = (f"X against spool displacement for γ = {t['gamma']:.4f}, u = "
            f"{t['underlap_m'] * 1e6:.1f} µm: the paper's values (MATLAB fsolve, to about "
            f"{t['paper_fsolve_rtol']:.0e}) beside every method of "
            "`hydrodrive.xfactor.table1()`. Largest relative difference exact vs paper: "
            f"{t['max_rel_err_exact_vs_paper']:.1e}. The paper's quartic with its eq 48 rule "
            f"is off by up to {t['max_rel_err_quartic_eq48_vs_exact']:.1e} (relative), and "
            "that splits into two causes: rounding of the float64 quartic (against the same "
            "root Newton-polished on its factor of eq 40) up to "
            f"{t['max_rel_rounding_quartic']:.1e} relative "
            f"({t['max_abs_rounding_quartic']:.1e} absolute), at xs = "
            f"{t['xs_mm_max_rounding_quartic']:g}"
            " mm near the underlap's end, where the quartic's four roots cluster; and the "
            f"root choice (polished vs exact) up to {t['max_rel_root_choice_quartic']:.1e}, "
            "in the eq 48 band only.")
    for xs in t["xs_mm_where_paper_root_differs_from_exact_switch"]:
        r = next(r for r in rows if r["xs_mm"] == xs)
        note += (f" At xs = {xs:.6g} mm the paper names root {r['paper_root']} (eq 48 agrees)"
                 f", but its printed value agrees with the exact X (root {r['exact_root']}) "
                 f"to {r['rel_err_exact']:.1e}, not with the {r['quartic_root']} root "
                 f"{r['X_quartic-polished']:.9f}.")
    return note


def _table2_note(data: dict) -> str:
    t = data["table2"]
    return ("Share of the underlap travel on root X4 (retracting side) and X1, against γ: "
            "the paper's Table 2 as printed, its cubic fit eq 48, and the exact share "
            "1/(1+√γ) of the switch s* = −(√γ−1)/(√γ+1) (`hydrodrive.xfactor.table2()`). "
            "Largest difference paper vs exact: "
            f"{100 * t['max_abs_diff_paper_vs_exact_share_x4']:.2f} percentage points; "
            f"eq 48 vs exact: {100 * t['max_abs_diff_eq48_vs_exact_share_x4']:.2f}.")


def _table3_note(data: dict) -> str:
    t = data["table3"]
    load = data["machine"].get("load_average")
    load_txt = f" (load average {load[0]:.2f} at the end)" if load else ""
    return (f"Measured now on this machine ({_machine_line(data['machine'])}){load_txt} by "
            "`hydrodrive.reproduce.compute.compute_table3`: the integration time "
            "(`Result.stats.wall_time`) of each variant, run once untimed (compilation or "
            f"cache load) and then {t['repeats']} times; best, median and worst of the runs "
            f"are given, and worst/best ranged from {t['min_spread']:.2f} to "
            f"{t['max_spread']:.2f} (median {t['median_spread']:.2f}) — a ratio of two "
            "times closer to 1 than that spread is no measurable difference. rtol = "
            f"{t['rtol']:g} for all. The paper's analytical method is its quartic with the "
            "eq 48 root rule: that is the column to set against its analytical seconds; the "
            "exact closed form is this project's. The paper's seconds come from MATLAB "
            "Simulink on an unknown machine, with a solver, tolerances, step size and run "
            "length it does not give; its numerical X called MATLAB's general-purpose fsolve "
            "at every step, here every X method is compiled into the integrator. Its "
            "seconds and these milliseconds measure different software, methods and "
            "machines: they are not divided into a speed-up; only each side's own ratio "
            "is shown. The signals are reconstructions (see the table of cases).")


def _cases_note(data: dict) -> str:
    return ("What each simulated case takes from the paper and what is reconstructed here "
            "(`hydrodrive.paper`; the paper gives for none of them "
            + ", ".join(data["not_given"]) + ").")


def tables(data: dict) -> list[tuple[str, str, str, list, list]]:
    """(anchor, heading, note, columns, rows) of the report's tables, in order."""
    t3 = data["table3"]
    return [
        ("table1", "Table 1 — X factor against spool displacement (γ = 1.9707)",
         _table1_note(data), _T1, data["table1"]["rows"]),
        ("table2", "Table 2 — root distribution of X4 and X1 against the area ratio",
         _table2_note(data), _T2, data["table2"]["rows"]),
        ("cases", "The simulated cases: given by the paper, reconstructed here",
         _cases_note(data), _CASES, data["cases"]),
        ("table3", "Table 3 — simulation time: numerical X, the paper's analytical X "
         "(quartic + eq 48), and the exact X",
         _table3_note(data), _T3_SUMMARY, t3["summary"]),
        ("table3-rows", "Table 3, every timed variant", "", _T3_ROWS, t3["rows"]),
    ]


def _header_items(data: dict) -> list[tuple[str, str]]:
    el = data["elapsed_s"]
    return [
        ("hydrodrive", data["hydrodrive_version"]),
        ("created", data["created"]),
        ("machine", _machine_line(data["machine"])),
        ("run time", f"{el['total_compute']:.1f} s (Table 3: {el['table3']:.1f} s, linear "
                     f"analysis: {el['linear']:.1f} s, figures drawn in {el['draw']:.1f} s)"),
        ("preset", _preset_line(data["preset"])),
        ("source", "every number below is computed by this run, except the columns and "
                   "values labelled as the paper's (its published Tables 1-3)"),
    ]


# --------------------------------------------------------------------------- HTML
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1em}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
table.meta td{text-align:left;border:none;padding:1px 8px 1px 0}
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:0.9em}code{background:#f4f4f4;padding:0 2px}
p.note{font-size:0.9em}
"""


def _inline(text: str) -> str:
    """Escape `text` for HTML; `code` spans become <code>."""
    parts = re.split(r"`([^`]*)`", text)
    return "".join(html.escape(p) if i % 2 == 0 else f"<code>{html.escape(p)}</code>"
                   for i, p in enumerate(parts))


def _html_table(cols: Sequence, rows: Sequence[dict]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in cols)
    body = "\n".join("<tr>" + "".join(f"<td>{html.escape(fmt(r.get(k)))}</td>"
                                      for k, _, fmt in cols) + "</tr>" for r in rows)
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n</table>"


def _html_figure(info, png: bytes) -> str:
    b64 = base64.b64encode(png).decode("ascii")
    return (f'<figure id="{info.key}">\n<img alt="{html.escape(info.paper)}: '
            f'{html.escape(info.title)}" src="data:image/png;base64,{b64}">\n'
            f"<figcaption><b>{html.escape(info.paper)} — {html.escape(info.title)}.</b> "
            f"{_inline(info.caption)}</figcaption>\n</figure>")


def _md_block_html(block: str) -> str:
    """One block of the linear section's Markdown as HTML: a heading, a pipe table or a
    paragraph (the only forms :func:`hydrodrive.linear.report_section` writes)."""
    lines = block.splitlines()
    if len(lines) == 1 and lines[0].startswith("#"):
        level = len(lines[0]) - len(lines[0].lstrip("#"))
        text = lines[0][level:].strip()
        anchor = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
        return f'<h{level} id="{anchor}">{_inline(text)}</h{level}>'
    if all(ln.startswith("|") for ln in lines) and len(lines) >= 2:
        def cells(ln: str) -> list[str]:
            return [c.strip() for c in re.split(r"(?<!\\)\|", ln.strip().strip("|"))]
        head = "".join(f"<th>{_inline(c)}</th>" for c in cells(lines[0]))
        body = "\n".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells(ln))
                         + "</tr>" for ln in lines[2:])
        return (f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n"
                "</table>")
    return f'<p class="note">{_inline(" ".join(ln.strip() for ln in lines))}</p>'


def _linear_html(data: dict, figs: dict, pngs: dict[str, bytes]) -> str:
    from hydrodrive.reproduce.linear import segments

    out = []
    for kind, value in segments(data["linear"]["markdown"]):
        if kind == "figure":
            out.append(_html_figure(figs[value], pngs[value]))
        else:
            out.extend(_md_block_html(b) for b in re.split(r"\n\s*\n", value) if b.strip())
    return "\n".join(out)


def render_html(data: dict, figures: Sequence, pngs: dict[str, bytes]) -> str:
    """The self-contained HTML report (figures as data URIs, inline CSS, no links out)."""
    tabs = {t[0]: t for t in tables(data)}

    def table_section(key: str) -> str:
        anchor, heading, note, cols, rows = tabs[key]
        out = f'<h2 id="{anchor}">{html.escape(heading)}</h2>\n'
        if note:
            out += f'<p class="note">{_inline(note)}</p>\n'
        return out + _html_table(cols, rows)

    figs = {f.key: f for f in figures}

    def fig_section(keys: Sequence[str], heading: str) -> str:
        return (f"<h2>{html.escape(heading)}</h2>\n"
                + "\n".join(_html_figure(figs[k], pngs[k]) for k in keys))

    meta = "\n".join(f"<tr><td><b>{html.escape(k)}</b></td><td>{_inline(v)}</td></tr>"
                     for k, v in _header_items(data))
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        '<head>\n<meta charset="utf-8">',
        f"<title>{html.escape(data['title'])}</title>",
        f"<style>{_CSS}</style>\n</head>",
        "<body>",
        f"<h1>{html.escape(data['title'])}</h1>",
        f'<table class="meta">\n{meta}\n</table>',
        table_section("table1"),
        table_section("table2"),
        fig_section(["fig10"], "Fig 10 — chamber pressures across the underlap"),
        fig_section(["fig11"], "Fig 11 — the four roots"),
        fig_section(["fig14", "fig15"], "Figs 14-15 — the 90 mm/s test"),
        fig_section(["fig16", "fig17", "fig18"],
                    "Figs 16-18 — square, sawtooth and underlap sine"),
        fig_section(["load"], "Beyond the paper — the X factor under load"),
        _linear_html(data, figs, pngs),
        table_section("cases"),
        table_section("table3"),
        table_section("table3-rows"),
        "</body>\n</html>\n",
    ]
    return "\n".join(parts)


# ------------------------------------------------------------------------- Markdown
def _md_cell(s: str) -> str:
    return s.replace("|", "\\|")


def _md_table(cols: Sequence, rows: Sequence[dict]) -> str:
    head = "| " + " | ".join(_md_cell(h) for _, h, _ in cols) + " |"
    sep = "|" + "|".join("---" if i == 0 else "---:" for i in range(len(cols))) + "|"
    body = ["| " + " | ".join(_md_cell(fmt(r.get(k))) for k, _, fmt in cols) + " |"
            for r in rows]
    return "\n".join([head, sep, *body])


def render_markdown(data: dict, figures: Sequence) -> str:
    """The Markdown report; figures are referenced as the PNG files beside it."""
    tabs = {t[0]: t for t in tables(data)}
    figs = {f.key: f for f in figures}
    out = [f"# {data['title']}", ""]
    out += [f"- **{k}**: {v}" for k, v in _header_items(data)]
    out.append("")

    def table_section(key: str) -> None:
        _, heading, note, cols, rows = tabs[key]
        out.extend([f"## {heading}", ""])
        if note:
            out.extend([note, ""])
        out.extend([_md_table(cols, rows), ""])

    def fig_section(keys: Sequence[str], heading: str) -> None:
        out.extend([f"## {heading}", ""])
        for k in keys:
            f = figs[k]
            out.extend([f"![{f.paper}: {f.title}]({f.file})", "",
                        f"**{f.paper} — {f.title}.** {f.caption}", ""])

    table_section("table1")
    table_section("table2")
    fig_section(["fig10"], "Fig 10 — chamber pressures across the underlap")
    fig_section(["fig11"], "Fig 11 — the four roots")
    fig_section(["fig14", "fig15"], "Figs 14-15 — the 90 mm/s test")
    fig_section(["fig16", "fig17", "fig18"], "Figs 16-18 — square, sawtooth and underlap sine")
    fig_section(["load"], "Beyond the paper — the X factor under load")
    from hydrodrive.reproduce.linear import segments

    for kind, value in segments(data["linear"]["markdown"]):
        if kind == "figure":
            f = figs[value]
            out.extend([f"![{f.paper}: {f.title}]({f.file})", "",
                        f"**{f.paper} — {f.title}.** {f.caption}", ""])
        else:
            out.extend([value, ""])
    table_section("cases")
    table_section("table3")
    table_section("table3-rows")
    return "\n".join(out).rstrip() + "\n"
