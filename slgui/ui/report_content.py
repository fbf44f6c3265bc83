"""The measurement report of the GUI (Qt-free): rig, calibration figures, scan settings, a
3D snapshot, maps, plots and tables of one :class:`~slgui.ui.measurement.Measurement`,
assembled with :class:`slgui.io.report.Report` (HTML and PDF)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..io.report import Report
from .cloud_data import SectionProfile

__all__ = ["build_report", "rig_table", "error_stats"]


def _lens_rows(name: str, lens) -> list:
    k1, k2, p1, p2, k3 = (list(np.ravel(lens.dist)) + [0.0] * 5)[:5]
    return [name, f"{lens.width} x {lens.height}", lens.fx, lens.fy, lens.cx, lens.cy,
            f"{k1:.4g}, {k2:.4g}, {p1:.4g}, {p2:.4g}, {k3:.4g}"]


def rig_table(rig) -> tuple[list[str], list[list]]:
    return (["lens", "pixels", "fx (px)", "fy (px)", "cx (px)", "cy (px)", "k1, k2, p1, p2, k3"],
            [_lens_rows("camera", rig.camera), _lens_rows("projector", rig.projector)])


def _geometry_figure(rig, cloud_pts: np.ndarray | None) -> Figure:
    """Top (x-z) and side (y-z) views: camera at the origin, projector centre, the part."""
    fig = Figure(figsize=(7.0, 3.2))
    C = np.zeros(3)
    Pc = np.asarray(rig.projector_center, float)
    for k, (ax_i, name) in enumerate(((0, "x"), (1, "y"))):
        ax = fig.add_subplot(1, 2, k + 1)
        if cloud_pts is not None and len(cloud_pts):
            ax.scatter(cloud_pts[:, ax_i], cloud_pts[:, 2], s=0.5, c="#7f8a96", label="scan")
            c = cloud_pts.mean(axis=0)
            for o, col in ((C, "#1f5f99"), (Pc, "#b3261e")):
                ax.plot([o[ax_i], c[ax_i]], [o[2], c[2]], color=col, lw=0.8, ls="--")
        ax.plot(C[ax_i], C[2], "s", color="#1f5f99", label="camera")
        ax.plot(Pc[ax_i], Pc[2], "^", color="#b3261e", label="projector")
        ax.set_xlabel(f"{name} (mm)")
        ax.set_ylabel("z (mm)")
        ax.invert_yaxis()
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def _distortion_figure(lens, title: str) -> Figure:
    """Magnitude of the lens distortion (px) over the image: distance between each pixel
    and where its ray would land on an ideal (distortion-free) sensor (OpenCV model)."""
    h, w = lens.height, lens.width
    gx = np.linspace(0, w - 1, 48)
    gy = np.linspace(0, h - 1, 36)
    U, V = np.meshgrid(gx, gy)
    x, y = lens.undistort_pixels(U.ravel(), V.ravel())          # ideal normalised rays
    uu, vv = lens.normalized_to_pixels(x, y)                    # where they land without distortion
    mag = np.hypot(U.ravel() - uu, V.ravel() - vv).reshape(U.shape)
    fig = Figure(figsize=(3.6, 3.0))
    ax = fig.add_subplot(1, 1, 1)
    cs = ax.contourf(U, V, mag, levels=12, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="distortion (px)")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.invert_yaxis()
    ax.set_aspect("equal")
    fig.tight_layout()
    return fig


def _per_view_figure(poses: list[dict]) -> Figure | None:
    names = [str(p.get("name", i)) for i, p in enumerate(poses)]
    cam = [p.get("camera_rms_px") for p in poses]
    prj = [p.get("projector_rms_px") for p in poses]
    if not any(isinstance(v, (int, float)) for v in cam + prj):
        return None
    x = np.arange(len(names))
    fig = Figure(figsize=(7.0, 2.6))
    ax = fig.add_subplot(1, 1, 1)
    f = lambda vs: [v if isinstance(v, (int, float)) else np.nan for v in vs]  # noqa: E731
    ax.bar(x - 0.2, f(cam), 0.4, label="camera", color="#1f5f99")
    ax.bar(x + 0.2, f(prj), 0.4, label="projector", color="#b3261e")
    ax.set_xticks(x, names, rotation=45, fontsize=7, ha="right")
    ax.set_ylabel("reprojection RMS (px)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def _histogram(values: np.ndarray, xlabel: str, color: str) -> Figure:
    fig = Figure(figsize=(6.0, 2.6))
    ax = fig.add_subplot(1, 1, 1)
    v = values[np.isfinite(values)]
    ax.hist(v, bins=80, color=color)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("points")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _section_figure(prof: SectionProfile) -> Figure:
    fig = Figure(figsize=(6.5, 2.6))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(prof.distance, prof.height, color="#1f5f99", lw=1.2)
    ax.set_xlabel("distance along section (mm)")
    ax.set_ylabel(f"{prof.quantity} (mm)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def error_stats(err: np.ndarray) -> dict:
    e = err[np.isfinite(err)].astype(np.float64)
    if e.size == 0:
        raise ValueError("no finite deviations")
    return {"points": int(e.size), "mean (mm)": e.mean(), "std (mm)": e.std(),
            "RMS (mm)": float(np.sqrt(np.mean(e * e))),
            "95 % |error| (mm)": float(np.percentile(np.abs(e), 95)),
            "max |error| (mm)": float(np.abs(e).max())}


def build_report(m, snapshot: np.ndarray | None = None, section: SectionProfile | None = None,
                 picks: list | None = None, title: str = "Structured-light measurement") -> Report:
    """The report of measurement ``m``; ``snapshot`` is an RGB image of the 3D view."""
    d = m.cloud
    rep = Report(title, subtitle=f"{m.source} · {m.created}",
                 meta={"rig profile": m.profile or "-", "points": d.count})
    rows, cols = np.nonzero(d.valid)
    step = max(1, len(rows) // 200_000)
    rows, cols = rows[::step], cols[::step]

    s = rep.section("Summary")
    s.kv(d.stats())
    if snapshot is not None:
        s.image(np.asarray(snapshot), "3D view of the point cloud (camera frame, mm)")

    if m.rig is not None:
        r = rep.section("Rig and calibration")
        hdr, tab = rig_table(m.rig)
        r.table(hdr, tab, title="Lenses (OpenCV model)")
        T = np.ravel(m.rig.T)
        r.kv({"baseline (mm)": m.rig.baseline_mm, "T (mm)": ", ".join(f"{t:.3f}" for t in T),
              "projector centre (mm)": ", ".join(f"{c:.3f}" for c in m.rig.projector_center)},
             title="Extrinsics (X_proj = R X_cam + T)")
        cal = (m.rig.extra or {}).get("calibration") or {}
        if cal:
            r.kv({k: cal.get(k) for k in ("date", "method", "n_poses", "camera_rms_px",
                                          "projector_rms_px", "stereo_rms_px", "tilt_range_deg")
                  if k in cal}, title="Calibration")
            fig = _per_view_figure(cal.get("poses") or [])
            if fig is not None:
                r.figure(fig, "Reprojection error per calibration pose")
        r.figure(_geometry_figure(m.rig, d.points[rows, cols][::10]),
                 "Triangulation geometry: camera, projector and the scanned part")
        if m.rig.camera.has_distortion or m.rig.projector.has_distortion:
            r.figure(_distortion_figure(m.rig.camera, "camera lens distortion"),
                     "Camera lens distortion over the image")

    st = rep.section("Scan settings")
    settings = {k: v for k, v in m.settings.items() if not isinstance(v, dict)}
    st.kv(settings)
    proc = m.settings.get("processing")
    if isinstance(proc, dict):
        st.kv(proc, title="Processing")
    if m.patterns is not None:
        st.kv({"preset": m.patterns.preset, "description": m.patterns.description,
               "frames": len(m.patterns.frames),
               "projector (px)": f"{m.patterns.width} x {m.patterns.height}"}, title="Pattern set")

    mp = rep.section("Maps")
    z = np.where(d.valid, d.points[..., 2], np.nan)
    mp.image(z, "Depth map", cmap="viridis", colorbar="z (mm)")
    mp.image(np.asarray(m.scan.corr.modulation, np.float32), "Fringe modulation",
             cmap="inferno", colorbar="modulation (DN)")

    pl = rep.section("Plots and tables")
    h = d.scalars("height", rows, cols)
    pl.figure(_histogram(h, "height above base plane (mm)", "#1f5f99"), "Height distribution")
    if section is not None and np.isfinite(section.height).any():
        pl.figure(_section_figure(section), f"Section profile ({section.length:.3f} mm)")
    if d.reference is not None:
        err = d.scalars("error", rows, cols)
        try:
            pl.kv({**d.reference.describe(), **error_stats(err)}, title="Error against the reference")
            pl.figure(_histogram(err, "error (mm)", "#b3261e"), "Error distribution")
        except ValueError:
            pl.text("The reference gives no finite deviations for this scan.")
    if picks:
        pl.table(["#", "x (mm)", "y (mm)", "z (mm)"],
                 [[i + 1, *map(float, p)] for i, p in enumerate(picks)], title="Picked points")
    return rep
