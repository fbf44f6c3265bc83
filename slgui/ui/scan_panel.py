"""Scan panel: pattern preset and its parameters, exposure, frames to average, HDR exposure
list, acquisition mode, noise corrections, processing thresholds; run with a progress bar
and cancel. A finished scan becomes a :class:`~slgui.ui.measurement.Measurement`."""
from __future__ import annotations

import logging

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QCheckBox, QGroupBox, QHBoxLayout, QLabel, QLineEdit,
                               QProgressBar, QPushButton, QVBoxLayout, QWidget)

from ..core.patterns import PRESETS, make_preset
from ..engine.sequences import SYNC_MODES, ScanSequence
from ..engine.state import FinishReason
from .fields import MARGIN, SPACING, combo, dspin, form, ispin
from .icons import icon
from .measurement import Measurement, ProcessOptions
from .tasks import run_task

__all__ = ["ScanPanel", "parse_list", "PRESET_PARAMS"]

log = logging.getLogger("slgui.ui.scan")

#: Which parameters each preset takes (the others are greyed out).
PRESET_PARAMS = {
    "thesis": {"angle_deg"},
    "thesis-xy": set(),
    "multifreq": {"steps", "fringes", "angle_deg"},
    "multifreq-xy": {"steps", "fringes"},
    "crt": {"steps", "crt", "angle_deg"},
    "graycode-ps": {"steps", "period", "angle_deg"},
    "graycode": set(),
}
_PRESET_TIPS = {
    "thesis": "3-step phase shift, 5 + 1 fringes (thesis ch. 3, eqs 3-7)",
    "thesis-xy": "thesis set on both axes + white/black",
    "multifreq": "N-step phase shift, fringe hierarchy (default 1-8-64)",
    "multifreq-xy": "multi-frequency on both axes",
    "crt": "relatively prime periods, number-theoretic unwrapping (eqs 20-22)",
    "graycode-ps": "Gray code + N-step phase shift",
    "graycode": "pixel-level Gray code with inverse frames",
}


def parse_list(text: str, what: str, positive: bool = True) -> tuple[float, ...]:
    """``"1, 8, 64"`` -> ``(1.0, 8.0, 64.0)``; ValueError naming ``what`` on bad input."""
    parts = [p for p in text.replace(";", ",").replace(" ", ",").split(",") if p.strip()]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not a comma-separated list of numbers") from None
    if positive and any(not v > 0 for v in vals):
        raise ValueError(f"{what}: every value must be positive")
    return vals


class ScanPanel(QWidget):
    measurementReady = Signal(object)        # Measurement
    scanFailed = Signal(str)

    def __init__(self, bridge, parent=None):
        super().__init__(parent)
        self.bridge = bridge
        self._run_id: int | None = None
        self._patterns = None
        self._settings: dict = {}
        self._frame_total = 0
        self.last_result = None
        self._lut = None            # IntensityLUT applied to the phase frames (intensity panel)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)

        pbox = QGroupBox("Patterns")
        pf = form(pbox)
        self.preset = combo([(k, k) for k in PRESETS], "multifreq",
                            tip="Pattern-set preset")
        for i in range(self.preset.count()):
            self.preset.setItemData(i, _PRESET_TIPS.get(self.preset.itemData(i), ""),
                                    Qt.ItemDataRole.ToolTipRole)
        self.preset.currentIndexChanged.connect(self._preset_changed)
        self.steps = ispin(4, 3, 32, " steps", "Phase steps N per fringe set (eq 6, N >= 3)")
        self.fringes = QLineEdit("1, 8, 64")
        self.fringes.setToolTip("Fringe counts across the projector, coarse to fine, starting "
                                "with 1 (e.g. 1, 8, 64)")
        self.period = dspin(16.0, 2.0, 1024.0, " px", 1, 1.0, "Phase period of the Gray code + "
                                                             "phase-shift set")
        self.crt_a = ispin(23, 2, 999, "", "First relatively prime period (units)")
        self.crt_b = ispin(27, 2, 999, "", "Second relatively prime period (units)")
        crt_row = QHBoxLayout()
        crt_row.addWidget(self.crt_a)
        crt_row.addWidget(QLabel("&"))
        crt_row.addWidget(self.crt_b)
        self.angle = dspin(0.0, -90.0, 90.0, " °", 1, 1.0, "Fringe angle of single-axis sets "
                                                          "(0 = vertical fringes; optimal angle, eq 19)")
        pf.addRow("Preset", self.preset)
        pf.addRow("Steps", self.steps)
        pf.addRow("Fringes", self.fringes)
        pf.addRow("Period", self.period)
        pf.addRow("CRT periods", crt_row)
        pf.addRow("Angle", self.angle)
        self.lut_label = QLabel("linear (no LUT)")
        self.lut_label.setToolTip("Intensity LUT pre-distorting the phase patterns; apply one from "
                                  "the Intensity LUT panel (thesis 3.2.1)")
        pf.addRow("LUT", self.lut_label)
        self.frames_label = QLabel("")
        self.frames_label.setObjectName("hint")
        pf.addRow("", self.frames_label)
        lay.addWidget(pbox)

        abox = QGroupBox("Acquisition")
        af = form(abox)
        self.exposure = dspin(4800.0, 10.0, 2_000_000.0, " us", 0, 100.0,
                              "Camera exposure per frame (also the projector illumination)")
        self.averages = ispin(1, 1, 100, " frames", "Frames averaged per pattern against shot "
                                                    "noise (thesis 5.3.2: ten)")
        self.hdr_check = QCheckBox("HDR")
        self.hdr_check.setToolTip("Capture the set at several exposures and fuse them "
                                  "(shiny parts)")
        self.hdr_list = QLineEdit("1200, 4800, 19200")
        self.hdr_list.setToolTip("HDR exposures in microseconds, comma-separated")
        hdr_row = QHBoxLayout()
        hdr_row.addWidget(self.hdr_check)
        hdr_row.addWidget(self.hdr_list, 1)
        hdr_row.addWidget(QLabel("us"))
        self.sync = combo(list(SYNC_MODES), "auto", tip="Acquisition timing: hardware trigger, "
                                                        "software steps or free-running camera")
        self.dark_check = QCheckBox("Dark")
        self.dark_check.setToolTip("Subtract the dark-frame table (needs a dark-frame "
                                   "calibration)")
        self.dark_check.setChecked(True)
        self.flat_check = QCheckBox("Flat")
        self.flat_check.setToolTip("Apply the flat-field gain (needs a flat-field capture)")
        self.noise_check = QCheckBox("Noise mask")
        self.noise_check.setToolTip("Drop pixels whose read noise is high (needs >= 2 averages)")
        noise_row = QHBoxLayout()
        for c in (self.dark_check, self.flat_check, self.noise_check):
            noise_row.addWidget(c)
        noise_row.addStretch(1)
        af.addRow("Exposure", self.exposure)
        af.addRow("Average", self.averages)
        af.addRow("Exposures", hdr_row)
        af.addRow("Timing", self.sync)
        af.addRow("Corrections", noise_row)
        cal_row = QHBoxLayout()
        self.dark_btn = QPushButton("Capture dark frames")
        self.dark_btn.setToolTip("Blank projector, 10 frames averaged at the exposure(s) above: "
                                 "the dark-frame table (thesis 5.3.2)")
        self.dark_btn.clicked.connect(self.capture_dark)
        self.flat_btn = QPushButton("Capture flat field")
        self.flat_btn.setToolTip("Uniform white on a uniform target, 10 frames: per-pixel "
                                 "gain (put a white card under the sensor first)")
        self.flat_btn.clicked.connect(self.capture_flat)
        cal_row.addWidget(self.dark_btn)
        cal_row.addWidget(self.flat_btn)
        cal_row.addStretch(1)
        af.addRow("Noise", cal_row)
        lay.addWidget(abox)

        rbox = QGroupBox("Processing")
        rf = form(rbox)
        self.min_mod = dspin(4.0, 0.0, 255.0, " DN", 1, 0.5, "Minimum fringe modulation "
                                                            "(8-bit grey levels; scaled for deeper sensors)")
        self.shadow = dspin(12.0, 0.0, 255.0, " DN", 1, 1.0, "Shadow threshold: white - black "
                                                            "below this is masked (8-bit grey levels)")
        self.method = combo([("plane (u only)", "plane"), ("rays (u and v)", "rays")], "plane",
                            tip="Triangulation: ray-plane with one projector coordinate, or "
                                "closest point of two rays (needs an x-y pattern set)")
        rf.addRow("Min modulation", self.min_mod)
        rf.addRow("Shadow threshold", self.shadow)
        rf.addRow("Triangulation", self.method)
        lay.addWidget(rbox)

        runrow = QHBoxLayout()
        self.run_btn = QPushButton(icon("scan"), "Scan")
        self.run_btn.setObjectName("primary")
        self.run_btn.setToolTip("Run a scan with these settings (F5)")
        self.run_btn.clicked.connect(self.start)
        self.cancel_btn = QPushButton(icon("cancel"), "Cancel")
        self.cancel_btn.setObjectName("danger")
        self.cancel_btn.setToolTip("Cancel the running scan (Esc)")
        self.cancel_btn.clicked.connect(self.cancel)
        runrow.addWidget(self.run_btn, 1)
        runrow.addWidget(self.cancel_btn)
        lay.addLayout(runrow)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1)
        self.progress.setValue(0)
        self.progress.setFormat("ready")
        self.progress.setToolTip("Frames captured of the scan")
        lay.addWidget(self.progress)
        self.result_label = QLabel("")
        self.result_label.setObjectName("hint")
        self.result_label.setWordWrap(True)
        lay.addWidget(self.result_label)
        self.error_label = QLabel("")
        self.error_label.setObjectName("error")
        self.error_label.setWordWrap(True)
        self.error_label.hide()
        lay.addWidget(self.error_label)
        lay.addStretch(1)

        for w in (self.steps, self.period, self.crt_a, self.crt_b, self.angle):
            w.valueChanged.connect(self._update_frame_count)
        self.fringes.editingFinished.connect(self._update_frame_count)
        self.averages.valueChanged.connect(self._update_frame_count)
        self.hdr_check.toggled.connect(self._update_frame_count)
        self.hdr_list.editingFinished.connect(self._update_frame_count)
        bridge.progress.connect(self._on_progress)
        bridge.busyChanged.connect(self._update_enabled)
        bridge.connectedChanged.connect(self._on_connected)
        bridge.error.connect(self._on_error)
        self._preset_changed()
        self._update_enabled()

    # -- building the sequence ---------------------------------------------------------------
    def preset_params(self) -> dict:
        name = self.preset.currentData()
        want = PRESET_PARAMS.get(name, set())
        p: dict = {}
        if "steps" in want:
            p["steps"] = self.steps.value()
        if "fringes" in want:
            p["fringes"] = parse_list(self.fringes.text(), "fringes")
        if "period" in want:
            p["period"] = self.period.value()
        if "crt" in want:
            p["l1"], p["l2"] = self.crt_a.value(), self.crt_b.value()
        if "angle_deg" in want and self.angle.value() != 0.0:
            p["angle_deg"] = self.angle.value()
        return p

    def set_lut(self, lut) -> None:
        """Pre-distort the phase frames of every following scan with ``lut``
        (:class:`~slgui.core.patterns.IntensityLUT`; None = linear)."""
        self._lut = lut
        if lut is None:
            self.lut_label.setText("linear (no LUT)")
        else:
            kind = f"gamma {lut.gamma:.2f}" if lut.kind == "gamma" else lut.kind
            self.lut_label.setText(f"{kind}, levels {lut.lo:.0f}..{lut.hi:.0f}")

    def build_patterns(self):
        devs = self.bridge.devices
        if devs is None:
            raise ValueError("connect a rig first")
        w, h = devs.projector.resolution
        ps = make_preset(self.preset.currentData(), w, h, **self.preset_params())
        return ps if self._lut is None else ps.with_lut(self._lut.to_dict())

    def hdr_exposures(self) -> tuple[float, ...]:
        if not self.hdr_check.isChecked():
            return ()
        vals = parse_list(self.hdr_list.text(), "HDR exposures")
        if len(vals) < 2:
            raise ValueError("HDR exposures: give at least two exposures (e.g. 1200, 4800, 19200)")
        return vals

    def process_options(self) -> ProcessOptions:
        return ProcessOptions(self.min_mod.value(), self.shadow.value(), self.method.currentData())

    def build_sequence(self) -> ScanSequence:
        ps = self.build_patterns()
        return ScanSequence(patterns=ps, exposure_us=self.exposure.value(),
                            averages=self.averages.value(), hdr_exposures_us=self.hdr_exposures(),
                            sync=self.sync.currentData(), dark_correction=self.dark_check.isChecked(),
                            flat_field=self.flat_check.isChecked(),
                            read_noise_mask=self.noise_check.isChecked(), label="gui scan")

    def settings(self) -> dict:
        """The panel's settings as plain data (reports, sessions, QSettings)."""
        return {"preset": self.preset.currentData(), "steps": self.steps.value(),
                "fringes": self.fringes.text(), "period_px": self.period.value(),
                "crt": [self.crt_a.value(), self.crt_b.value()], "angle_deg": self.angle.value(),
                "exposure_us": self.exposure.value(), "averages": self.averages.value(),
                "hdr": self.hdr_check.isChecked(), "hdr_exposures_us": self.hdr_list.text(),
                "sync": self.sync.currentData(), "dark_correction": self.dark_check.isChecked(),
                "flat_field": self.flat_check.isChecked(),
                "read_noise_mask": self.noise_check.isChecked(),
                "processing": self.process_options().to_dict()}

    def restore(self, d: dict) -> None:
        """Apply saved :meth:`settings` (unknown or bad values are ignored)."""
        def idx(c, v):
            i = c.findData(v)
            if i >= 0:
                c.setCurrentIndex(i)
        try:
            idx(self.preset, d.get("preset"))
            for w, k in ((self.steps, "steps"), (self.averages, "averages")):
                if k in d:
                    w.setValue(int(d[k]))
            for w, k in ((self.period, "period_px"), (self.angle, "angle_deg"),
                         (self.exposure, "exposure_us")):
                if k in d:
                    w.setValue(float(d[k]))
            if "fringes" in d:
                self.fringes.setText(str(d["fringes"]))
            if "crt" in d and len(d["crt"]) == 2:
                self.crt_a.setValue(int(d["crt"][0]))
                self.crt_b.setValue(int(d["crt"][1]))
            self.hdr_check.setChecked(bool(d.get("hdr", False)))
            if "hdr_exposures_us" in d:
                self.hdr_list.setText(str(d["hdr_exposures_us"]))
            idx(self.sync, d.get("sync"))
            for c, k in ((self.dark_check, "dark_correction"), (self.flat_check, "flat_field"),
                         (self.noise_check, "read_noise_mask")):
                if k in d:
                    c.setChecked(bool(d[k]))
            proc = d.get("processing") or {}
            if "min_modulation" in proc:
                self.min_mod.setValue(float(proc["min_modulation"]))
            if "shadow_threshold" in proc:
                self.shadow.setValue(float(proc["shadow_threshold"]))
            idx(self.method, proc.get("method"))
        except (TypeError, ValueError) as e:
            log.info("ignoring saved scan settings: %s", e)
        self._preset_changed()

    # -- run ---------------------------------------------------------------------------------------
    def start(self) -> bool:
        """Validate the settings and start the scan (F5)."""
        self._show_error("")
        try:
            seq = self.build_sequence()
        except ValueError as e:
            self._show_error(str(e))
            return False
        self._patterns = seq.patterns
        self._settings = self.settings()
        self._frame_total = seq.frame_count()
        self.progress.setRange(0, seq.frame_count())
        self.progress.setValue(0)
        self.progress.setFormat("%v / %m frames")
        self.result_label.setText("scanning…")
        run_id = self.bridge.run(seq, done=self._finished)
        if run_id is None:
            self.result_label.setText("")
            return False
        self._run_id = run_id
        return True

    def capture_dark(self) -> bool:
        """Run DarkFrames at the panel's exposure(s); the Dark correction becomes available."""
        from ..engine.sequences import DarkFrames

        self._show_error("")
        try:
            exps = self.hdr_exposures() or (self.exposure.value(),)
            seq = DarkFrames(exposures_us=tuple(exps), frames=10, label="dark frames")
        except ValueError as e:
            self._show_error(str(e))
            return False
        return self._noise_run(seq, "dark frames")

    def capture_flat(self) -> bool:
        """Run FlatFieldCapture at the panel's exposure; the Flat correction becomes available."""
        from ..engine.sequences import FlatFieldCapture

        self._show_error("")
        return self._noise_run(FlatFieldCapture(exposure_us=self.exposure.value(), frames=10,
                                                label="flat field"), "flat field")

    def _noise_run(self, seq, what: str) -> bool:
        self.progress.setRange(0, seq.frame_count())
        self.progress.setValue(0)
        self.progress.setFormat("%v / %m frames")
        self.result_label.setText(f"capturing {what}…")

        def done(res):
            self._run_id = None
            self.result_label.setText(f"{what}: {res.reason.value}" + (
                "" if res.ok else f" ({res.message})"))
            self._grey_unsupported()
            if res.ok:
                (self.dark_check if what == "dark frames" else self.flat_check).setChecked(True)
        run_id = self.bridge.run(seq, done=done)
        if run_id is None:
            self.result_label.setText("")
            return False
        self._run_id = run_id
        return True

    def cancel(self) -> None:
        if self.bridge.is_busy:
            self.result_label.setText("canceling…")
        self.bridge.cancel()

    @property
    def running(self) -> bool:
        return self._run_id is not None

    def _finished(self, res) -> None:
        self._run_id = None
        self.last_result = res
        if res.reason is FinishReason.CANCELED:
            self.result_label.setText("scan canceled")
            self.scanFailed.emit("scan canceled")
            return
        if not res.ok:
            self.result_label.setText(f"scan {res.reason.value}")
            self.scanFailed.emit(res.message)
            return
        out = res.data
        try:
            m = Measurement.from_run(self.bridge.engine, res, self._patterns, self._settings)
        except ValueError as e:
            self._show_error(str(e))
            self.scanFailed.emit(str(e))
            return
        po = self.process_options()
        if po != ProcessOptions():        # the engine reconstructed with the defaults
            self.result_label.setText("re-processing with the panel's thresholds…")
            run_task(m.reprocess, po, done=lambda m2: self._publish(m2, out),
                     failed=self._reprocess_failed, name="reprocess", owner=self)
            return
        self._publish(m, out)

    def _reprocess_failed(self, msg: str) -> None:
        self._show_error(f"re-processing: {msg}")
        self.scanFailed.emit(msg)

    def _publish(self, m, out) -> None:
        self.result_label.setText(
            f"{m.scan.count:,} points ({100 * m.scan.coverage:.1f} % of the image) · "
            f"{self._frame_total} frames in {out.duration_s:.2f} s · {out.frame_rate_hz:.1f} fps · "
            f"{out.mode}")
        self.measurementReady.emit(m)

    def _on_progress(self, done: int, total: int, label: str) -> None:
        if self._run_id is None:
            return
        if total and self.progress.maximum() != total:
            self.progress.setMaximum(total)
        self.progress.setValue(done)

    def _on_error(self, source: str, message: str) -> None:
        if source == "run" and (self._run_id is not None or message.startswith("scan")):
            self._show_error(message)

    def _show_error(self, text: str) -> None:
        self.error_label.setText(text)
        self.error_label.setVisible(bool(text))

    # -- state ---------------------------------------------------------------------------------------
    def _preset_changed(self, *_a) -> None:
        want = PRESET_PARAMS.get(self.preset.currentData(), set())
        self.steps.setEnabled("steps" in want)
        self.fringes.setEnabled("fringes" in want)
        self.period.setEnabled("period" in want)
        self.crt_a.setEnabled("crt" in want)
        self.crt_b.setEnabled("crt" in want)
        self.angle.setEnabled("angle_deg" in want)
        if self.preset.currentData() == "thesis":
            self.steps.setValue(3)
        xy = self.preset.currentData() in ("thesis-xy", "multifreq-xy", "graycode")
        i = self.method.findData("rays")
        self.method.model().item(i).setEnabled(xy)
        if not xy and self.method.currentData() == "rays":
            self.method.setCurrentIndex(self.method.findData("plane"))
        self._update_frame_count()

    def _update_frame_count(self, *_a) -> None:
        devs = self.bridge.devices
        try:
            if devs is None:
                self.frames_label.setText("")
                return
            n = len(self.build_patterns().frames)
            e = len(self.hdr_exposures()) or 1
            self.frames_label.setText(f"{n} patterns × {self.averages.value()} × {e} exposure(s) "
                                      f"= {n * self.averages.value() * e} frames")
            self._show_error("")
        except ValueError as e:
            self.frames_label.setText("")
            self._show_error(str(e))

    def _on_connected(self, on: bool) -> None:
        if on:
            prof = self.bridge.profile
            sync = (prof.sync or {}) if prof is not None else {}
            if sync.get("exposure_us") and not self._settings:
                self.exposure.setValue(float(sync["exposure_us"]))
            self._grey_unsupported()
        self._update_frame_count()
        self._update_enabled()

    def _grey_unsupported(self) -> None:
        """Timing modes the devices cannot do and corrections without calibration: greyed."""
        from ..engine.acquire import choose_mode

        devs = self.bridge.devices
        model = self.sync.model()
        for i in range(self.sync.count()):
            mode = self.sync.itemData(i)
            ok, why = True, ""
            if mode != "auto":
                try:
                    choose_mode(devs, mode)
                except ValueError as e:
                    ok, why = False, str(e)
            model.item(i).setEnabled(ok)
            self.sync.setItemData(i, why, Qt.ItemDataRole.ToolTipRole)
        if not model.item(self.sync.currentIndex()).isEnabled():
            self.sync.setCurrentIndex(self.sync.findData("auto"))
        noise = self.bridge.engine.noise
        self.dark_check.setEnabled(noise.dark is not None)
        self.flat_check.setEnabled(noise.flat is not None)

    def _update_enabled(self, *_a) -> None:
        ok = self.bridge.is_connected and not self.bridge.is_busy
        self.run_btn.setEnabled(ok)
        self.dark_btn.setEnabled(ok)
        self.flat_btn.setEnabled(ok)
        self.cancel_btn.setEnabled(self.bridge.is_busy)
