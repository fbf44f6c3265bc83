"""Accelerometer recording: spectrum with labelled peaks, eq. 35 displacement, pixel error."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QAbstractItemView, QComboBox, QFileDialog,
                               QGroupBox, QHBoxLayout, QHeaderView, QLabel, QLineEdit,
                               QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from ...core.diagnostics import displacement_amplitude, pixel_error
from .common import COLORS, PEN, SPACING, Banner, Jobs, button, dspin, form, plot
from .vibration_model import THESIS_BANDS, analyse_recording, format_bands, parse_bands

__all__ = ["AccelView"]

_COLUMNS = ("label", "frequency (Hz)", "acceleration (m/s²)", "displacement (µm)",
            "error (proj. px)")


class AccelView(QWidget):
    """Load a CSV (Ctrl+Alt+O), plot its spectrum, list the peaks, sum the worst case."""

    analysed = Signal(object)

    def __init__(self, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.banner = banner
        self.text: str | None = None
        self.path: str | None = None
        self.analysis = None
        self.jobs = Jobs(self, "slgui-accel")

        box = QGroupBox("Accelerometer recording")
        f = form(box)
        self.load_button = button("Load CSV…", "Read an accelerometer recording: a header row "
                                  "then numbers; first column t [s] (or give the rate)", "Ctrl+Alt+O",
                                  self.load)
        f.addRow(self.load_button)
        self.file_label = QLabel("no recording")
        self.file_label.setWordWrap(True)
        f.addRow("File", self.file_label)
        self.channel = QComboBox()
        self.channel.setToolTip("Acceleration channel to analyse")
        self.channel.activated.connect(lambda _i: self.analyse())
        self.rate = dspin(0.0, 0.0, 1e6, 100.0, "Hz", 1, "Sample rate, used when the file has "
                          "no time column", special="from file")
        self.segment = dspin(0.0, 0.0, 3600.0, 0.5, "s", 2, "Welch segment length (averages "
                             "the spectra of half-overlapping segments); 'whole' = one segment",
                             special="whole")
        self.snr = dspin(8.0, 1.0, 1000.0, 1.0, "× floor", 1, "A peak must stand this many "
                         "times above the spectrum's median")
        self.pixel = dspin(0.65, 0.001, 1000.0, 0.05, "µm", 3, "Projector labelling pixel on the "
                           "part (eq. 27; micro rig 0.65 µm)")
        self.bands = QLineEdit(format_bands(THESIS_BANDS))
        self.bands.setToolTip("Names for peaks in frequency bands: NAME LOW-HIGH; separated "
                              "by ';' (thesis 5.3.3: ground 20-40 Hz and the projector fans)")
        for lab, w in (("Channel", self.channel), ("Sample rate", self.rate),
                       ("Segment", self.segment), ("Peak threshold", self.snr),
                       ("Labelling pixel", self.pixel), ("Peak labels", self.bands)):
            f.addRow(lab, w)
        for w in (self.rate, self.segment, self.snr, self.pixel):
            w.valueChanged.connect(lambda _v: self.analyse())
        self.bands.editingFinished.connect(self.analyse)
        self.summary = QLabel("")
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        f.addRow(self.summary)

        calc = QGroupBox("Eq. 35: dx = a / (2πf)²")
        f2 = form(calc)
        self.calc_a = dspin(0.1, 0.0, 1e4, 0.01, "m/s²", 4, "Acceleration amplitude")
        self.calc_f = dspin(100.0, 0.01, 1e5, 1.0, "Hz", 2, "Vibration frequency")
        self.calc_out = QLabel()
        self.calc_out.setTextFormat(Qt.TextFormat.RichText)
        self.calc_out.setWordWrap(True)
        f2.addRow("Acceleration", self.calc_a)
        f2.addRow("Frequency", self.calc_f)
        f2.addRow(self.calc_out)
        for w in (self.calc_a, self.calc_f, self.pixel):
            w.valueChanged.connect(self._calc)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(box)
        left.addWidget(calc)
        left.addStretch(1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(360)

        self.spec_plot = plot("Acceleration spectrum", "frequency", "Hz", "amplitude", "m/s²",
                              legend=False)
        self.spec_plot.setToolTip("Single-sided amplitude spectrum (Hann, peak units); the "
                                  "labelled dots are the peaks listed in the table")
        pi = self.spec_plot.getPlotItem()
        pi.setLogMode(y=True)
        pi.getAxis("left").enableAutoSIPrefix(False)
        self._spec = pi.plot([], [], pen=PEN("data", 1.1))
        self._peaks = pg.ScatterPlotItem(size=8, brush=pg.mkBrush(COLORS["fit"]), pen=None)
        pi.addItem(self._peaks)
        self._labels: list = []
        self.table = QTableWidget(0, len(_COLUMNS))
        self.table.setHorizontalHeaderLabels(_COLUMNS)
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.table.setToolTip("Peaks sorted by displacement (eq. 35), largest first")
        self.table.setMinimumHeight(120)
        right = QVBoxLayout()
        right.setSpacing(SPACING)
        right.addWidget(self.spec_plot, 2)
        right.addWidget(self.table, 1)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(SPACING)
        lay.addWidget(lw)
        lay.addLayout(right, 1)
        self._calc()

    # -- eq. 35 calculator --------------------------------------------------------------------
    def _calc(self, *_a) -> None:
        dx = displacement_amplitude(self.calc_a.value(), self.calc_f.value())
        px = pixel_error(dx, self.pixel.value() * 1e-6)
        self.calc_out.setText(f"dx = <b>{dx * 1e6:.4g} µm</b> → <b>{px:.3g}</b> projector px "
                              f"(<b>{100 * px:.3g} %</b> labelling error)")

    # -- recording ------------------------------------------------------------------------------
    def load(self, path: str | None = None) -> bool:
        if not path:
            path, _ = QFileDialog.getOpenFileName(self, "Open accelerometer recording", "",
                                                  "CSV / text (*.csv *.txt *.tsv);;All files (*)")
            if not path:
                return False
        try:
            text = Path(path).read_text(encoding="utf-8", errors="strict")
        except (OSError, UnicodeDecodeError) as e:
            self.banner.error(f"cannot read {path}: {e}")
            return False
        self.text, self.path = text, str(path)
        self.file_label.setText(Path(path).name)
        self.file_label.setToolTip(str(path))
        self.channel.clear()
        self.analyse()
        return True

    def analyse(self) -> None:
        if self.text is None:
            return
        try:
            bands = parse_bands(self.bands.text())
        except ValueError as e:
            self.banner.error(str(e))
            return
        kw = dict(channel=self.channel.currentText() or None, rate_hz=self.rate.value() or None,
                  segment_s=self.segment.value() or None,
                  labelling_pixel_mm=self.pixel.value() * 1e-3, snr=self.snr.value(),
                  bands=bands)
        self.jobs.submit(analyse_recording, self.text, done=self._show,
                         failed=lambda m: self.banner.error(f"accelerometer: {m}"), **kw)

    def _show(self, a) -> None:
        self.analysis = a
        if self.channel.count() != len(a.recording.channels):
            self.channel.blockSignals(True)
            self.channel.clear()
            self.channel.addItems(list(a.recording.channels))
            self.channel.setCurrentText(a.channel)
            self.channel.blockSignals(False)
        f, amp = a.spectrum.freq_hz, a.spectrum.amplitude
        keep = (f > 0) & (amp > 0)
        self._spec.setData(f[keep], amp[keep])
        pi = self.spec_plot.getPlotItem()
        for t in self._labels:
            pi.removeItem(t)
        self._labels = []
        peaks = a.summary.peaks
        self._peaks.setData([p.freq_hz for p in peaks],
                            [np.log10(max(p.accel_ms2, 1e-300)) for p in peaks])
        for p in peaks:
            name = p.label or f"{p.freq_hz:.0f} Hz"
            t = pg.TextItem(f"{name}\n{p.displacement_m * 1e6:.3g} µm", color="#8a3b00",
                            anchor=(0.5, 1.1))
            t.setPos(p.freq_hz, np.log10(max(p.accel_ms2, 1e-300)))
            pi.addItem(t)
            self._labels.append(t)
        pi.enableAutoRange()
        self.table.setRowCount(len(peaks))
        for r, p in enumerate(peaks):
            vals = (p.label or "—", f"{p.freq_hz:.2f}", f"{p.accel_ms2:.4g}",
                    f"{p.displacement_m * 1e6:.4g}", f"{p.pixel_error:.3g}")
            for c, v in enumerate(vals):
                it = QTableWidgetItem(v)
                if c:
                    it.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.table.setItem(r, c, it)
        s = a.summary
        self.summary.setText(
            f"<table><tr><td style='color:#555;padding-right:8px'>rate</td>"
            f"<td><b>{a.recording.rate_hz:.6g} Hz</b>, {a.recording.duration_s:.2f} s</td></tr>"
            f"<tr><td style='color:#555'>peaks</td><td><b>{len(peaks)}</b></td></tr>"
            f"<tr><td style='color:#555'>worst-case dx</td><td><b>"
            f"{s.total_displacement_m * 1e6:.3g} µm</b></td></tr>"
            f"<tr><td style='color:#555'>pixel error</td><td><b>{s.pixel_error:.3g} px</b> "
            f"({s.labelling_error_pct:.3g} % labelling error)</td></tr></table>")
        self.banner.ok(f"{Path(self.path).name if self.path else 'recording'}: {len(peaks)} "
                       f"peaks, worst case {s.total_displacement_m * 1e6:.3g} µm = "
                       f"{s.pixel_error:.3g} projector px ({s.labelling_error_pct:.3g} %)")
        self.analysed.emit(a)
