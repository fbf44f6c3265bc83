"""Measurement and test reports: sections of text, key-value tables, data tables,
matplotlib figures and images, written as self-contained HTML and as PDF.

Used for the acceptance-test report (VDI/VDE 2634-2) and, later, the GUI's measurement
report. Qt-free: figures are rendered with matplotlib's Agg and PDF backends only (never
``pyplot``, which could pick a Qt backend).

    rep = Report("Acceptance test", subtitle="macro twin", meta={"slgui": "0.1"})
    sec = rep.section("Probing error")
    sec.kv({"PF": "0.031 mm", "limit": "0.050 mm"})
    sec.table(["position", "PF (mm)", "result"], rows)     # "PASS"/"FAIL" cells are coloured
    sec.figure(fig, "Radial residuals")                     # a matplotlib Figure
    sec.image(array, "Phase map", cmap="viridis")           # a 2-D or RGB numpy array
    rep.write_html("out.html"); rep.write_pdf("out.pdf")

Writes are atomic (``slgui.io.atomic``): a failed write leaves no partial file.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from .._version import __version__
from .atomic import atomic_write, atomic_write_bytes, atomic_write_text

__all__ = ["Report", "Section", "format_value", "figure_png", "save_figure_png"]


def figure_png(fig: Figure, dpi: int = 130, tight: bool = True) -> bytes:
    """A matplotlib figure rendered to PNG bytes (Agg, no display needed)."""
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **({"bbox_inches": "tight"} if tight else {}))
    return buf.getvalue()


def save_figure_png(fig: Figure, path, dpi: int = 130, tight: bool = True) -> None:
    """Write a figure as a PNG file atomically (no partial plot on failure)."""
    atomic_write_bytes(path, figure_png(fig, dpi, tight))

_STATUS = {"PASS": "#1b7f3b", "FAIL": "#b3261e", "WARN": "#9a6700"}


def format_value(v: Any, digits: int = 4) -> str:
    """Human formatting for table cells: floats to ``digits`` significant figures."""
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            return "-" if math.isnan(f) else ("inf" if f > 0 else "-inf")
        if f == 0:
            return "0"
        if 1e-3 <= abs(f) < 1e5:
            return f"{f:.{digits}g}"
        return f"{f:.{max(1, digits - 1)}e}"
    return str(v)


@dataclass
class _Text:
    text: str


@dataclass
class _KV:
    items: list[tuple[str, str]]
    title: str | None


@dataclass
class _Table:
    headers: list[str]
    rows: list[list[str]]
    title: str | None


@dataclass
class _Figure:
    png: bytes
    caption: str | None
    aspect: float            # height / width


@dataclass
class Section:
    title: str
    blocks: list = field(default_factory=list)

    def text(self, text: str) -> "Section":
        self.blocks.append(_Text(str(text)))
        return self

    def kv(self, items, title: str | None = None, digits: int = 4) -> "Section":
        """Key-value table from a mapping or a sequence of pairs."""
        pairs = list(items.items()) if hasattr(items, "items") else list(items)
        for p in pairs:
            if len(p) != 2:
                raise ValueError("key-value table items must be (key, value) pairs")
        self.blocks.append(_KV([(str(k), format_value(v, digits)) for k, v in pairs], title))
        return self

    def table(self, headers: Sequence[str], rows: Sequence[Sequence[Any]],
              title: str | None = None, digits: int = 4) -> "Section":
        headers = [str(h) for h in headers]
        out = []
        for i, r in enumerate(rows):
            r = list(r)
            if len(r) != len(headers):
                raise ValueError(f"table row {i} has {len(r)} cells for {len(headers)} columns")
            out.append([format_value(c, digits) for c in r])
        self.blocks.append(_Table(headers, out, title))
        return self

    def figure(self, fig: Figure, caption: str | None = None, dpi: int = 130) -> "Section":
        """A matplotlib figure, rasterised once for both outputs."""
        if not isinstance(fig, Figure):
            raise ValueError("figure() needs a matplotlib Figure")
        w, h = fig.get_size_inches()
        self.blocks.append(_Figure(figure_png(fig, dpi), caption, float(h / w)))
        return self

    def image(self, img: np.ndarray, caption: str | None = None, cmap: str = "gray",
              vmin: float | None = None, vmax: float | None = None,
              colorbar: str | None = None) -> "Section":
        """A 2-D (colour-mapped, NaN shown transparent) or RGB(A) image array."""
        a = np.asarray(img)
        if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in (3, 4)):
            raise ValueError(f"image must be (H, W) or (H, W, 3|4), got shape {a.shape}")
        h, w = a.shape[:2]
        fig = Figure(figsize=(6.0, 6.0 * h / w + (0.6 if colorbar else 0.0)))
        ax = fig.add_subplot(1, 1, 1)
        im = ax.imshow(a, cmap=cmap if a.ndim == 2 else None, vmin=vmin, vmax=vmax,
                       interpolation="nearest")
        ax.set_axis_off()
        if colorbar and a.ndim == 2:
            fig.colorbar(im, ax=ax, orientation="horizontal", fraction=0.05, pad=0.03,
                         label=colorbar)
        return self.figure(fig, caption)


class Report:
    def __init__(self, title: str, subtitle: str | None = None, meta: dict | None = None):
        if not str(title).strip():
            raise ValueError("report title must not be empty")
        self.title = str(title)
        self.subtitle = subtitle
        self.meta = {"generated": _dt.datetime.now().isoformat(timespec="seconds"),
                     "software": f"slgui {__version__}"}
        self.meta.update(meta or {})
        self.sections: list[Section] = []

    def section(self, title: str) -> Section:
        s = Section(str(title))
        self.sections.append(s)
        return s

    # -- HTML ---------------------------------------------------------------------------
    def to_html(self) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
               f"<title>{e(self.title)}</title>", f"<style>{_CSS}</style></head><body>",
               f"<h1>{e(self.title)}</h1>"]
        if self.subtitle:
            out.append(f"<p class='subtitle'>{e(self.subtitle)}</p>")
        out.append(_html_kv([(k, format_value(v)) for k, v in self.meta.items()], None, "meta"))
        for i, s in enumerate(self.sections, 1):
            out.append(f"<section><h2>{i}. {e(s.title)}</h2>")
            for b in s.blocks:
                if isinstance(b, _Text):
                    out.extend(f"<p>{e(p)}</p>" for p in b.text.split("\n\n"))
                elif isinstance(b, _KV):
                    out.append(_html_kv(b.items, b.title, "kv"))
                elif isinstance(b, _Table):
                    out.append(_html_table(b))
                elif isinstance(b, _Figure):
                    data = base64.b64encode(b.png).decode("ascii")
                    cap = f"<figcaption>{e(b.caption)}</figcaption>" if b.caption else ""
                    out.append(f"<figure><img alt='{e(b.caption or 'figure')}' "
                               f"src='data:image/png;base64,{data}'>{cap}</figure>")
            out.append("</section>")
        out.append("</body></html>")
        return "\n".join(out) + "\n"

    def write_html(self, path) -> Path:
        path = Path(path)
        atomic_write_text(path, self.to_html())
        return path

    # -- PDF ----------------------------------------------------------------------------
    def write_pdf(self, path) -> Path:
        path = Path(path)
        with atomic_write(path, "wb") as f:
            _PdfLayout(self).render(f)
        return path


def _cell(v: str) -> str:
    color = _STATUS.get(v.strip().upper()) if isinstance(v, str) else None
    if color:
        return f"<td class='status' style='color:{color}'>{html.escape(v)}</td>"
    return f"<td>{html.escape(v)}</td>"


def _html_kv(items, title, cls) -> str:
    rows = "".join(f"<tr><th>{html.escape(k)}</th>{_cell(v)}</tr>" for k, v in items)
    cap = f"<caption>{html.escape(title)}</caption>" if title else ""
    return f"<table class='{cls}'>{cap}{rows}</table>"


def _html_table(t: _Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.headers)
    body = "".join("<tr>" + "".join(_cell(c) for c in r) + "</tr>" for r in t.rows)
    cap = f"<caption>{html.escape(t.title)}</caption>" if t.title else ""
    return f"<table class='data'>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:60em;
margin:2em auto;padding:0 1em;color:#1d1d1f;line-height:1.45}
h1{margin-bottom:.1em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
.subtitle{color:#555;margin-top:0}
table{border-collapse:collapse;margin:.8em 0;font-size:.92em}
th,td{border:1px solid #d0d0d0;padding:.25em .6em;text-align:left;vertical-align:top}
table.data th{background:#f0f2f5}table.kv th,table.meta th{background:#f7f7f9;font-weight:600}
table.meta{font-size:.8em;color:#444}caption{text-align:left;font-weight:600;padding:.2em 0}
td.status{font-weight:700}figure{margin:1em 0}figure img{max-width:100%}
figcaption{font-size:.9em;color:#444}
"""


class _PdfLayout:
    """Flow the report's blocks onto A4 pages drawn with matplotlib."""

    W, H, M = 8.27, 11.69, 0.7          # inches
    LINE = 0.19                         # text line height (9 pt)
    ROW = 0.22                          # table row height

    def __init__(self, rep: Report):
        self.rep = rep
        self.pages: list[Figure] = []
        self.fig: Figure | None = None
        self.y = 0.0

    # coordinates: inches from the top-left corner of the page
    def _new_page(self):
        self.fig = Figure(figsize=(self.W, self.H))
        self.pages.append(self.fig)
        self.y = self.M
        n = len(self.pages)
        self.fig.text(1 - self.M / self.W, 0.4 / self.H, f"{self.rep.title} - page {n}",
                      ha="right", va="bottom", fontsize=7, color="#777")

    def _need(self, h: float):
        if self.fig is None or self.y + h > self.H - self.M:
            self._new_page()

    def _text(self, s: str, size: float = 9, weight: str = "normal", color: str = "#111",
              x: float | None = None, family: str = "sans-serif"):
        self._need(self.LINE * size / 9)
        self.fig.text((x if x is not None else self.M) / self.W, 1 - self.y / self.H, s,
                      fontsize=size, fontweight=weight, color=color, va="top",
                      family=family)
        self.y += self.LINE * size / 9

    def _para(self, text: str, width_chars: int = 105):
        for para in text.split("\n\n"):
            for ln in textwrap.wrap(para, width_chars) or [""]:
                self._text(ln)
            self.y += self.LINE * 0.4

    def _grid(self, headers: list[str] | None, rows: list[list[str]], title: str | None):
        ncol = len(headers) if headers else len(rows[0]) if rows else 1
        usable = self.W - 2 * self.M
        cells = ([headers] if headers else []) + rows
        widths = [max(len(str(r[j])) for r in cells) for j in range(ncol)]
        tot = sum(max(w, 3) for w in widths)
        xs = [self.M]
        for w in widths:
            xs.append(xs[-1] + usable * max(w, 3) / tot)
        maxchars = [max(3, int((xs[j + 1] - xs[j]) / 0.065)) for j in range(ncol)]
        if title:
            self._need(self.LINE + 2 * self.ROW)
            self._text(title, weight="bold")

        def row(vals, bold):
            self._need(self.ROW)
            top = self.y
            for j, v in enumerate(vals):
                v = str(v)
                v = v if len(v) <= maxchars[j] else v[: maxchars[j] - 1] + "~"
                color = _STATUS.get(v.strip().upper(), "#111")
                self.fig.text((xs[j] + 0.05) / self.W, 1 - (top + 0.04) / self.H, v,
                              fontsize=8, va="top", color=color,
                              fontweight="bold" if bold or v.strip().upper() in _STATUS
                              else "normal")
            self.fig.add_artist(_hline(self, top + self.ROW, xs[0], xs[-1]))
            self.y += self.ROW

        if headers:
            row(headers, True)
        for r in rows:
            if self.y + self.ROW > self.H - self.M and headers:
                self._new_page()
                row(headers, True)
            row(r, False)
        self.y += self.LINE * 0.6

    def _figure(self, b: _Figure):
        import matplotlib.image as mpimg

        usable = self.W - 2 * self.M
        img = mpimg.imread(io.BytesIO(b.png), format="png")
        ih, iw = img.shape[:2]
        w = usable * 0.9
        h = w * ih / iw
        maxh = self.H - 2 * self.M - 0.6
        if h > maxh:
            h, w = maxh, maxh * iw / ih
        self._need(h + (self.LINE if b.caption else 0) + 0.1)
        x0 = self.M + (usable - w) / 2
        ax = self.fig.add_axes([x0 / self.W, 1 - (self.y + h) / self.H, w / self.W, h / self.H])
        ax.imshow(img, interpolation="antialiased")
        ax.set_axis_off()
        self.y += h + 0.08
        if b.caption:
            for ln in textwrap.wrap(b.caption, 110):
                self._text(ln, size=8, color="#444")
        self.y += self.LINE * 0.5

    def render(self, fobj):
        rep = self.rep
        self._new_page()
        self._text(rep.title, size=18, weight="bold")
        self.y += 0.12
        if rep.subtitle:
            self._text(rep.subtitle, size=11, color="#555")
        self._grid(None, [[k, format_value(v)] for k, v in rep.meta.items()], None)
        for i, s in enumerate(rep.sections, 1):
            self._need(self.LINE * 3)
            self.y += 0.1
            self._text(f"{i}. {s.title}", size=13, weight="bold")
            self.y += 0.05
            for b in s.blocks:
                if isinstance(b, _Text):
                    self._para(b.text)
                elif isinstance(b, _KV):
                    self._grid(None, [list(p) for p in b.items], b.title)
                elif isinstance(b, _Table):
                    self._grid(b.headers, b.rows, b.title)
                elif isinstance(b, _Figure):
                    self._figure(b)
        with PdfPages(fobj, metadata={"Title": rep.title, "Creator": f"slgui {__version__}"}) as pdf:
            for p in self.pages:
                FigureCanvasAgg(p)
                pdf.savefig(p)


def _hline(lay: _PdfLayout, y_in: float, x0_in: float, x1_in: float):
    from matplotlib.lines import Line2D

    yy = 1 - y_in / lay.H
    return Line2D([x0_in / lay.W, x1_in / lay.W], [yy, yy], transform=lay.fig.transFigure,
                  color="#cccccc", linewidth=0.5)
