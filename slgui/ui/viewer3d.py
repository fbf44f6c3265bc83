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
        return 250_000
    return 2_000_000


class PointCloudViewer(QWidget):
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
        self.reset_btn.setToolTip("Look along the camera's optical axis again")
        self.reset_btn.clicked.connect(self.reset_view)
        bar.addWidget(self.reset_btn)
        bar.addStretch(1)
        lay.addLayout(bar)

        split = QSplitter(Qt.Orientation.Horizontal)
        self.plotter = QtInteractor(split)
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
            try:
                import pyvista as pv

                self._budget_auto = default_budget(pv.GPUInfo().renderer)
            except Exception as e:        # no GL info: be conservative
                log.info("GPU info unavailable (%s): software budget", e)
                self._budget_auto = 250_000
        return self._budget_auto

    def set_measurement(self, m) -> None:
        self.measurement = m
        self.data = m.cloud
        self.picks.clear()
        self.pick_table.clear()
        self.section.clear()
        self.measure_label.setText("")
        self._set_truth_enabled()
        if self.ref_combo.currentData() in ("plane", "sphere"):
            self._apply_reference(self.ref_combo.currentData())
        elif self.ref_combo.currentData() == "truth" and not self._apply_reference("truth"):
            self.ref_combo.setCurrentIndex(0)
        self.refresh(reset_camera=True)

    def _set_truth_enabled(self) -> None:
        i = self.ref_combo.findData("truth")
        self.ref_combo.model().item(i).setEnabled(self._truth() is not None)

    def _truth(self):
        """Ground truth of the twin, when the current measurement came from it."""
        b = self.bridge
        m = self.measurement
        if b is None or m is None or m.session_path is not None or b.bench is None:
            return None
        try:
            view = b.bench.view()
        except ValueError:
            return None
        if view.points.shape[:2] != m.cloud.shape:
            return None
        return view

    def refresh(self, reset_camera: bool = False) -> None:
        """(Re)draw the decimated cloud with the current colour mode."""
        if self.data is None:
            return
        import pyvista as pv

        mode = self.color_combo.currentData()
        self.display = dec = self.data.decimate(self.budget())
        try:
            scal = self.data.scalars(mode, dec.rows, dec.cols)
        except ValueError as e:
            self.errorOccurred.emit(str(e))
            self.color_combo.blockSignals(True)
            self.color_combo.setCurrentIndex(self.color_combo.findData("height"))
            self.color_combo.blockSignals(False)
            mode = "height"
            scal = self.data.scalars(mode, dec.rows, dec.cols)
        cloud = pv.PolyData(dec.points)
        cloud.point_data[mode] = scal
        if self._actor is not None:
            self.plotter.remove_actor(self._actor, render=False)
        clim = None
        finite = scal[np.isfinite(scal)]
        if finite.size:
            lo, hi = np.percentile(finite, [0.5, 99.5])
            if mode == "error":
                m = max(abs(lo), abs(hi), 1e-6)
                lo, hi = -m, m
            clim = (float(lo), float(hi if hi > lo else lo + 1e-6))
        self._actor = self.plotter.add_mesh(
            cloud, scalars=mode, cmap=_CMAPS[mode], clim=clim, point_size=self.point_size.value(),
            render_points_as_spheres=False, nan_color="#7f8a96", pickable=True,
            scalar_bar_args={"title": _BAR_TITLES[mode], "color": "white", "fmt": "%.3g",
                             "vertical": True, "position_x": 0.86, "position_y": 0.12,
                             "height": 0.76, "width": 0.05, "title_font_size": 14,
                             "label_font_size": 12}, render=False, reset_camera=False)
        self.info.setText(f"showing {len(dec):,} of {self.data.count:,} points"
                          + (f" (every {dec.stride}. pixel)" if dec.stride > 1 else ""))
        if reset_camera or self.reset_view_camera:
            self.reset_view_camera = False
            self.reset_view(render=False)
        self._draw_picks(render=False)
        self.plotter.render()

    def reset_view(self, render: bool = True) -> None:
        """Look along the camera's optical axis (the sensor's own view), whole cloud in view."""
        if self.data is None:
            return
        lo, hi = self.data.bounds()
        c = (lo + hi) / 2
        self.plotter.camera_position = [(0.0, 0.0, 0.0), tuple(c), (0.0, -1.0, 0.0)]
        self.plotter.reset_camera(render=False)
        if render:
            self.plotter.render()

    # -- colour and reference -----------------------------------------------------------------------
    def set_color_mode(self, mode: str) -> None:
        i = self.color_combo.findData(mode)
        if i < 0:
            raise ValueError(f"unknown colour mode {mode!r}")
        self.color_combo.setCurrentIndex(i)

    def _color_changed(self, _i: int) -> None:
        if self.color_combo.currentData() == "error" and self.data is not None \
                and self.data.reference is None:
            if not self._apply_reference("plane"):
                return
            self.ref_combo.setCurrentIndex(self.ref_combo.findData("plane"))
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
        if self.set_reference(kind, path) and kind != "none":
            self.set_color_mode("error")

    def set_reference(self, kind: str, path=None) -> bool:
        i = self.ref_combo.findData(kind)
        if i >= 0:
            self.ref_combo.setCurrentIndex(i)
        ok = self._apply_reference(kind, path)
        if ok:
            if kind == "none" and self.color_combo.currentData() == "error":
                self.set_color_mode("height")
            else:
                self.refresh()
        return ok

    def _apply_reference(self, kind: str, path=None) -> bool:
        if self.data is None:
            return False
        try:
            if kind == "none":
                self.data.reference = None
            elif kind == "plane":
                self.data.reference = PlaneReference.fit_to(self.data)
            elif kind == "sphere":
                self.data.reference = SphereReference.fit_to(self.data)
            elif kind == "file":
                self.data.reference = CloudReference.from_file(path)
            elif kind == "truth":
                view = self._truth()
                if view is None:
                    raise ValueError("twin ground truth is only available for live scans on a twin rig")
                self.data.reference = GroundTruthReference(view.points, view.valid)
            else:
                raise ValueError(f"unknown reference {kind!r}")
        except (ValueError, OSError) as e:
            self.errorOccurred.emit(f"reference: {e}")
            self.ref_combo.setCurrentIndex(0)
            self.data.reference = None
            return False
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
            self.plotter.render()

    # -- output -----------------------------------------------------------------------------------------
    def snapshot(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """RGB image of the current view (for reports)."""
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True, window_size=size))

    def save_screenshot(self, path) -> None:
        self.plotter.render()
        self.plotter.screenshot(str(path))

    def close_viewer(self) -> None:
        try:
            self.plotter.close()
        except Exception as e:      # VTK teardown must never crash the app
            log.info("closing the 3D viewer: %s", e)
