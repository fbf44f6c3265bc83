"""Find calibration-target features in an image, refined to sub-pixel accuracy.

Chessboard corners come from OpenCV's detector (falling back to the sector-based
``findChessboardCornersSB``) and are refined with ``cornerSubPix`` using a window scaled
to the corner spacing; circle and dot centres come from ``findCirclesGrid``; ChArUco
corners from ``cv2.aruco.CharucoDetector`` (marker refinement on). The dot grid uses
``slgui.core.calibration.dotgrid`` (sub-pixel ellipse centres, eccentricity-bias
correction), with OpenCV's symmetric circle grid as a fallback.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .boards import BoardSpec
from .dotgrid import find_dot_grid

__all__ = ["Detection", "BoardNotFoundError", "detect_board", "to_gray8", "subpix_half_window"]

MIN_CHARUCO_CORNERS = 6


class BoardNotFoundError(ValueError):
    """The calibration target was not found in an image."""


@dataclass(frozen=True, eq=False)
class Detection:
    """Features of one board found in one image.

    ``ids`` index :meth:`BoardSpec.object_points`; ``points`` are pixel positions
    ``(n, 2)`` float64 (OpenCV convention, pixel centres at integers).
    """

    board: BoardSpec
    ids: np.ndarray
    points: np.ndarray
    image_size: tuple[int, int]          # (width, height)

    @property
    def object_points(self) -> np.ndarray:
        return self.board.object_points()[self.ids]

    @property
    def n(self) -> int:
        return int(self.ids.size)

    @property
    def complete(self) -> bool:
        return self.n == self.board.n_points


def to_gray8(image: np.ndarray) -> np.ndarray:
    """Any camera frame (gray/colour, 8/16-bit or float) -> contiguous uint8 gray."""
    img = np.asarray(image)
    if img.ndim == 3:
        if img.shape[2] == 1:
            img = img[..., 0]
        elif img.shape[2] in (3, 4):
            code = cv2.COLOR_BGR2GRAY if img.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
            img = cv2.cvtColor(img, code)
        else:
            raise ValueError(f"image has {img.shape[2]} channels; expected 1, 3 or 4")
    if img.ndim != 2 or img.size == 0:
        raise ValueError(f"image must be a 2D array (H, W), got shape {img.shape}")
    if img.dtype == np.uint8:
        return np.ascontiguousarray(img)
    f = img.astype(np.float64)
    if not np.isfinite(f).all():
        f = np.nan_to_num(f, nan=0.0, posinf=0.0, neginf=0.0)
    lo, hi = np.percentile(f, (0.1, 99.9))
    if hi <= lo:
        hi = lo + 1.0
    return np.clip(np.rint((f - lo) * (255.0 / (hi - lo))), 0, 255).astype(np.uint8)


def _min_spacing(points: np.ndarray, pattern_size: tuple[int, int]) -> float:
    nx, ny = pattern_size
    g = points.reshape(ny, nx, 2)
    d = [np.linalg.norm(np.diff(g, axis=1), axis=2).ravel(),
         np.linalg.norm(np.diff(g, axis=0), axis=2).ravel()]
    return float(np.concatenate(d).min())


def subpix_half_window(spacing_px: float, max_half: int = 11) -> int:
    """Half-size of the ``cornerSubPix`` window for corners ``spacing_px`` apart.

    Half the spacing keeps the window inside the neighbouring squares' edges; the
    OpenCV samples' 11 is the upper bound (their calibration result is reproduced).
    """
    return int(np.clip(round(0.5 * spacing_px), 2, max_half))


def _detect_checker(gray: np.ndarray, board: BoardSpec, max_half: int,
                    blur: float = 0.0) -> np.ndarray | None:
    size = board.pattern_size
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, size, flags=flags)
    if ok:
        pts = corners.reshape(-1, 2).astype(np.float32)
        if max_half <= 0:      # keep the detector's own refinement (OpenCV sample default)
            return pts.astype(np.float64)
        half = subpix_half_window(_min_spacing(pts.astype(np.float64), size), max_half)
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01)
        src = gray if blur <= 0 else cv2.GaussianBlur(gray.astype(np.float32), (0, 0), blur)
        pts = cv2.cornerSubPix(src, pts.reshape(-1, 1, 2), (half, half), (-1, -1), crit)
        return pts.reshape(-1, 2).astype(np.float64)
    ok, corners = cv2.findChessboardCornersSB(
        gray, size, flags=cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE
        | cv2.CALIB_CB_ACCURACY)
    if ok:
        return corners.reshape(-1, 2).astype(np.float64)
    return None


def _blob_detector(gray: np.ndarray, board: BoardSpec, dark: bool):
    p = cv2.SimpleBlobDetector_Params()
    h, w = gray.shape
    p.filterByColor = True
    p.blobColor = 0 if dark else 255
    p.minArea = 9.0
    p.maxArea = float(h * w) / max(4.0, board.n_points * 2.0)
    p.filterByConvexity = False
    p.filterByInertia = True
    p.minInertiaRatio = 0.05
    p.minDistBetweenBlobs = 3.0
    return cv2.SimpleBlobDetector_create(p)


def _detect_circles(gray: np.ndarray, board: BoardSpec) -> np.ndarray | None:
    symmetric = board.kind == "dots"
    flags = cv2.CALIB_CB_SYMMETRIC_GRID if symmetric else cv2.CALIB_CB_ASYMMETRIC_GRID
    for dark in (True, False):
        det = _blob_detector(gray, board, dark)
        ok, centers = cv2.findCirclesGrid(gray, board.pattern_size, flags=flags,
                                          blobDetector=det)
        if not ok and symmetric:
            ok, centers = cv2.findCirclesGrid(gray, board.pattern_size,
                                              flags=flags | cv2.CALIB_CB_CLUSTERING,
                                              blobDetector=det)
        if ok:
            return centers.reshape(-1, 2).astype(np.float64)
    return None


def _detect_dots(gray: np.ndarray, board: BoardSpec) -> np.ndarray | None:
    """The micro engineer's dot-grid detector (ray-edge ellipse fits, eccentricity bias
    corrected), falling back to OpenCV's symmetric circle-grid finder."""
    pts = find_dot_grid(gray, board.pattern_size, board.pitch)
    if pts is not None:
        return np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    return _detect_circles(gray, board)


def _detect_charuco(gray: np.ndarray, board: BoardSpec) -> tuple[np.ndarray, np.ndarray] | None:
    cp = cv2.aruco.CharucoParameters()
    cp.tryRefineMarkers = True
    dp = cv2.aruco.DetectorParameters()
    dp.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    det = cv2.aruco.CharucoDetector(board.charuco_board(), cp, dp)
    corners, ids, _, _ = det.detectBoard(gray)
    if ids is None or len(ids) < MIN_CHARUCO_CORNERS:
        return None
    ids = ids.ravel().astype(np.int64)
    order = np.argsort(ids)
    return ids[order], corners.reshape(-1, 2).astype(np.float64)[order]


def detect_board(image: np.ndarray, board: BoardSpec, max_subpix_half: int = 11,
                 what: str = "image", subpix_blur: float = 0.0) -> Detection:
    """Find ``board`` in ``image`` (any dtype) and return sub-pixel feature positions.

    Chessboard corners are refined by ``cornerSubPix`` with a half-window of half the
    corner spacing, at most ``max_subpix_half`` px; ``max_subpix_half=0`` keeps
    ``findChessboardCorners``' own refinement (to reproduce tools that skip the step).
    ``subpix_blur`` > 0 (sigma, px) refines on a Gaussian-smoothed image: less sensitive
    to aliased or noisy edges (0 = OpenCV's behaviour, which the published results use).

    Raises :class:`BoardNotFoundError` (a ``ValueError``) naming ``what`` when the
    board is not found.
    """
    gray = to_gray8(image)
    h, w = gray.shape
    ids = None
    if board.kind == "checker":
        pts = _detect_checker(gray, board, max_subpix_half, subpix_blur)
    elif board.kind == "circles":
        pts = _detect_circles(gray, board)
    elif board.kind == "dots":
        pts = _detect_dots(gray, board)
    else:
        found = _detect_charuco(gray, board)
        pts = None if found is None else found[1]
        ids = None if found is None else found[0]
    if pts is None:
        raise BoardNotFoundError(f"{what}: {board} board not found")
    if ids is None:
        ids = np.arange(board.n_points, dtype=np.int64)
    return Detection(board=board, ids=ids, points=pts, image_size=(w, h))
