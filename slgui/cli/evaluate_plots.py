"""Plots of the evaluation, compensation and acceptance results (matplotlib Agg, no Qt).

Each ``plot_*`` returns a ``matplotlib.figure.Figure``; :func:`save_png` writes it
atomically. Used by the ``evaluate``/``compensate``/``acceptance`` commands and their
reports (the GUI draws its own live plots with pyqtgraph).
"""
from __future__ import annotations


import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..io.report import save_figure_png

__all__ = ["save_png", "plot_plane_z", "plot_step_block", "plot_stability", "plot_xy_grid",
           "plot_xyz_compensation", "plot_phase_lut", "plot_acceptance", "plot_angle"]


def _fig(w=7.0, h=4.2, rows=1, cols=1):
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axs = [fig.add_subplot(rows, cols, i + 1) for i in range(rows * cols)]
    return fig, axs


def save_png(fig: Figure, path, dpi: int = 120) -> None:
    save_figure_png(fig, path, dpi=dpi, tight=False)


def plot_plane_z(res, title="Depth error of a plane moved in z (thesis fig. 34)") -> Figure:
    fig, (ax,) = _fig()
    z = res.column("offset_mm")
    ax.plot(z, res.column("rms") * 1e3, "o-", ms=3, label="RMS error")
    ax.plot(z, res.column("std") * 1e3, "s-", ms=3, label="standard deviation")
    ax.plot(z, res.column("mean") * 1e3, "--", lw=1, label="mean (bias)")
    ax.set_xlabel("plane position z (mm)")
    ax.set_ylabel("error (µm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def plot_step_block(results: dict, title="Step block heights (thesis Table 5)") -> Figure:
    """``results``: ``{label: StepBlockResult}`` (e.g. single exposure vs HDR)."""
    fig, (ax,) = _fig()
    width = 0.8 / max(1, len(results))
    names = None
    for k, (label, r) in enumerate(results.items()):
        names = [s.name for s in r.steps]
        x = np.arange(len(names)) + k * width
        err = [s.error_mm * 1e3 for s in r.steps]
        ax.bar(x, np.nan_to_num(err), width, yerr=np.nan_to_num([s.std_mm * 1e3 for s in r.steps]),
               label=label, capsize=3)
        for xi, e in zip(x, err):
            if not np.isfinite(e):
                ax.text(xi, 0, "not\nmeasured", ha="center", va="bottom", fontsize=7, color="C3")
    if names:
        ax.set_xticks(np.arange(len(names)) + width * (len(results) - 1) / 2, names)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("measured - certified (µm)")
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    return fig


def plot_stability(res, title="Error deviation of the plane over time (thesis fig. 38)") -> Figure:
    fig, (ax,) = _fig()
    t = res.column("t_s") / 60.0
    ax.plot(t, res.column("dev_rms") * 1e3, "o-", ms=3, label="RMS deviation from first scan")
    ax.plot(t, res.column("dev_mean") * 1e3, "--", label="mean deviation (drift)")
    err = res.column("error_rms")
    if np.isfinite(err).all():
        ax.plot(t, err * 1e3, "s-", ms=3, label="RMS error vs expected plane")
    ax.set_xlabel("time (min)")
    ax.set_ylabel("µm")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def plot_xy_grid(res, title="Lateral error from the circle grid") -> Figure:
    fig, (ax,) = _fig()
    z = np.array([p.offset_mm for p in res.positions])
    for i, axn in enumerate("xyz"):
        ax.plot(z, [p.rms[i] * 1e3 for p in res.positions], "o-", ms=3, label=f"RMS {axn}")
    ax.set_xlabel("grid position z (mm)")
    ax.set_ylabel("RMS error (µm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def plot_xyz_compensation(rows: dict, title="Overall XYZ compensation (thesis Table 11)") -> Figure:
    """``rows``: ``{label: axis_improvement dict}``."""
    fig, (ax,) = _fig()
    labels = list(rows)
    x = np.arange(3)
    w = 0.8 / (len(labels) + 1)
    first = rows[labels[0]]
    ax.bar(x, first["rms_before"] * 1e3, w, label="uncompensated")
    for k, lab in enumerate(labels):
        ax.bar(x + (k + 1) * w, rows[lab]["rms_after"] * 1e3, w, label=f"{lab} compensated")
    ax.set_xticks(x + w * len(labels) / 2, ["x", "y", "z"])
    ax.set_ylabel("RMS error (µm)")
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    return fig


def plot_phase_lut(lut, profiles: dict | None = None, title="Phase-error LUT (thesis 4.3.1)"
                   ) -> Figure:
    """Error tables (left) and optional centre-row height profiles before/after (right)."""
    fig, axs = _fig(10, 4, 1, 2 if profiles else 1)
    ax = axs[0]
    for name, c in lut.channels.items():
        ph = (np.arange(c.nbins) + 0.5) / c.nbins * 360
        ax.plot(ph, c.error * c.period, label=f"{name} (period {c.period:.4g} px)")
    ax.set_xlabel("measured phase (deg)")
    ax.set_ylabel("coordinate error (projector px)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    if profiles:
        ax2 = axs[1]
        for lab, prof in profiles.items():
            ax2.plot(prof * 1e3, lw=1, label=lab)
        ax2.set_xlabel("camera column (centre row)")
        ax2.set_ylabel("deviation from plane (µm)")
        ax2.set_title("Centre-row section (thesis fig. 43c)")
        ax2.grid(alpha=0.3)
        ax2.legend()
    return fig


def plot_angle(rows, title="Block height error vs fringe angle (thesis Table 6)") -> Figure:
    fig, (ax,) = _fig()
    names = [r["label"] for r in rows]
    ax.bar(names, [r["error_pct"] for r in rows], yerr=None, color=["C0", "C2", "C3"][:len(rows)])
    for i, r in enumerate(rows):
        ax.text(i, r["error_pct"], f"{r['error_pct']:.2f} %\n{r['angle_deg']:.1f}°",
                ha="center", va="bottom", fontsize=8)
    ax.set_ylabel("height error (%)")
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    return fig


def plot_acceptance(result, quantity: str) -> Figure:
    fig, (ax,) = _fig(7, 3.2)
    rows = [r for r in result.rows if r.quantity == quantity]
    x = [r.position for r in rows]
    v = [r.value * 1e3 for r in rows]
    lim = rows[0].limit * 1e3 if rows else 0
    ax.bar(x, v, color=["C2" if r.passed else "C3" for r in rows])
    ax.axhline(lim, color="k", ls="--", lw=1, label=f"MPE {lim:.4g} µm")
    if quantity in ("PS", "SD"):
        ax.axhline(-lim, color="k", ls="--", lw=1)
        ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("position")
    ax.set_ylabel(f"{quantity} (µm)")
    ax.set_xticks(x)
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    return fig
