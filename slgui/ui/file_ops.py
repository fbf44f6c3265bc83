"""File operations of the main window, run off the GUI thread: export PLY/STL, write the
HTML/PDF report, save/open a scan session and re-process. Results and errors come back as
signals on the GUI thread; every write is atomic (``slgui.io.atomic``)."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, Signal

from ..io.export import EXPORT_SUFFIXES, export_scan
from .measurement import Measurement, ProcessOptions
from .tasks import run_task

__all__ = ["FileOps", "REPORT_SUFFIXES"]

REPORT_SUFFIXES = (".html", ".pdf")


class FileOps(QObject):
    finished = Signal(str, object)          # what, result (path, counts, Measurement)
    failed = Signal(str, str)               # what, message
    busyChanged = Signal(bool)
    measurementLoaded = Signal(object)      # Measurement (opened session or re-processed)

    def __init__(self, bridge=None, parent=None):
        super().__init__(parent)
        self.bridge = bridge
        self.measurement: Measurement | None = None
        self._running = 0

    @property
    def busy(self) -> bool:
        return self._running > 0

    def _start(self, what: str, fn, *args, on_done=None) -> bool:
        self._running += 1
        if self._running == 1:
            self.busyChanged.emit(True)

        def done(res):
            self._end()
            if on_done is not None:
                on_done(res)
            self.finished.emit(what, res)

        def failed(msg):
            self._end()
            self.failed.emit(what, msg)

        run_task(fn, *args, done=done, failed=failed, name=what, owner=self)
        return True

    def _end(self) -> None:
        self._running -= 1
        if self._running == 0:
            self.busyChanged.emit(False)

    def _need(self, what: str) -> Measurement | None:
        if self.measurement is None:
            self.failed.emit(what, "no measurement yet: run a scan or open a session first")
        return self.measurement

    # -- exports -----------------------------------------------------------------------------
    def export_cloud(self, path) -> bool:
        """PLY point cloud (grey, normals, quality) or STL mesh, by suffix."""
        m = self._need("export")
        if m is None:
            return False
        path = Path(path)
        if path.suffix.lower() not in EXPORT_SUFFIXES:
            self.failed.emit("export", f"unknown export format {path.suffix!r} (use .ply or .stl)")
            return False
        sc = m.scan
        return self._start("export", lambda: (path, export_scan(
            path, sc.points, sc.valid, texture=sc.texture, quality=sc.corr.quality,
            sensor_max=m.sensor_max)))

    def export_report(self, path, snapshot=None, section=None, picks=None,
                      both: bool = False) -> bool:
        """HTML or PDF report by suffix, or ``both`` (the same name with .html and .pdf);
        ``snapshot``: RGB array of the 3D view, taken on the GUI thread beforehand. The
        result is the list of files written."""
        m = self._need("report")
        if m is None:
            return False
        path = Path(path)
        if path.suffix.lower() not in REPORT_SUFFIXES:
            self.failed.emit("report", f"unknown report format {path.suffix!r} (use .html or .pdf)")
            return False

        def work():
            from .report_content import build_report

            rep = build_report(m, snapshot=snapshot, section=section, picks=picks)
            targets = [path.with_suffix(".html"), path.with_suffix(".pdf")] if both else [path]
            for t in targets:
                (rep.write_pdf if t.suffix.lower() == ".pdf" else rep.write_html)(t)
            return targets
        return self._start("report", work)

    # -- sessions -----------------------------------------------------------------------------
    def save_session(self, path) -> bool:
        m = self._need("session")
        if m is None:
            return False
        engine = self.bridge.engine if self.bridge is not None else None
        return self._start("session", lambda: m.save_session(Path(path), engine=engine))

    def open_session(self, path, options: ProcessOptions | None = None) -> bool:
        return self._start("open", Measurement.from_session, Path(path), 0, options,
                           on_done=self._loaded)

    def reprocess(self, options: ProcessOptions, rig=None) -> bool:
        m = self._need("reprocess")
        if m is None:
            return False
        return self._start("reprocess", m.reprocess, options, rig, on_done=self._loaded)

    def _loaded(self, m) -> None:
        self.measurement = m
        self.measurementLoaded.emit(m)
