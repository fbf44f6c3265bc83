"""HTML and PDF report builder: sections, key-value tables, data tables, figures, images."""
import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from slgui.io.report import Report, format_value


def _report():
    rep = Report("Acceptance test", subtitle="macro twin", meta={"rig": "macro"})
    s = rep.section("Probing error")
    s.text("Sphere at ten positions.\n\nSecond paragraph <with> markup & entities.")
    s.kv({"PF": 0.0312345, "limit": "0.050 mm", "points": 12000})
    s.table(["position", "PF (mm)", "result"],
            [[i, 0.01 * i, "PASS" if i < 28 else "FAIL"] for i in range(30)], title="per pos")
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1, 2], [1, 0, 1])
    s.figure(fig, "a plot")
    img = np.linspace(0, 1, 64 * 48).reshape(48, 64)
    img[0, 0] = np.nan
    rep.section("Maps").image(img, "phase", cmap="viridis", colorbar="rad")
    return rep


def test_html_is_self_contained_and_names_everything(tmp_path):
    rep = _report()
    p = rep.write_html(tmp_path / "r.html")
    text = p.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert "Probing error" in text and "Maps" in text and "0.03123" in text
    assert "&lt;with&gt; markup &amp; entities" in text          # escaped
    assert len(re.findall(r"data:image/png;base64,", text)) == 2  # figure + image inline
    assert text.count("<tr>") >= 30 + 3
    assert "color:#b3261e" in text and "color:#1b7f3b" in text     # FAIL / PASS coloured
    assert "src='http" not in text                                 # nothing external


def test_pdf_pages(tmp_path):
    p = _report().write_pdf(tmp_path / "r.pdf")
    data = p.read_bytes()
    assert data.startswith(b"%PDF")
    assert data.count(b"/Type /Page\n") + data.count(b"/Type /Page ") + \
        len(re.findall(rb"/Type\s*/Page[^s]", data)) >= 1
    assert len(data) > 5000


def test_bad_input_and_atomic_failure(tmp_path):
    rep = Report("x")
    with pytest.raises(ValueError, match="columns"):
        rep.section("s").table(["a", "b"], [[1]])
    with pytest.raises(ValueError, match="image must be"):
        rep.section("s").image(np.zeros((2, 2, 7)))
    with pytest.raises(ValueError, match="title"):
        Report("  ")
    with pytest.raises(FileNotFoundError):
        rep.write_html(tmp_path / "missing" / "r.html")
    assert not any(tmp_path.iterdir())


def test_format_value():
    assert format_value(0.000012345) == "1.234e-05"
    assert format_value(float("nan")) == "-"
    assert format_value(3) == "3" and format_value(True) == "yes"
    assert format_value(12.345678) == "12.35"
