"""report_section(): the linear-analysis section the `reproduce` report includes."""

from __future__ import annotations

import re

import pytest
from matplotlib.figure import Figure

import hydrodrive as hd


@pytest.mark.slow
def test_report_section_markdown_and_figures():
    d = hd.presets.moog76_102()
    md, figs = hd.linear.report_section(d)
    assert md.startswith("## Linear analysis")
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\.png\)", md)
    assert sorted(refs) == sorted(figs) == ["linear_bode_90mms", "linear_bode_null",
                                            "linear_omega_h"]
    assert all(isinstance(f, Figure) for f in figs.values())
    # the hydraulic null's pressures Ps/(1+γ), γ·Ps/(1+γ) in bar, as printed
    g, ps = d.gamma, d.supply.ps / 1e5
    assert f"{ps / (1 + g):.4g} / {g * ps / (1 + g):.4g}" in md
    # both Bode checks agree to well within the 0.5 dB / 3° of docs/linear.md
    db = [float(v) for v in re.findall(r"([0-9.]+) dB /", md)]
    assert len(db) == 2 and max(db) < 0.5
