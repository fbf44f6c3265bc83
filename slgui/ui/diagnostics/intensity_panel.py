"""Intensity-LUT panel: measure the camera-projector response, build, verify, save, apply.

Thesis 3.2.1-3.2.2. *Measure response* runs an :class:`IntensitySweep` through the engine
and analyses it (linear segment, linear and gamma fits, saturation, Figs 22-24); the
linear range can be changed by dragging the band or with the spin boxes. *Verify* re-measures
through the LUT (Figs 25-26: residual within +-2.5 grey levels). *Noise over time* repeats a
short sweep at an interval and accumulates across runs (Figs 27-28). *Apply* emits
``lutApplied(IntensityLUT)`` for the pattern generator (``PatternSet.with_lut(lut.to_dict())``).
"""
from __future__ import annotations

import time

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QComboBox, QFileDialog, QFrame, QGridLayout, QGroupBox,
                               QHBoxLayout, QLabel, QScrollArea, QSplitter, QVBoxLayout,
                               QWidget)

from ...core.calibration.intensity import (LUT_KINDS, THESIS_RESIDUAL_TOL, analyse_response,
                                           linearity_residual)
from .common import (MARGIN, SPACING, Banner, FrameTap, Jobs, RunControl, button, dspin, form,
                     install_shortcuts, ispin)
from .intensity_model import (IntensityState, SweepRequest, curves_from_frames, lut_for,
                              roi_reducer, sweep_levels)
from .intensity_plots import IntensityPlots

__all__ = ["IntensityPanel"]

_KIND_TIPS = {"table": "measured inverse of the response over the usable range (most exact)",
              "linear": "restrict patterns to the chosen linear range (thesis Figs 24-25)",
              "gamma": "inverse of the fitted single-exponent model"}


class IntensityPanel(QWidget):
    """Intensity-LUT diagnostics (see the module docstring). ``IntensityPanel(bridge)``."""

    lutApplied = Signal(object)
    lutChanged = Signal(object)

    def __init__(self, bridge, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("IntensityPanel")
        self.setWindowTitle("Intensity LUT")
        self.bridge = bridge
        self.state = IntensityState()
        self.applied_lut = None
        self._req: SweepRequest | None = None
        self._tap: FrameTap | None = None
        self._drift_t0: float | None = None
        self._run_t0 = 0.0
        self.jobs = Jobs(self, "slgui-intensity")
        self._build()
        bridge.connectedChanged.connect(self._sync_enabled)
        self._sync_enabled()
        install_shortcuts(self)

    # -- layout --------------------------------------------------------------------------
    def _build(self) -> None:
        self.banner = Banner()
        self.run = RunControl(self.bridge, self.banner)
        self.run.runningChanged.connect(lambda _r: self._sync_enabled())
        self.plots = IntensityPlots()
        self.plots.rangeChanged.connect(self._range_dragged)

        sweep = QGroupBox("Sweep (thesis 3.2.1)")
        f = form(sweep)
        self.lo = ispin(0, 0, 65535, 1, "lvl", "Lowest projected command level")
        self.hi = ispin(255, 1, 65535, 1, "lvl", "Highest projected command level")
        self.step = ispin(5, 1, 256, 1, "lvl", "Level increment of the sweep (thesis: 1)")
        self.roi = ispin(200, 8, 4096, 8, "px", "Side of the central square ROI averaged per "
                         "level (thesis: 200 x 200 px)")
        self.averages = ispin(1, 1, 100, 1, "frames", "Frames averaged at every level")
        self.exposure = dspin(0.0, 0.0, 1e7, 100.0, "µs", 0, "Camera exposure; "
                              "'profile' uses the rig profile's exposure", special="profile")
        for lab, w in (("From", self.lo), ("To", self.hi), ("Step", self.step),
                       ("ROI side", self.roi), ("Average", self.averages),
                       ("Exposure", self.exposure)):
            f.addRow(lab, w)
        self.measure_button = button("Measure response", "Run the intensity sweep and analyse "
                                     "the response", "F8", self.measure)
        f.addRow(self.measure_button)

        lut = QGroupBox("Linear range and LUT")
        f2 = form(lut)
        self.lin_lo = dspin(0.0, 0.0, 65535.0, 1.0, "lvl", 1, "Start of the linear range")
        self.lin_hi = dspin(255.0, 0.0, 65535.0, 1.0, "lvl", 1, "End of the linear range")
        self.lin_tol = dspin(0.0, 0.0, 50.0, 0.5, "grey lvl", 2, "Largest deviation from a "
                             "line allowed inside the linear segment; 'auto' = 3x noise",
                             special="auto")
        self.kind = QComboBox()
        for k in LUT_KINDS:
            self.kind.addItem(k)
            self.kind.setItemData(self.kind.count() - 1, _KIND_TIPS[k], Qt.ItemDataRole.ToolTipRole)
        self.kind.setToolTip("LUT model: " + "; ".join(f"{k}: {v}" for k, v in _KIND_TIPS.items()))
        self.tol = dspin(THESIS_RESIDUAL_TOL, 0.1, 50.0, 0.5, "grey lvl", 2,
                         "Acceptance band of the verification residual (thesis: +-2.5)")
        for lab, w in (("Linear from", self.lin_lo), ("Linear to", self.lin_hi),
                       ("Segment tolerance", self.lin_tol), ("LUT model", self.kind),
                       ("Verify band ±", self.tol)):
            f2.addRow(lab, w)
        self.lin_lo.valueChanged.connect(self._range_typed)
        self.lin_hi.valueChanged.connect(self._range_typed)
        self.kind.currentTextChanged.connect(lambda _k: self._rebuild_lut())
        self.tol.valueChanged.connect(self.plots.set_tolerance)
        self.verify_button = button("Verify with LUT", "Re-measure the response through the "
                                    "LUT (Figs 25-26)", "Ctrl+L", self.verify)
        self.save_button = button("Save LUT…", "Write the LUT file (with the analysis)",
                                  "Ctrl+Alt+S", self.save_lut)
        self.load_button = button("Load LUT…", "Read a LUT file", "Ctrl+Alt+O", self.load_lut)
        self.apply_button = button("Apply to patterns", "Use this LUT for the patterns "
                                   "projected from now on", "Ctrl+Shift+A", self.apply_lut)
        row = QGridLayout()
        row.setSpacing(SPACING)
        row.addWidget(self.verify_button, 0, 0)
        row.addWidget(self.apply_button, 0, 1)
        row.addWidget(self.load_button, 1, 0)
        row.addWidget(self.save_button, 1, 1)
        f2.addRow(row)

        drift = QGroupBox("Noise over time (thesis 3.2.2)")
        f3 = form(drift)
        self.repeats = ispin(10, 1, 10000, 1, "sweeps", "Sweeps per run (lowest, middle and "
                             "highest level of the linear range)")
        self.interval = dspin(60.0, 0.0, 86400.0, 10.0, "s", 1, "Time between sweep starts")
        f3.addRow("Repeats", self.repeats)
        f3.addRow("Interval", self.interval)
        self.drift_button = button("Run noise series", "Repeat the short sweep; runs "
                                   "accumulate (Figs 27-28)", "Ctrl+T", self.start_drift)
        self.drift_reset = button("Reset", "Forget the accumulated noise series", None,
                                  self.reset_drift)
        r2 = QHBoxLayout()
        r2.addWidget(self.drift_button, 1)
        r2.addWidget(self.drift_reset)
        f3.addRow(r2)

        self.summary = QLabel("No measurement yet.")
        self.summary.setWordWrap(True)
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)

        left = QWidget()
        lv = QVBoxLayout(left)
        lv.setContentsMargins(0, 0, 0, 0)
        lv.setSpacing(SPACING)
        for w in (sweep, lut, drift):
            lv.addWidget(w)
        lv.addWidget(self.summary, 1)
        scroll = QScrollArea()
        scroll.setWidget(left)
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QFrame.Shape.NoFrame)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        scroll.setMinimumWidth(300)
        scroll.setMaximumWidth(380)
        split = QSplitter(Qt.Orientation.Horizontal)
        split.addWidget(scroll)
        split.addWidget(self.plots)
        split.setStretchFactor(1, 1)
        split.setChildrenCollapsible(False)
        top = QVBoxLayout(self)
        top.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        top.setSpacing(SPACING)
        top.addWidget(split, 1)
        top.addWidget(self.run)
        top.addWidget(self.banner)

    def _sync_enabled(self, *_a) -> None:
        conn = self.bridge.is_connected
        idle = not self.run.running and not self.jobs.busy
        for b in (self.measure_button, self.drift_button):
            b.setEnabled(conn and idle)
        have_lut = self.state.lut is not None
        self.verify_button.setEnabled(conn and idle and have_lut)
        self.save_button.setEnabled(have_lut)
        self.apply_button.setEnabled(have_lut)
        self.drift_reset.setEnabled(bool(self.state.drift_curves) and idle)
        if not conn:
            self.measure_button.setToolTip("Connect a rig first (F8)")

    # -- helpers ----------------------------------------------------------------------------
    def _exposure(self) -> float | None:
        v = self.exposure.value()
        return None if v <= 0 else v

    def _maxima(self) -> tuple[float, int]:
        devs = self.bridge.devices
        sensor = float(devs.camera.max_level)
        proj = (1 << int(devs.projector.bit_depth)) - 1
        return sensor, proj

    def _start(self, req: SweepRequest, done) -> bool:
        self._req = req
        self._tap = FrameTap(roi_reducer(req.roi))
        self._tap.arm(self.bridge.engine)
        self._run_t0 = time.monotonic()
        if not self.run.start(req.sequence(), done):
            self._tap.disarm()
            self._tap = None
            return False
        self.banner.note(f"{req.purpose}: projecting {len(req.commands)} levels x "
                         f"{req.repeats} ...")
        return True

    def _collect(self, res):
        """On the GUI thread: end the tap; None if the run did not complete. Returns a
        callable for the background job building the response curves."""
        tap, self._tap = self._tap, None
        if tap is None:
            return None
        crops = [c for _n, c in tap.disarm()]
        if not res.ok:
            return None
        req = self._req
        sensor, proj = self._maxima()
        return lambda: curves_from_frames(req, crops, sensor, proj)

    def _fail(self, msg: str) -> None:
        self.banner.error(msg)
        self._sync_enabled()

    # -- measure -------------------------------------------------------------------------------
    def measure(self) -> bool:
        """Run the response sweep (F8); analysis follows on a background thread."""
        try:
            lv = sweep_levels(self.lo.value(), self.hi.value(), self.step.value())
            _, pmax = self._maxima() if self.bridge.devices else (0, 255)
            if lv[-1] > pmax:
                raise ValueError(f"sweep goes to level {lv[-1]} but the projector's maximum "
                                 f"is {pmax}")
            req = SweepRequest(commands=lv, levels=lv, roi=self.roi.value(),
                               averages=self.averages.value(), exposure_us=self._exposure())
        except ValueError as e:
            self.banner.error(str(e))
            return False
        return self._start(req, self._measured)

    def _measured(self, res) -> None:
        curves = self._collect(res)
        if curves is None:
            self._sync_enabled()
            return
        tol = self.lin_tol.value() or None

        band = self.tol.value()

        def work():
            curve = curves()[0]
            cal = analyse_response(curve, linear_tol=tol)
            raw = linearity_residual(curve, cal.usable[0], cal.usable[1], tol=band)
            return curve, cal, raw

        self.jobs.submit(work, done=self._analysed, failed=self._fail)
        self._sync_enabled()

    def _analysed(self, out) -> None:
        self.state.curve, cal, raw = out
        self.state.calibration = cal
        self.state.raw_check = raw
        self.state.check = None
        self.state.verify_curve = None
        self.plots.show_response(cal, raw)
        for w, v in ((self.lin_lo, cal.linear[0]), (self.lin_hi, cal.linear[1])):
            w.blockSignals(True)
            w.setValue(v)
            w.blockSignals(False)
        self.state.lut_source = "measured"
        self._rebuild_lut()
        if cal.warnings:
            self.banner.warn("; ".join(cal.warnings))
        else:
            self.banner.ok("response measured and analysed")
        self._sync_enabled()

    # -- range and LUT ----------------------------------------------------------------------------
    def _range_dragged(self, lo: float, hi: float) -> None:
        for w, v in ((self.lin_lo, lo), (self.lin_hi, hi)):
            w.blockSignals(True)
            w.setValue(round(v, 1))
            w.blockSignals(False)
        if self.kind.currentText() != "linear":
            self.kind.setCurrentText("linear")      # rebuilds
        else:
            self._rebuild_lut()

    def _range_typed(self, *_a) -> None:
        self.plots.set_range(self.lin_lo.value(), self.lin_hi.value())
        self._rebuild_lut()

    def _rebuild_lut(self) -> None:
        cal = self.state.calibration
        if cal is None:
            self._summarise()
            return
        try:
            lut = lut_for(cal, self.kind.currentText(), (self.lin_lo.value(), self.lin_hi.value()))
        except ValueError as e:
            self.banner.error(str(e))
            return
        self.state.lut = lut
        self.state.lut_kind = lut.kind
        self.plots.show_lut(lut)
        self.lutChanged.emit(lut)
        self._summarise()
        self._sync_enabled()

    def verify(self) -> bool:
        """Re-measure through the LUT (Ctrl+L): residual against ±tolerance (Fig 26)."""
        try:
            req = self.state.verify_request(self.step.value(), self.roi.value(),
                                            self.averages.value(), self._exposure())
        except ValueError as e:
            self.banner.error(str(e))
            return False
        return self._start(req, self._verified)

    def _verified(self, res) -> None:
        curves = self._collect(res)
        if curves is None:
            self._sync_enabled()
            return
        tol = self.tol.value()

        def work():
            curve = curves()[0]
            return curve, linearity_residual(curve, tol=tol)

        self.jobs.submit(work, done=self._checked, failed=self._fail)

    def _checked(self, out) -> None:
        curve, check = out
        self.state.verify_curve, self.state.check = curve, check
        self.plots.show_check(curve, check)
        msg = (f"with the LUT the residual is {check.max_abs:.2f} grey levels at most "
               f"(RMS {check.rms:.2f}); band ±{check.tol:g}")
        (self.banner.ok if check.ok else self.banner.warn)(
            msg + (" — within" if check.ok else " — OUTSIDE the band"))
        self._summarise()
        self._sync_enabled()

    # -- drift -----------------------------------------------------------------------------------
    def _drift_levels(self) -> tuple[int, int, int]:
        lo, hi = int(round(self.lin_lo.value())), int(round(self.lin_hi.value()))
        if self.state.calibration is None:
            lo, hi = self.lo.value(), self.hi.value()
        if hi - lo < 2:
            raise ValueError(f"the linear range {lo}..{hi} is too narrow for a noise series")
        return (lo, (lo + hi) // 2, hi)

    def start_drift(self) -> bool:
        """Repeat a three-level sweep (Ctrl+T); runs accumulate into one series."""
        try:
            lv = self._drift_levels()
            req = SweepRequest(commands=lv, levels=lv, roi=self.roi.value(),
                               averages=self.averages.value(), repeats=self.repeats.value(),
                               interval_s=self.interval.value(), exposure_us=self._exposure(),
                               purpose="drift")
        except ValueError as e:
            self.banner.error(str(e))
            return False
        if self.state.drift_curves and self._drift_lv != lv:
            self.reset_drift()
        self._drift_lv = lv
        return self._start(req, self._drifted)

    def _drifted(self, res) -> None:
        curves = self._collect(res)
        if curves is None:
            self._sync_enabled()
            return
        if self._drift_t0 is None:
            self._drift_t0 = self._run_t0
        start_min = (self._run_t0 - self._drift_t0) / 60.0
        times = [start_min + t / 60.0 for t in res.data.times_s]
        levels = (float(self._drift_lv[0]), float(self._drift_lv[-1]))

        def done(cs):
            try:
                report = self.state.add_drift(times, cs, levels)
            except ValueError as e:
                self._fail(str(e))
                return
            self._drift_done(report)

        self.jobs.submit(curves, done=done, failed=self._fail)

    def _drift_done(self, report) -> None:
        self.plots.show_drift(self.state.drift_times_min, report)
        n = len(self.state.drift_curves)
        if report is None:
            self.banner.note(f"{n} sweep(s) in the noise series; 3 are needed for the analysis")
        else:
            self.banner.ok("; ".join(report.verdicts()))
        self._summarise()
        self._sync_enabled()

    def reset_drift(self) -> None:
        self.state.reset_drift()
        self._drift_t0 = None
        self.plots.clear_drift()
        self._summarise()
        self._sync_enabled()

    _drift_lv: tuple = ()

    # -- files and apply ----------------------------------------------------------------------------
    def save_lut(self, path: str | None = None) -> bool:
        """Write the LUT file (Ctrl+Alt+S) atomically, with the analysis as metadata."""
        from ...io.lutfile import save_lut

        if self.state.lut is None:
            self.banner.error("no LUT to save: measure the response first")
            return False
        if not path:
            path, _ = QFileDialog.getSaveFileName(self, "Save intensity LUT", "intensity-lut.json",
                                                  "LUT files (*.json)")
            if not path:
                return False
        try:
            save_lut(self.state.lut, path, self.state.metadata())
        except (OSError, ValueError) as e:
            self.banner.error(f"could not save the LUT: {e}")
            return False
        self.banner.ok(f"LUT saved to {path}")
        return True

    def load_lut(self, path: str | None = None) -> bool:
        """Read a LUT file (Ctrl+Alt+O)."""
        from ...io.lutfile import load_lut

        if not path:
            path, _ = QFileDialog.getOpenFileName(self, "Load intensity LUT", "",
                                                  "LUT files (*.json)")
            if not path:
                return False
        try:
            lut, _meta = load_lut(path)
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self.state.lut = lut
        self.state.lut_kind = lut.kind
        self.state.lut_source = str(path)
        self.plots.show_lut(lut)
        self.lutChanged.emit(lut)
        self.banner.ok(f"LUT loaded from {path} ({lut.kind})")
        self._summarise()
        self._sync_enabled()
        return True

    def apply_lut(self) -> bool:
        """Hand the LUT to the pattern generator (Ctrl+Shift+A): ``lutApplied``."""
        if self.state.lut is None:
            self.banner.error("no LUT to apply")
            return False
        self.applied_lut = self.state.lut
        self.lutApplied.emit(self.state.lut)
        self.banner.ok(f"{self.state.lut.kind} LUT applied to the patterns")
        self._summarise()
        return True

    # -- summary -----------------------------------------------------------------------------------
    def _summarise(self) -> None:
        s = self.state
        rows = []
        cal = s.calibration
        if cal is not None:
            rows += [("usable levels", f"{cal.usable[0]:g} – {cal.usable[1]:g}"),
                     ("linearity without LUT", f"±{s.raw_check.max_abs:.1f} grey lvl")
                     if s.raw_check is not None else ("", ""),
                     ("linear segment", f"{cal.linear[0]:g} – {cal.linear[1]:g}"),
                     ("slope", f"{cal.slope:.3f} grey/lvl"),
                     ("max deviation", f"{cal.linear_max_residual:.2f} grey lvl"),
                     ("gamma", f"{cal.gamma:.3f} (RMS {cal.gamma_rms:.2f})"),
                     ("noise", f"{cal.noise:.2f} grey lvl")]
            if cal.camera_saturation_level is not None:
                rows.append(("camera saturates", f"from level {cal.camera_saturation_level:g}"))
        if s.lut is not None:
            rows.append(("LUT", f"{s.lut.kind}, {s.lut.lo:g} – {s.lut.hi:g}"
                         + (" (applied)" if self.applied_lut is s.lut else "")))
        if s.check is not None:
            rows.append(("residual with LUT", f"max {s.check.max_abs:.2f}, RMS {s.check.rms:.2f}"
                         f" grey lvl ({'within' if s.check.ok else 'outside'} ±{s.check.tol:g})"))
        if s.drift_curves:
            span = s.drift_times_min[-1] - s.drift_times_min[0]
            span_txt = f"{span:.1f} min" if span >= 1 else f"{60 * span:.0f} s"
            rows.append(("noise series", f"{len(s.drift_curves)} sweeps over {span_txt}"))
        if not rows:
            self.summary.setText("No measurement yet. Press <b>Measure response</b> (F8).")
            return
        rows = [r for r in rows if r[0]]
        html = "".join(f"<tr><td style='color:#555;padding-right:8px'>{k}</td>"
                       f"<td><b>{v}</b></td></tr>" for k, v in rows)
        self.summary.setText(f"<table>{html}</table>")
