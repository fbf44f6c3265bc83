"""3D viewer (pyvistaqt): the point cloud coloured by height, depth, texture, quality or
error against a reference; point picking with coordinates, distance between two picks and
a section profile along the line between two picks.

Big scans stay interactive: the viewer draws a regular pixel-stride subset within a point
budget (default from the OpenGL renderer: software rendering gets fewer points) while every
measurement — picks, distances, sections, exports — uses the full-resolution grid.
Right-click picks a point (left drag rotates, wheel zooms, middle drag pans).
"""
from __future__ import annotations

import logging
import time

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtWidgets import (QFileDialog, QHBoxLayout, QLabel, QPushButton, QSplitter,
                               QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget)
from PySide6.QtCore import Qt

from .cloud_data import (COLOR_MODES, CloudReference, GroundTruthReference, PlaneReference,
                         SphereReference)
from .fields import MARGIN, SPACING, combo, ispin
from .icons import icon
from .section_plot import SectionPlot
from .tasks import run_task

__all__ = ["PointCloudViewer", "BUDGETS", "default_budget"]

log = logging.getLogger("slgui.ui.viewer3d")

BUDGETS = (("auto", 0), ("100 k points", 100_000), ("300 k points", 300_000),
           ("1 M points", 1_000_000), ("all points", 50_000_000))
_CMAPS = {"height": "viridis", "depth": "viridis_r", "texture": "gray", "quality": "inferno",
          "error": "coolwarm"}
_SHORT = {"height": "Height", "depth": "Depth z", "texture": "Texture", "quality": "Modulation",
          "error": "Error"}
_BAR_TITLES = {"height": "height (mm)", "depth": "z (mm)", "texture": "grey (DN)",
               "quality": "modulation (DN)", "error": "error (mm)"}
_REFS = (("no reference", "none"), ("best-fit plane", "plane"), ("best-fit sphere", "sphere"),
         ("reference file…", "file"), ("twin ground truth", "truth"))
_MODES = (("Rotate", "none"), ("Pick point", "pick"), ("Distance", "distance"),
          ("Section", "section"))


def default_budget(renderer: str) -> int:
    """Display budget for an OpenGL renderer string (software renderers get fewer points)."""
    r = renderer.lower()
    if any(s in r for s in ("llvmpipe", "softpipe", "swrast", "software")):
        return 150_000
    return 2_000_000


def _prepare(data, mode: str, budget: int) -> dict:
    """Worker thread: the displayed subset, its colours and colour range."""
    dec = data.decimate(budget)
    err = ""
    try:
        scal = data.scalars(mode, dec.rows, dec.cols)
    except ValueError as e:
        err, mode = str(e), "height"
        scal = data.scalars(mode, dec.rows, dec.cols)
    clim = None
    finite = scal[np.isfinite(scal)]
    if finite.size:
        lo, hi = np.percentile(finite, [0.5, 99.5])
        if mode == "error":
            m = max(abs(lo), abs(hi), 1e-6)
            lo, hi = -m, m
        clim = (float(lo), float(hi if hi > lo else lo + 1e-6))
    P = dec.points
    return {"display": dec, "mode": mode, "scalars": scal, "clim": clim, "error": err,
            "bounds": (P.min(axis=0), P.max(axis=0)) if len(P) else None}


def _truth_reference(view) -> GroundTruthReference:
    return GroundTruthReference(view.points, view.valid)


class PointCloudViewer(QWidget):
    drawn = Signal()                   # a (re)draw finished
    picked = Signal(object)            # np.ndarray (3,) mm of the full-resolution point
    measured = Signal(str)             # distance / section summary text
    errorOccurred = Signal(str)

    def __init__(self, parent=None, bridge=None):
        super().__init__(parent)
        from pyvistaqt import QtInteractor

        self.bridge = bridge
        self.measurement = None
        self.data = None
        self.display = None
        self.picks: list[tuple[int, int]] = []
        self._budget_auto: int | None = None
        self._actor = None
        self._gen = 0
        self._bounds = None
        self.render_times: list[tuple[float, float]] = []   # (start, end) of recent renders
        self._pick_actor = None
        self._line_actor = None
        self.last_distance: float | None = None

        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)
        bar = QHBoxLayout()
        bar.setSpacing(SPACING)
        bar.addWidget(QLabel("Colour"))
        self.color_combo = combo([(_SHORT[k], k) for k in COLOR_MODES], "height",
                                 tip="What the colours show: " + "; ".join(COLOR_MODES.values()))
        self.color_combo.currentIndexChanged.connect(self._color_changed)
        bar.addWidget(self.color_combo)
        self.ref_combo = combo(_REFS, "none", tip="Reference for the error colouring and the "
                                                  "report's error statistics")
        self.ref_combo.activated.connect(self._ref_chosen)
        bar.addWidget(self.ref_combo)
        bar.addSpacing(10)
        bar.addWidget(QLabel("Display"))
        self.budget_combo = combo(BUDGETS, 0, tip="Points drawn (a regular subset of the scan); "
                                                  "measurements and exports use every point")
        self.budget_combo.currentIndexChanged.connect(lambda _i: self.refresh())
        bar.addWidget(self.budget_combo)
        self.point_size = ispin(2, 1, 10, " px", "Drawn point size")
        self.point_size.valueChanged.connect(lambda _v: self.refresh())
        bar.addWidget(self.point_size)
        self.reset_btn = QPushButton(icon("reset-view"), "Reset view")
        self.reset_btn.setToolTip("Oblique view of the whole cloud")
        self.reset_btn.clicked.connect(lambda: self.reset_view(oblique=True))
        bar.addWidget(self.reset_btn)
        self.sensor_btn = QPushButton(icon("camera"), "Sensor view")
        self.sensor_btn.setToolTip("Look along the camera's optical axis (what the sensor sees)")
        self.sensor_btn.clicked.connect(lambda: self.reset_view(oblique=False))
        bar.addWidget(self.sensor_btn)
        bar.addStretch(1)
        lay.addLayout(bar)

        split = QSplitter(Qt.Orientation.Horizontal)
        self.plotter = QtInteractor(split, auto_update=False)   # render on demand only
        self.plotter.set_background("#20262d", top="#3b4652")
        self.plotter.add_axes(color="white")
        split.addWidget(self.plotter.interactor)
        side = QWidget()
        sl = QVBoxLayout(side)
        sl.setContentsMargins(0, 0, 0, 0)
        self.info = QLabel("")
        self.info.setObjectName("hint")
        self.info.setWordWrap(True)
        sl.addWidget(self.info)
        tools = QHBoxLayout()
        tools.addWidget(QLabel("Right-click"))
        self.mode_combo = combo(_MODES, "pick", tip="Right-click action: pick a point, measure "
                                                    "the distance between two points, or draw a "
                                                    "section between two points")
        self.mode_combo.currentIndexChanged.connect(lambda _i: self.clear_picks())
        tools.addWidget(self.mode_combo, 1)
        self.clear_btn = QPushButton("Clear")
        self.clear_btn.setToolTip("Remove picks, distance and section")
        self.clear_btn.clicked.connect(self.clear_picks)
        tools.addWidget(self.clear_btn)
        sl.addLayout(tools)
        self.pick_table = QTreeWidget()
        self.pick_table.setHeaderLabels(["#", "x (mm)", "y (mm)", "z (mm)", "pixel (u, v)"])
        self.pick_table.setRootIsDecorated(False)
        self.pick_table.setMinimumWidth(260)
        self.pick_table.setToolTip("Picked points (full-resolution coordinates, camera frame)")
        sl.addWidget(self.pick_table, 1)
        self.measure_label = QLabel("")
        self.measure_label.setObjectName("value")
        self.measure_label.setWordWrap(True)
        sl.addWidget(self.measure_label)
        self.section = SectionPlot()
        sl.addWidget(self.section, 2)
        split.addWidget(side)
        split.setStretchFactor(0, 1)
        split.setStretchFactor(1, 0)
        side.setMaximumWidth(420)
        split.setSizes([900, 330])
        lay.addWidget(split, 1)
        self.splitter = split

        self.plotter.enable_point_picking(callback=self._on_vtk_pick, use_picker=True,
                                          show_message=False, show_point=False,
                                          left_clicking=False, pickable_window=False)
        self.reset_view_camera = True

    # -- data -----------------------------------------------------------------------------------
    def budget(self) -> int:
        b = self.budget_combo.currentData()
        if b:
            return int(b)
        if self._budget_auto is None:
            self._budget_auto = default_budget(self.gl_renderer())
        return self._budget_auto

    def gl_renderer(self) -> str:
        """The OpenGL renderer string of the view (in-process query, no subprocess)."""
        try:
            caps = self.plotter.ren_win.ReportCapabilities() or ""
        except Exception as e:            # no GL context yet: be conservative
            log.info("OpenGL capabilities unavailable: %s", e)
            return "unknown software"
        for line in caps.splitlines():
            if "renderer string" in line.lower():
                return line.split(":", 1)[-1].strip()
        return "unknown software"

    def set_measurement(self, m) -> None:
        """Show measurement ``m``: decimation and colours are computed off the GUI thread,
        then drawn (``drawn`` is emitted)."""
        self.measurement = m
        self.data = m.cloud
        self.display = None
        self.picks.clear()
        self.pick_table.clear()
        self.section.clear()
        self.measure_label.setText("")
        self.info.setText(f"preparing {self.data.count:,} points…")
        kind = self.ref_combo.currentData()
        if kind in ("plane", "sphere", "truth"):
            self.set_reference(kind, reset_camera=True)
        else:
            if kind == "file" and self.data.reference is None:
                self.ref_combo.setCurrentIndex(0)
            self.refresh(reset_camera=True)

    def clear(self) -> None:
        """No cloud (e.g. a scan without valid points)."""
        self._gen += 1
        self.measurement = self.data = self.display = None
        self.clear_picks(render=False)
        if self._actor is not None:
            self.plotter.remove_actor(self._actor, render=False)
            self.plotter.remove_scalar_bar(render=False)
            self._actor = None
        self.info.setText("no points to show")
        self._render()

    def _truth(self):
        """Ground truth of the twin for the current live measurement (worker thread: the
        bench's lock may be held by the engine)."""
        b = self.bridge
        m = self.measurement
        if b is None or m is None or m.session_path is not None or b.bench is None:
            raise ValueError("twin ground truth is only available for live scans on a twin rig")
        view = b.bench.view()
        if view.points.shape[:2] != m.cloud.shape:
            raise ValueError("the twin's view does not match this scan's camera")
        return view

    def refresh(self, reset_camera: bool = False) -> None:
        """(Re)compute the displayed subset and colours off the GUI thread, then draw."""
        if self.data is None:
            return
        self._gen += 1
        gen, data = self._gen, self.data
        mode, budget = self.color_combo.currentData(), self.budget()
        run_task(_prepare, data, mode, budget, name="viewer", owner=self,
                 done=lambda prep: self._draw(gen, data, prep, reset_camera),
                 failed=lambda msg: self.errorOccurred.emit(f"3D view: {msg}"))

    def _render(self) -> None:
        t0 = time.monotonic()
        self.plotter.render()
        self.render_times.append((t0, time.monotonic()))
        del self.render_times[:-50]

    def _draw(self, gen: int, data, prep: dict, reset_camera: bool) -> None:
        import pyvista as pv
        import shiboken6

        if gen != self._gen or data is not self.data:
            return                       # a newer refresh is on its way (or closed)
        if not (shiboken6.isValid(self.point_size) and shiboken6.isValid(self.color_combo)):
            return                       # the window is being torn down under the task
        if prep["error"]:
            self.errorOccurred.emit(prep["error"])
            self.color_combo.blockSignals(True)
            self.color_combo.setCurrentIndex(self.color_combo.findData(prep["mode"]))
            self.color_combo.blockSignals(False)
        dec, mode = prep["display"], prep["mode"]
        self.display = dec
        cloud = pv.PolyData(dec.points)
        cloud.point_data["values"] = prep["scalars"]
        if self._actor is not None:
            self.plotter.remove_actor(self._actor, render=False)
            self.plotter.remove_scalar_bar(render=False)
        self._actor = self.plotter.add_mesh(
            cloud, scalars="values", cmap=_CMAPS[mode], clim=prep["clim"],
            point_size=self.point_size.value(), render_points_as_spheres=False,
            nan_color="#7f8a96", pickable=True, show_scalar_bar=False, render=False,
            reset_camera=False)
        self.plotter.add_scalar_bar(
            title=_BAR_TITLES[mode], mapper=self._actor.mapper, color="white", fmt="%.3g",
            vertical=True, position_x=0.86, position_y=0.12, height=0.76, width=0.05,
            title_font_size=14, label_font_size=12, render=False)
        self.info.setText(f"showing {len(dec):,} of {data.count:,} points"
                          + (f" (1 pixel in {dec.stride} along rows and columns)"
                             if dec.stride > 1 else ""))
        if reset_camera or self.reset_view_camera:
            self.reset_view_camera = False
            self._bounds = prep["bounds"]
            self.reset_view(render=False)
        self._draw_picks(render=False)
        self._render()
        self.drawn.emit()

    def reset_view(self, render: bool = True, oblique: bool = True) -> None:
        """Whole cloud in view: from the sensor's own viewpoint, turned 25° sideways and 20°
        down when ``oblique`` so relief reads as 3D."""
        if self.display is None and self._bounds is None:
            return
        lo, hi = self._bounds if self._bounds is not None else (
            self.display.points.min(axis=0), self.display.points.max(axis=0))
        c = (np.asarray(lo) + np.asarray(hi)) / 2
        ren = self.plotter.renderer            # the renderer's methods never render by themselves
        ren.camera_position = [(0.0, 0.0, 0.0), tuple(float(x) for x in c), (0.0, -1.0, 0.0)]
        if oblique:
            ren.camera.Azimuth(25.0)
            ren.camera.Elevation(-20.0)
            ren.camera.OrthogonalizeViewUp()
        ren.reset_camera(render=False)
        if render:
            self._render()

    # -- colour and reference -----------------------------------------------------------------------
    def set_color_mode(self, mode: str) -> None:
        i = self.color_combo.findData(mode)
        if i < 0:
            raise ValueError(f"unknown colour mode {mode!r}")
        self.color_combo.setCurrentIndex(i)

    def _color_changed(self, _i: int) -> None:
        if self.color_combo.currentData() == "error" and self.data is not None \
                and self.data.reference is None:
            self.set_reference("plane")          # error colours need a reference
            return
        self.refresh()

    def _ref_chosen(self, _i: int) -> None:
        kind = self.ref_combo.currentData()
        path = None
        if kind == "file":
            path, _ = QFileDialog.getOpenFileName(self, "Reference point cloud or mesh", "",
                                                  "Point clouds and meshes (*.ply *.stl)")
            if not path:
                self.ref_combo.setCurrentIndex(0)
                return
        self.set_reference(kind, path)

    def set_reference(self, kind: str, path=None, reset_camera: bool = False) -> bool:
        """Use a reference for the error colours: ``none``, ``plane``, ``sphere`` (fitted
        to the scan), ``file`` (``path``: .ply/.stl) or ``truth`` (twin ground truth).
        Fitting runs off the GUI thread; the view then switches to error colours."""
        if self.data is None:
            return False
        i = self.ref_combo.findData(kind)
        if i < 0:
            self.errorOccurred.emit(f"reference: unknown reference {kind!r}")
            return False
        self.ref_combo.setCurrentIndex(i)
        if kind == "none":
            self.data.reference = None
            if self.color_combo.currentData() == "error":
                self.color_combo.blockSignals(True)
                self.color_combo.setCurrentIndex(self.color_combo.findData("height"))
                self.color_combo.blockSignals(False)
            self.refresh(reset_camera)
            return True
        data = self.data
        build = {"plane": lambda: PlaneReference.fit_to(data),
                 "sphere": lambda: SphereReference.fit_to(data),
                 "file": lambda: CloudReference.from_file(path),
                 "truth": lambda: _truth_reference(self._truth())}[kind]

        def done(ref):
            if data is not self.data:
                return
            data.reference = ref
            if self.color_combo.currentData() != "error":
                self.color_combo.blockSignals(True)
                self.color_combo.setCurrentIndex(self.color_combo.findData("error"))
                self.color_combo.blockSignals(False)
            self.refresh(reset_camera)

        def failed(msg):
            self.errorOccurred.emit(f"reference: {msg}")
            self.ref_combo.setCurrentIndex(0)
            if data is self.data:
                data.reference = None
                self.refresh(reset_camera)
        self.info.setText(f"fitting the {kind} reference…")
        run_task(build, name="reference", done=done, failed=failed, owner=self)
        return True

    # -- picking --------------------------------------------------------------------------------------
    def _on_vtk_pick(self, point, picker=None) -> None:
        if self.display is None or point is None:
            return
        pid = picker.GetPointId() if picker is not None else -1
        if pid is None or pid < 0 or pid >= len(self.display):
            P = self.display.points
            pid = int(np.argmin(np.sum((P - np.asarray(point, np.float32)) ** 2, axis=1)))
        self.pick_index(int(pid))

    def pick_index(self, i: int) -> np.ndarray:
        """Pick displayed point ``i`` (what a right-click does)."""
        d = self.display
        return self.pick_pixel(int(d.rows[i]), int(d.cols[i]))

    def pick_pixel(self, row: int, col: int) -> np.ndarray:
        """Pick the full-resolution point of camera pixel ``(row, col)``."""
        if self.data is None:
            raise ValueError("no scan to pick from")
        p = self.data.point_at(row, col)
        mode = self.mode_combo.currentData()
        if mode == "none":
            self.mode_combo.setCurrentIndex(self.mode_combo.findData("pick"))
            mode = "pick"
        two = mode in ("distance", "section")
        if two and len(self.picks) >= 2:
            self.clear_picks(render=False)
        self.picks.append((row, col))
        it = QTreeWidgetItem([str(len(self.picks)), f"{p[0]:.4f}", f"{p[1]:.4f}", f"{p[2]:.4f}",
                              f"{col}, {row}"])
        self.pick_table.addTopLevelItem(it)
        for c in range(5):
            self.pick_table.resizeColumnToContents(c)
        if two and len(self.picks) == 2:
            self._measure(mode)
        self._draw_picks()
        self.picked.emit(p)
        return p

    def _measure(self, mode: str) -> None:
        a, b = self.picks[-2], self.picks[-1]
        pa, pb = self.data.point_at(*a), self.data.point_at(*b)
        d = pb - pa
        self.last_distance = float(np.linalg.norm(d))
        text = (f"distance {self.last_distance:.4f} mm   (dx {d[0]:+.4f}, dy {d[1]:+.4f}, "
                f"dz {d[2]:+.4f} mm)")
        if mode == "section":
            try:
                q = "error" if self.color_combo.currentData() == "error" else \
                    "depth" if self.color_combo.currentData() == "depth" else "height"
                prof = self.data.section(a, b, q)
                self.section.set_profile(prof)
            except ValueError as e:
                self.errorOccurred.emit(f"section: {e}")
        self.measure_label.setText(text)
        self.measured.emit(text)

    def clear_picks(self, render: bool = True) -> None:
        self.picks.clear()
        self.pick_table.clear()
        self.measure_label.setText("")
        self.last_distance = None
        self.section.clear()
        self._draw_picks(render=render)

    def _draw_picks(self, render: bool = True) -> None:
        import pyvista as pv

        for a in (self._pick_actor, self._line_actor):
            if a is not None:
                self.plotter.remove_actor(a, render=False)
        self._pick_actor = self._line_actor = None
        if self.data is not None and self.picks:
            P = np.array([self.data.point_at(r, c) for r, c in self.picks], np.float32)
            self._pick_actor = self.plotter.add_mesh(
                pv.PolyData(P), color="#ff3d7f", point_size=14, render_points_as_spheres=True,
                pickable=False, reset_camera=False, render=False)
            if len(P) >= 2:
                self._line_actor = self.plotter.add_mesh(
                    pv.Line(P[-2], P[-1]), color="#ffd54f", line_width=3, pickable=False,
                    reset_camera=False, render=False)
        if render:
            self._render()

    # -- output -----------------------------------------------------------------------------------------
    def snapshot(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """RGB image of the current view (for reports)."""
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True, window_size=size))

    def save_screenshot(self, path) -> None:
        self.plotter.render()
        self.plotter.screenshot(str(path))

    def close_viewer(self) -> None:
        self._gen += 1                   # drop draws still being prepared
        try:
            self.plotter.close()
        except Exception as e:      # VTK teardown must never crash the app
            log.info("closing the 3D viewer: %s", e)
