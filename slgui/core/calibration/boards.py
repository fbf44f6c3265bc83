"""Calibration target descriptions: chessboard, asymmetric circle grid, ChArUco, dot grid.

A :class:`BoardSpec` names the target and gives the 3D positions of its features in the
board frame (millimetres, board plane ``Z = 0``). The command-line form is

=============================================  ==============================================
``checker:COLSxROWS:SQUARE_MM``                chessboard, COLS x ROWS *inner* corners
``circles:COLSxROWS:PITCH_MM``                 asymmetric circle grid (OpenCV layout: circle
                                               ``(i, j)`` at ``((2 j + i % 2) p, i p)``, so
                                               circles in one row are ``2 p`` apart)
``charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT``  ChArUco board of COLS x ROWS *squares*
                                               (``(COLS-1) x (ROWS-1)`` corners), DICT an
                                               OpenCV name such as ``DICT_6X6_250`` or its
                                               number
``dots:COLSxROWS:PITCH_MM``                    symmetric dot grid (thesis ch. 5 micro target)
=============================================  ==============================================

Feature ``k`` of a board is the ``k``-th object point; detections carry these ids so
partially seen boards (ChArUco) and full boards share one representation.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["BoardSpec", "BOARD_KINDS", "aruco_dictionary"]

BOARD_KINDS = ("checker", "circles", "charuco", "dots")

_SPEC_HELP = ("board spec must be checker:COLSxROWS:SQUARE_MM, circles:COLSxROWS:PITCH_MM, "
              "dots:COLSxROWS:PITCH_MM or charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT")


def aruco_dictionary(name: str | int):
    """OpenCV predefined ArUco dictionary from its name (``DICT_6X6_250``) or number."""
    if isinstance(name, (int, np.integer)) or str(name).isdigit():
        idx = int(name)
    else:
        key = str(name).upper()
        if not key.startswith("DICT_"):
            key = "DICT_" + key
        if not hasattr(cv2.aruco, key):
            raise ValueError(f"unknown ArUco dictionary {name!r} (use e.g. DICT_6X6_250)")
        idx = int(getattr(cv2.aruco, key))
    try:
        return cv2.aruco.getPredefinedDictionary(idx)
    except cv2.error:
        raise ValueError(f"unknown ArUco dictionary number {idx}") from None


@dataclass(frozen=True)
class BoardSpec:
    """A planar calibration target; ``cols`` x ``rows`` as in the spec string."""

    kind: str
    cols: int
    rows: int
    pitch: float                # square size (checker, charuco) or grid pitch (circles, dots), mm
    marker: float = 0.0         # charuco: marker side, mm
    dictionary: str = ""        # charuco: ArUco dictionary name

    def __post_init__(self):
        if self.kind not in BOARD_KINDS:
            raise ValueError(f"unknown board kind {self.kind!r}; choose from {', '.join(BOARD_KINDS)}")
        if int(self.cols) != self.cols or int(self.rows) != self.rows:
            raise ValueError("board columns and rows must be integers")
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "rows", int(self.rows))
        minimum = 3 if self.kind == "charuco" else 2
        if self.cols < minimum or self.rows < minimum:
            raise ValueError(f"{self.kind} board needs at least {minimum}x{minimum}, got "
                             f"{self.cols}x{self.rows}")
        if not (np.isfinite(self.pitch) and self.pitch > 0):
            raise ValueError(f"board pitch/square size must be > 0 mm, got {self.pitch}")
        if self.kind == "checker" and self.cols == self.rows:
            # OpenCV cannot orient a square chessboard: corner order would be ambiguous.
            raise ValueError("chessboard needs different corner counts along its two sides "
                             f"(got {self.cols}x{self.rows}); a square board has no unique "
                             "orientation")
        if self.kind == "charuco":
            if not 0 < self.marker < self.pitch:
                raise ValueError(f"ChArUco marker size must be between 0 and the square size "
                                 f"({self.pitch} mm), got {self.marker}")
            aruco_dictionary(self.dictionary)

    # -- parsing -----------------------------------------------------------------------
    @classmethod
    def parse(cls, text: str) -> "BoardSpec":
        parts = str(text).strip().split(":")
        kind = parts[0].lower()
        if kind in ("chessboard", "checkerboard", "chess"):
            kind = "checker"
        if kind not in BOARD_KINDS:
            raise ValueError(f"{_SPEC_HELP}; got {text!r}")
        want = 5 if kind == "charuco" else 3
        if len(parts) != want:
            raise ValueError(f"{_SPEC_HELP}; got {text!r}")
        m = re.fullmatch(r"(\d+)[xX](\d+)", parts[1])
        if not m:
            raise ValueError(f"board size must be COLSxROWS like 9x6, got {parts[1]!r}")
        try:
            pitch = float(parts[2])
            marker = float(parts[3]) if kind == "charuco" else 0.0
        except ValueError:
            raise ValueError(f"board sizes must be numbers in mm; got {text!r}") from None
        dictionary = parts[4] if kind == "charuco" else ""
        return cls(kind, int(m.group(1)), int(m.group(2)), pitch, marker, dictionary)

    def __str__(self) -> str:
        base = f"{self.kind}:{self.cols}x{self.rows}:{self.pitch:g}"
        if self.kind == "charuco":
            base += f":{self.marker:g}:{self.dictionary}"
        return base

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "cols": self.cols, "rows": self.rows, "pitch_mm": self.pitch,
             "spec": str(self)}
        if self.kind == "charuco":
            d.update(marker_mm=self.marker, dictionary=self.dictionary)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "BoardSpec":
        try:
            return cls(d["kind"], d["cols"], d["rows"], float(d["pitch_mm"]),
                       float(d.get("marker_mm", 0.0)), d.get("dictionary", ""))
        except KeyError as e:
            raise ValueError(f"board: missing key {e.args[0]!r}") from None

    # -- geometry ----------------------------------------------------------------------
    @property
    def pattern_size(self) -> tuple[int, int]:
        """``(points per row, rows)`` of the feature grid as OpenCV's detectors take it."""
        if self.kind == "charuco":
            return (self.cols - 1, self.rows - 1)
        return (self.cols, self.rows)

    @property
    def n_points(self) -> int:
        a, b = self.pattern_size
        return a * b

    @property
    def spacing(self) -> float:
        """Smallest distance between neighbouring features in mm."""
        if self.kind == "circles":
            return float(np.sqrt(2.0) * self.pitch)
        return float(self.pitch)

    def object_points(self) -> np.ndarray:
        """Feature positions ``(n_points, 3)`` float64 in the board frame, mm, ``Z = 0``."""
        nx, ny = self.pattern_size
        j, i = np.meshgrid(np.arange(nx), np.arange(ny))
        j, i = j.ravel().astype(np.float64), i.ravel().astype(np.float64)
        if self.kind == "circles":
            x, y = (2 * j + (i % 2)) * self.pitch, i * self.pitch
        elif self.kind == "charuco":
            x, y = (j + 1) * self.pitch, (i + 1) * self.pitch
        else:
            x, y = j * self.pitch, i * self.pitch
        return np.stack([x, y, np.zeros_like(x)], axis=1)

    def charuco_board(self):
        """The matching ``cv2.aruco.CharucoBoard`` (charuco boards only)."""
        if self.kind != "charuco":
            raise ValueError(f"{self.kind} board is not a ChArUco board")
        return cv2.aruco.CharucoBoard((self.cols, self.rows), float(self.pitch),
                                      float(self.marker), aruco_dictionary(self.dictionary))
