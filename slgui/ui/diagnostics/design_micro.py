"""Microscope optics calculator: eqs 27 (projector de-magnification), 32 (diffraction
CoC), 33 (camera magnification) and 34 (reverse-lens de-magnification), thesis ch. 5.

Each result shows the thesis figure next to it (defaults are the thesis inputs).
"""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGridLayout, QGroupBox, QLabel, QWidget

from ...core.design import (camera_magnification, circle_of_confusion,
                            projector_demagnification, reverse_lens_back_focal,
                            reverse_lens_demagnification)
from .common import SPACING, Banner, button, dspin, form, ispin

__all__ = ["MicroscopeView", "THESIS_MICRO"]

#: thesis ch. 5 inputs and the outputs it reports
THESIS_MICRO = {"part_h": 0.5, "part_v": 0.5, "dmd_h": 1024, "dmd_v": 768, "pitch_um": 10.8,
                "wavelength_nm": 450.0, "na": 0.42, "cam_pixel_um": 5.5, "nyquist": 2.0,
                "front_mm": 45.0, "back_mm": 28.0, "target_m": 2.0,
                "out": {"m_p": 16.6, "label_um": 0.65, "coc_um": 0.536, "m_c": 20.5,
                        "m_rev": 1.6, "f_b": 22.5}}


def _out() -> QLabel:
    lab = QLabel()
    lab.setTextFormat(Qt.TextFormat.RichText)
    lab.setWordWrap(True)
    lab.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    return lab


def _thesis(v) -> str:
    return f" <span style='color:#777'>(thesis {v:g})</span>"


class MicroscopeView(QWidget):
    """Four small calculators; every change recomputes at once."""

    def __init__(self, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.banner = banner
        t = THESIS_MICRO
        self.results: dict = {}

        b27 = QGroupBox("Eq. 27 — projector de-magnification")
        f = form(b27)
        self.part_h = dspin(t["part_h"], 0.001, 1000.0, 0.05, "mm", 3, "Part width to light")
        self.part_v = dspin(t["part_v"], 0.001, 1000.0, 0.05, "mm", 3, "Part height to light")
        self.dmd_h = ispin(t["dmd_h"], 1, 100000, 1, "px", "DMD columns")
        self.dmd_v = ispin(t["dmd_v"], 1, 100000, 1, "px", "DMD rows")
        self.pitch = dspin(t["pitch_um"], 0.1, 1000.0, 0.1, "µm", 2, "DMD mirror pitch")
        for lab, w in (("Part width", self.part_h), ("Part height", self.part_v),
                       ("DMD columns", self.dmd_h), ("DMD rows", self.dmd_v),
                       ("DMD pitch", self.pitch)):
            f.addRow(lab, w)
        self.out27 = _out()
        f.addRow(self.out27)

        b32 = QGroupBox("Eqs. 32-33 — resolution and camera magnification")
        f = form(b32)
        self.wavelength = dspin(t["wavelength_nm"], 100.0, 2000.0, 10.0, "nm", 1,
                                "Illumination wavelength λ")
        self.na = dspin(t["na"], 0.01, 1.49, 0.01, "", 3, "Objective numerical aperture NA")
        self.cam_pixel = dspin(t["cam_pixel_um"], 0.1, 100.0, 0.1, "µm", 2, "Camera pixel pitch")
        self.nyquist = dspin(t["nyquist"], 1.0, 10.0, 0.5, "px/CoC", 1,
                             "Camera pixels across the smallest feature (Nyquist: 2)")
        for lab, w in (("Wavelength", self.wavelength), ("NA", self.na),
                       ("Camera pixel", self.cam_pixel), ("Sampling", self.nyquist)):
            f.addRow(lab, w)
        self.out32 = _out()
        f.addRow(self.out32)

        b34 = QGroupBox("Eq. 34 — reverse-lens de-magnification")
        f = form(b34)
        self.front = dspin(t["front_mm"], 1.0, 1000.0, 1.0, "mm", 1, "Front (tilt-shift) lens f_F")
        self.back = dspin(t["back_mm"], 1.0, 1000.0, 1.0, "mm", 1, "Reversed back lens f_B")
        self.target = dspin(t["target_m"], 0.01, 100.0, 0.1, "×", 2,
                            "Wanted de-magnification: the back lens it needs")
        for lab, w in (("Front lens", self.front), ("Back lens", self.back),
                       ("Wanted m", self.target)):
            f.addRow(lab, w)
        self.out34 = _out()
        f.addRow(self.out34)

        self.reset_button = button("Thesis values", "Reset the inputs to thesis chapter 5",
                                   "Ctrl+Shift+M", self.reset)
        g = QGridLayout(self)
        g.setContentsMargins(0, 0, 0, 0)
        g.setSpacing(SPACING)
        for c, b in enumerate((b27, b32, b34)):
            b.setMinimumWidth(300)
            g.addWidget(b, 0, c, Qt.AlignmentFlag.AlignTop)
        g.addWidget(self.reset_button, 1, 0, Qt.AlignmentFlag.AlignLeft)
        g.setRowStretch(2, 1)
        g.setColumnStretch(3, 1)
        for w in self._inputs():
            w.valueChanged.connect(self.recompute)
        self.recompute()

    def _inputs(self) -> list:
        return [self.part_h, self.part_v, self.dmd_h, self.dmd_v, self.pitch, self.wavelength,
                self.na, self.cam_pixel, self.nyquist, self.front, self.back, self.target]

    def reset(self) -> None:
        t = THESIS_MICRO
        pairs = ((self.part_h, "part_h"), (self.part_v, "part_v"), (self.dmd_h, "dmd_h"),
                 (self.dmd_v, "dmd_v"), (self.pitch, "pitch_um"),
                 (self.wavelength, "wavelength_nm"), (self.na, "na"),
                 (self.cam_pixel, "cam_pixel_um"), (self.nyquist, "nyquist"),
                 (self.front, "front_mm"), (self.back, "back_mm"), (self.target, "target_m"))
        for w, k in pairs:
            w.blockSignals(True)
            w.setValue(t[k])
            w.blockSignals(False)
        self.recompute()

    def recompute(self, *_a) -> None:
        th = THESIS_MICRO["out"]
        try:
            d = projector_demagnification(self.part_h.value(), self.part_v.value(),
                                          self.dmd_h.value(), self.dmd_v.value(),
                                          self.pitch.value() * 1e-3)
            coc = circle_of_confusion(self.wavelength.value() * 1e-6, self.na.value())
            m_c = camera_magnification(self.cam_pixel.value() * 1e-3, coc, self.nyquist.value())
            m_rev = reverse_lens_demagnification(self.front.value(), self.back.value())
            f_b = reverse_lens_back_focal(self.front.value(), self.target.value())
        except ValueError as e:
            self.banner.error(f"microscope optics: {e}")
            return
        self.results = {"m_p": d.factor, "label_um": d.labelling_pixel_mm * 1e3,
                        "coc_um": coc * 1e3, "m_c": m_c, "m_rev": m_rev, "f_b": f_b,
                        "axis": d.limiting_axis}
        axis = "rows" if d.limiting_axis == "v" else "columns"
        self.out27.setText(
            f"m<sub>p</sub> = <b>{d.factor:.1f} ×</b>{_thesis(th['m_p'])} (limited by the DMD "
            f"{axis})<br>labelling pixel <b>{d.labelling_pixel_mm * 1e3:.3f} µm</b>"
            f"{_thesis(th['label_um'])}<br>projected image {d.projected_mm[0]:.3f} × "
            f"{d.projected_mm[1]:.3f} mm")
        self.out32.setText(
            f"CoC = λ / 2NA = <b>{coc * 1e3:.3f} µm</b>{_thesis(th['coc_um'])}<br>"
            f"camera magnification m<sub>c</sub> = <b>{m_c:.1f} ×</b>{_thesis(th['m_c'])}")
        self.out34.setText(
            f"m = f<sub>F</sub> / f<sub>B</sub> = <b>{m_rev:.2f} ×</b>{_thesis(th['m_rev'])}<br>"
            f"for {self.target.value():g} × the back lens needs f<sub>B</sub> = "
            f"<b>{f_b:.1f} mm</b>{_thesis(th['f_b'])}")
        if self.banner.kind == "error" and self.banner.text().startswith("microscope"):
            self.banner.clear()
