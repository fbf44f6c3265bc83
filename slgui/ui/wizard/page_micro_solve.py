"""Micro: solve the microscope model -- DLT initial estimate (eqs 45-48) refined jointly
for camera and projector by Levenberg-Marquardt (eq. 49), stage axis free (thesis 5.4.2).

The catalogue figures of each device (pixel size, objective focal length) seed the model.
On a twin rig they are prefilled from the twin's optics (at the reduced resolution the
pixel footprint grows with the down-scaling).
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QGroupBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from ...core.micro import DeviceSpec, calibrate_micro
from ..diagnostics.common import COLORS, SPACING, button, dspin, form, install_shortcuts, plot
from .page_base import WizardPage
from .pages import Page
from .twin_board import twin_kind

__all__ = ["MicroSolvePage", "catalogue_specs"]


def catalogue_specs(bridge) -> dict:
    """Prefill values: camera/projector pixel size (µm) and objective f_m (mm)."""
    out = {"cam_px": 5.5, "cam_f": 10.0, "proj_px": 10.8, "proj_f": 10.0}
    rig = bridge.rig
    mic = (rig.extra.get("microscope") or {}) if rig is not None else {}
    cam, proj = mic.get("camera", {}), mic.get("projector", {})
    out.update(cam_px=1000 * cam.get("pixel_mm", 0.0055), cam_f=cam.get("f_m", 10.0),
               proj_px=1000 * proj.get("pixel_mm", 0.0108), proj_f=proj.get("f_m", 10.0))
    if twin_kind(bridge) == "micro":
        from ...sim.profiles import MICRO

        devs = bridge.devices
        h, w = devs.camera.sensor_shape
        pw, _ph = devs.projector.resolution
        out["cam_px"] *= MICRO["cam_size"][0] / w
        out["proj_px"] *= MICRO["proj_size"][0] / pw
    return out


class MicroSolvePage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Solve the microscope model",
                         "Closed-form DLT estimate of each device from the reference table, "
                         "then the joint LM refinement of eq. 49.")
        self.boxes = {}
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        for dev, px_tip in (("camera", "Camera sensor pixel pitch"),
                            ("projector", "DMD mirror pitch")):
            box = QGroupBox(f"{dev.capitalize()} (catalogue)")
            f = form(box)
            px = dspin(5.5, 0.01, 1000.0, 0.1, "µm", 3, px_tip)
            fm = dspin(10.0, 0.1, 1000.0, 0.5, "mm", 2, f"{dev} objective focal length f_m")
            f.addRow("Pixel pitch", px)
            f.addRow("Objective f_m", fm)
            self.boxes[dev] = (px, fm)
            left.addWidget(box)
        self.refine_axis = QCheckBox("Refine the stage axis")
        self.refine_axis.setChecked(True)
        self.refine_axis.setToolTip("Estimate the stage direction instead of assuming it")
        self.refine_k1 = QCheckBox("Refine radial distortion k1")
        self.refine_k1.setChecked(True)
        left.addWidget(self.refine_axis)
        left.addWidget(self.refine_k1)
        self.solve_button = button("Solve", "DLT + joint LM refinement", "F8", self.solve)
        self.solve_button.setMinimumHeight(34)
        left.addWidget(self.solve_button)
        self.summary = QLabel("Not solved yet.")
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        left.addWidget(self.summary, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(380)
        self.resid = plot("Reprojection residuals", "u", "px", "v", "px")
        self.resid.setToolTip("Residual vectors of the reference points after the refinement")
        pi = self.resid.getPlotItem()
        pi.setAspectLocked(True)
        self._cam = pg.ScatterPlotItem(size=5, pen=None, brush=pg.mkBrush(COLORS["data"]),
                                       name="camera")
        self._prj = pg.ScatterPlotItem(size=5, pen=None, brush=pg.mkBrush(COLORS["fit"]),
                                       name="projector")
        pi.addItem(self._cam)
        pi.addItem(self._prj)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addWidget(lw)
        row.addWidget(self.resid, 1)
        self.body.addLayout(row, 1)
        self.run.hide()
        install_shortcuts(self)

    def initializePage(self) -> None:   # noqa: N802
        v = catalogue_specs(self.bridge)
        self.boxes["camera"][0].setValue(v["cam_px"])
        self.boxes["camera"][1].setValue(v["cam_f"])
        self.boxes["projector"][0].setValue(v["proj_px"])
        self.boxes["projector"][1].setValue(v["proj_f"])
        if self.state.micro is None and self.state.reference is not None:
            self.solve()
        self.sync()

    def sync(self) -> None:
        self.solve_button.setEnabled(self.state.reference is not None and not self.busy)

    def specs(self) -> tuple[DeviceSpec, DeviceSpec]:
        devs = self.bridge.devices
        h, w = devs.camera.sensor_shape
        pw, ph = devs.projector.resolution
        (cpx, cf), (ppx, pf) = self.boxes["camera"], self.boxes["projector"]
        return (DeviceSpec(int(w), int(h), cpx.value() * 1e-3, cf.value()),
                DeviceSpec(int(pw), int(ph), ppx.value() * 1e-3, pf.value()))

    def solve(self) -> bool:
        vol = self.state.reference
        if vol is None:
            self.banner.error("no reference table: run the dot-grid sweep first")
            return False
        try:
            cam, prj = self.specs()
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self.banner.note(f"solving from {vol.table.n} reference points ...")
        self.submit(calibrate_micro, vol.table, cam, prj, refine_axis=self.refine_axis.isChecked(),
                    refine_k1=self.refine_k1.isChecked(), done=self._solved,
                    failed=lambda m: self.banner.error(f"microscope calibration failed: {m}"))
        return True

    def _solved(self, cal) -> None:
        self.state.micro = cal
        self.state.verify = None
        j = cal.joint
        c, p = cal.camera, cal.projector
        rows = [("", "camera", "projector"),
                ("magnification M", f"{c.M:.3f} ×", f"{p.M:.3f} ×"),
                ("object distance d", f"{c.d:.4f} mm", f"{p.d:.4f} mm"),
                ("tube length", f"{c.d_tube:.1f} mm", f"{p.d_tube:.1f} mm"),
                ("principal point", f"{c.u0:.1f}, {c.v0:.1f} px", f"{p.u0:.1f}, {p.v0:.1f} px"),
                ("k1", f"{c.k1:.2e}", f"{p.k1:.2e}"), ("scale sx", f"{c.sx:.5f}", f"{p.sx:.5f}"),
                ("RMS (DLT → LM)", f"{j.initial_rms[0]:.3f} → <b>{cal.camera_rms:.3f}</b> px",
                 f"{j.initial_rms[1]:.3f} → <b>{cal.projector_rms:.3f}</b> px")]
        html = "".join("<tr>" + "".join(f"<td style='padding-right:8px'>{v}</td>" for v in r)
                       + "</tr>" for r in rows)
        ax = ", ".join(f"{v:.4f}" for v in cal.stage_axis)
        self.summary.setText(f"<b>{cal.n_points}</b> reference points on <b>{cal.n_planes}</b> "
                             f"planes<table>{html}</table>stage axis (grid frame): {ax}")
        for item, key in ((self._cam, "camera_residuals"), (self._prj, "projector_residuals")):
            r = getattr(j, key, None)
            if r is not None:
                r = np.asarray(r).reshape(-1, 2)
                item.setData(r[:, 0], r[:, 1])
        self.banner.ok(f"microscope model: RMS camera {cal.camera_rms:.3f} px, projector "
                       f"{cal.projector_rms:.3f} px over {cal.n_points} points")
        self._changed()

    def ready(self) -> bool:
        return self.state.micro is not None

    def nextId(self) -> int:   # noqa: N802
        return Page.MICRO_VERIFY
