"""Triangulation configuration calculator: thesis Table 1 inputs -> Table 2 outputs.

Eqs 8-16 (:func:`slgui.core.design.configure`). Inputs the extracted thesis text lost are
marked † (reconstructed so the equations give the Table 2 values the text keeps); outputs
the text keeps are compared with it, green when they agree to the printed precision.
"""
from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (QAbstractItemView, QGroupBox, QHBoxLayout,
                               QHeaderView, QLabel, QTableWidget, QTableWidgetItem, QVBoxLayout,
                               QWidget)

from ...core.design import (THESIS_TABLE1, THESIS_TABLE1_PROVENANCE, THESIS_TABLE2, LayoutInputs,
                            Optics, configure)
from .common import SPACING, Banner, button, dspin, form, ispin

__all__ = ["TriangulationView", "OUTPUT_ROWS"]

#: (key, label, equation, unit, thesis key or None, tolerance)
OUTPUT_ROWS = (
    ("wd", "working distance", "12 / 13", "mm", None, None),
    ("dn", "near limit DN", "14", "mm", None, None),
    ("df", "far limit DF", "15", "mm", None, None),
    ("dof", "depth of field", "14-15", "mm", "dof", 0.05),
    ("fov_h", "field of view, horizontal", "16", "mm", "fov_h", 1.0),
    ("fov_v", "field of view, vertical", "16", "mm", "fov_v", 1.0),
)
_OK, _BAD = QColor("#dff3e6"), QColor("#fbe3e0")


def _item(text: str, align_right: bool = True, tip: str = "") -> QTableWidgetItem:
    it = QTableWidgetItem(text)
    if align_right:
        it.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    if tip:
        it.setToolTip(tip)
    return it


def _thesis(device: str, key: str):
    t = THESIS_TABLE2
    if key == "dof":
        return t.get(f"{device}_dof")
    fov = t.get(f"{device}_fov")
    if fov is None:
        return None
    return fov[0] if key == "fov_h" else fov[1]


class TriangulationView(QWidget):
    """Interactive eqs 8-16; ``configured(Configuration)`` after every valid change."""

    configured = Signal(object)

    def __init__(self, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.banner = banner
        self.config = None
        prov = THESIS_TABLE1_PROVENANCE

        def mark(key: str, label: str) -> QLabel:
            rec = prov.get(key, "thesis").startswith("reconstructed")
            lab = QLabel(f"{label} †" if rec else label)
            lab.setToolTip("reconstructed: the extracted thesis text lost this Table 1 value; "
                           "chosen so eqs 8-16 give the Table 2 outputs" if rec else
                           f"thesis Table 1 ({prov.get(key, 'thesis')})")
            return lab

        lay_box = QGroupBox("Layout (Table 1)")
        f = form(lay_box)
        t1 = THESIS_TABLE1
        self.zp = dspin(t1.zp_mm, 1.0, 1e5, 1.0, "mm", 1, "Zp: system distance to the part")
        self.w = dspin(t1.width_mm, -1e5, 1e5, 1.0, "mm", 1, "W: camera-projector width")
        self.h = dspin(t1.height_mm, -1e5, 1e5, 1.0, "mm", 1, "H: camera-projector height")
        self.l = dspin(t1.length_mm, -1e5, 1e5, 1.0, "mm", 1, "L: camera-projector length")
        self.alpha = dspin(t1.alpha_deg, 0.1, 179.9, 0.1, "°", 2, "α: camera horizontal tilt")
        self.beta = dspin(t1.beta_deg, -89.9, 89.9, 0.1, "°", 2, "β: projector vertical tilt")
        for key, lab, wd in (("zp_mm", "Zp", self.zp), ("width_mm", "W", self.w),
                             ("height_mm", "H", self.h), ("length_mm", "L", self.l),
                             ("alpha_deg", "α (camera tilt)", self.alpha),
                             ("beta_deg", "β (projector tilt)", self.beta)):
            f.addRow(mark(key, lab), wd)
        self.optics = {}
        boxes = []
        for dev, o in (("camera", t1.camera), ("projector", t1.projector)):
            box = QGroupBox(f"{dev.capitalize()} optics")
            fo = form(box)
            ws = {"focal": dspin(o.focal_mm, 0.1, 1e4, 0.5, "mm", 2, f"{dev} lens focal length f"),
                  "aperture": dspin(o.aperture, 0.5, 128.0, 0.1, "", 2,
                                    f"{dev} aperture (f-number AF)"),
                  "pixel": dspin(o.pixel_mm * 1e3, 0.1, 1000.0, 0.1, "µm", 2,
                                 f"{dev} pixel pitch (circle of confusion CoC)"),
                  "ph": ispin(o.pixels_h, 1, 100000, 1, "px", f"{dev} horizontal resolution"),
                  "pv": ispin(o.pixels_v, 1, 100000, 1, "px", f"{dev} vertical resolution")}
            ws["aperture"].setPrefix("f/")
            for key, lab, w in (("focal_mm", "Focal length", ws["focal"]),
                                ("aperture", "Aperture", ws["aperture"]),
                                ("pixel_mm", "Pixel pitch", ws["pixel"]),
                                ("pixels", "Pixels horizontal", ws["ph"]),
                                ("pixels", "Pixels vertical", ws["pv"])):
                fo.addRow(mark(f"{dev}.{key}", lab), w)
            self.optics[dev] = ws
            boxes.append(box)
        self.reset_button = button("Thesis Table 1", "Reset every input to the thesis values",
                                   "Ctrl+Shift+T", self.reset)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(lay_box)
        for b in boxes:
            left.addWidget(b)
        left.addWidget(self.reset_button)
        left.addStretch(1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(340)

        self.layout_table = QTableWidget(5, 3)
        self.layout_table.setHorizontalHeaderLabels(["quantity", "eq.", "value"])
        self.table = QTableWidget(len(OUTPUT_ROWS), 5)
        self.table.setHorizontalHeaderLabels(["quantity", "eq.", "camera", "projector",
                                              "thesis Table 2 (cam / proj)"])
        for t in (self.layout_table, self.table):
            t.verticalHeader().setVisible(False)
            t.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
            t.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
            hh = t.horizontalHeader()
            hh.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
            hh.setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.volume = QLabel()
        self.volume.setWordWrap(True)
        self.volume.setTextFormat(Qt.TextFormat.RichText)
        right = QVBoxLayout()
        right.setSpacing(SPACING)
        right.addWidget(QLabel("<b>Layout</b> (eqs 8-11)"))
        right.addWidget(self.layout_table)
        right.addWidget(QLabel("<b>Components</b> (eqs 12-16; green: agrees with the thesis "
                               "to its printed precision)"))
        right.addWidget(self.table)
        right.addWidget(self.volume)
        right.addStretch(1)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(SPACING)
        lay.addWidget(lw)
        lay.addLayout(right, 1)
        for w in self._inputs():
            w.valueChanged.connect(self.recompute)
        self.recompute()
        for t in (self.layout_table, self.table):
            t.resizeColumnsToContents()
            h = t.horizontalHeader().height() + sum(t.rowHeight(r) for r in range(t.rowCount()))
            t.setFixedHeight(h + 2 * t.frameWidth() + 2)

    def _inputs(self) -> list:
        ws = [self.zp, self.w, self.h, self.l, self.alpha, self.beta]
        for d in self.optics.values():
            ws += list(d.values())
        return ws

    def inputs(self) -> LayoutInputs:
        def optics(d):
            return Optics(focal_mm=d["focal"].value(), aperture=d["aperture"].value(),
                          pixel_mm=d["pixel"].value() * 1e-3, pixels_h=d["ph"].value(),
                          pixels_v=d["pv"].value())
        return replace(THESIS_TABLE1, zp_mm=self.zp.value(), width_mm=self.w.value(),
                       height_mm=self.h.value(), length_mm=self.l.value(),
                       alpha_deg=self.alpha.value(), beta_deg=self.beta.value(),
                       camera=optics(self.optics["camera"]),
                       projector=optics(self.optics["projector"]))

    def reset(self) -> None:
        t1 = THESIS_TABLE1
        vals = [(self.zp, t1.zp_mm), (self.w, t1.width_mm), (self.h, t1.height_mm),
                (self.l, t1.length_mm), (self.alpha, t1.alpha_deg), (self.beta, t1.beta_deg)]
        for dev, o in (("camera", t1.camera), ("projector", t1.projector)):
            d = self.optics[dev]
            vals += [(d["focal"], o.focal_mm), (d["aperture"], o.aperture),
                     (d["pixel"], o.pixel_mm * 1e3), (d["ph"], o.pixels_h), (d["pv"], o.pixels_v)]
        for w, v in vals:
            w.blockSignals(True)
            w.setValue(v)
            w.blockSignals(False)
        self.recompute()

    def recompute(self, *_a) -> None:
        try:
            c = configure(self.inputs())
        except ValueError as e:
            self.banner.error(f"triangulation configuration: {e}")
            self.table.setEnabled(False)
            self.layout_table.setEnabled(False)
            return
        self.table.setEnabled(True)
        self.layout_table.setEnabled(True)
        self.config = c
        rows = (("camera projection M", "8", f"{c.M_mm:.1f} mm"),
                ("projector projection P", "9", f"{c.P_mm:.1f} mm"),
                ("projector horizontal tilt τ", "10", f"{c.tau_deg:.2f} °"),
                ("camera vertical tilt γ", "11", f"{c.gamma_deg:.2f} °"),
                ("working distances Wdc / Wdp", "13 / 12",
                 f"{c.camera.working_distance_mm:.1f} / {c.projector.working_distance_mm:.1f} mm"))
        for r, (a, b, v) in enumerate(rows):
            self.layout_table.setItem(r, 0, _item(a, False))
            self.layout_table.setItem(r, 1, _item(b, False))
            self.layout_table.setItem(r, 2, _item(v))
        n_match = n_cmp = 0
        for r, (key, label, eq, unit, tkey, tol) in enumerate(OUTPUT_ROWS):
            self.table.setItem(r, 0, _item(label, False))
            self.table.setItem(r, 1, _item(eq, False))
            thesis = []
            for col, dev in ((2, "camera"), (3, "projector")):
                comp = getattr(c, dev)
                val = {"wd": comp.working_distance_mm, "dn": comp.near_limit_mm,
                       "df": comp.far_limit_mm, "dof": comp.dof_mm, "fov_h": comp.fov_h_mm,
                       "fov_v": comp.fov_v_mm}[key]
                it = _item(f"{val:.1f} {unit}")
                ref = _thesis(dev, tkey) if tkey else None
                if ref is not None:
                    ok = abs(val - ref) <= tol
                    n_cmp += 1
                    n_match += ok
                    it.setBackground(QBrush(_OK if ok else _BAD))
                    it.setToolTip(f"thesis Table 2: {ref:g} {unit} (Δ {val - ref:+.2f} {unit})")
                    thesis.append(f"{ref:g}")
                else:
                    thesis.append("—")
                self.table.setItem(r, col, it)
            self.table.setItem(r, 4, _item(" / ".join(thesis) + (f" {unit}" if tkey else "")))
        vx, vy, vz = c.volume_mm
        self.volume.setText(f"Measurement volume (overlap, first order): <b>{vx:.0f} × {vy:.0f} × "
                            f"{vz:.1f} mm</b> &nbsp;·&nbsp; Table 2 agreement: <b>{n_match} of "
                            f"{n_cmp}</b> values")
        self.matches = (n_match, n_cmp)
        if self.banner.kind == "error" and self.banner.text().startswith("triangulation"):
            self.banner.clear()
        self.configured.emit(c)
