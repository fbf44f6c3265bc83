"""What the calibration wizard's pages share (Qt-free): one calibration session per run.

The macro path fills ``session`` (a :class:`~slgui.core.calibration.CalibrationSession`)
pose by pose, ``result`` on solve, ``verify`` on the check scan; the micro path fills
``reference`` (stage-moved dot-grid volume), ``micro`` (the microscope calibration) and
``verify``. ``rig()`` is what the save page writes; ``unsaved`` tells the wizard whether
closing must ask first.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field

from ...core.calibration import BoardSpec, CalibrationSession
from ...core.patterns import PatternSet, make_preset
from ...core.rig import Rig

__all__ = ["WizardState", "MACRO", "MICRO", "DEFAULT_BOARD", "CALIBRATION_PRESET"]

MACRO, MICRO = "macro", "micro"
DEFAULT_BOARD = "checker:9x6:8"
CALIBRATION_PRESET = "multifreq-xy"      # codes both projector axes (u and v)


@dataclass
class WizardState:
    path: str = MACRO
    board: BoardSpec = field(default_factory=lambda: BoardSpec.parse(DEFAULT_BOARD))
    preset: str = CALIBRATION_PRESET
    projector_size: tuple[int, int] | None = None
    lut: object = None                     # IntensityLUT from the intensity page
    use_lut: bool = True
    session: CalibrationSession | None = None
    result: object = None                  # SessionResult
    verify: dict | None = None             # what the verification scan measured
    focus0: float = 0.0                    # micro: in-focus position at stage z = 0 (mm)
    reference: object = None               # micro: ReferenceVolume
    micro: object = None                   # micro: MicroCalibration
    saved_path: str | None = None
    _saved_rig: Rig | None = None
    poses_placed: int = 0                  # twin: board poses used so far

    # -- patterns and session ------------------------------------------------------------
    def pattern_set(self) -> PatternSet:
        if self.projector_size is None:
            raise ValueError("projector size unknown: connect a rig first")
        w, h = self.projector_size
        ps = make_preset(self.preset, w, h)
        if self.lut is not None and self.use_lut:
            ps = ps.with_lut(self.lut.to_dict())
        return ps

    def new_session(self, board: BoardSpec | str | None = None) -> CalibrationSession:
        """Start over with ``board`` (all poses and results are dropped)."""
        if board is not None:
            self.board = board if isinstance(board, BoardSpec) else BoardSpec.parse(str(board))
        self.session = CalibrationSession(self.board, self.pattern_set(),
                                          projector_size=self.projector_size)
        self.result = None
        self.verify = None
        return self.session

    def ensure_session(self) -> CalibrationSession:
        if self.session is None or self.session.board != self.board:
            return self.new_session()
        return self.session

    # -- results ---------------------------------------------------------------------------
    def rig(self) -> Rig | None:
        """The calibrated rig of the current path (None before a solve)."""
        if self.path == MICRO:
            rig = None if self.micro is None else self.micro.rig()
        else:
            rig = None if self.result is None else self.result.rig
        if rig is None:
            return None
        extra = dict(rig.extra)
        cal = dict(extra.get("calibration", {}))
        cal["wizard"] = {"path": self.path,
                         "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        if self.verify is not None:
            cal["verify"] = {k: v for k, v in self.verify.items() if not k.startswith("_")}
        extra["calibration"] = cal
        if self.lut is not None and self.use_lut:
            extra["intensity_lut"] = self.lut.to_dict()
        return rig.with_(extra=extra)

    @property
    def solved(self) -> bool:
        return (self.micro if self.path == MICRO else self.result) is not None

    @property
    def unsaved(self) -> bool:
        """A solved calibration exists that was not written (or changed since)."""
        if not self.solved:
            return False
        cur = self.micro if self.path == MICRO else self.result
        return self._saved_rig is not cur

    def mark_saved(self, path: str) -> None:
        self.saved_path = str(path)
        self._saved_rig = self.micro if self.path == MICRO else self.result
