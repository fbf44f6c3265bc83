"""Projector protocol: resolution, show an image or a preloaded index, blank, sequences.

``show(image)`` returns once the image is on the projector (drivers with
``PRESENT_CONFIRM`` wait for the confirmation, others wait their documented settle time),
so the engine may trigger the camera right after it. Hardware sequencers (DLPC350) preload
images and then advance one pattern per trigger pulse (``start_sequence``).
"""
from __future__ import annotations

import abc
from typing import Sequence

import numpy as np

from .base import Device, check_timeout, locked
from .capabilities import ProjectorCaps
from .errors import DeviceStateError

__all__ = ["Projector", "SequenceTrigger"]


class SequenceTrigger:
    INTERNAL = "internal"   # the projector times itself (period from illumination settings)
    EXTERNAL = "external"   # one pattern per pulse on its trigger input
    ALL = (INTERNAL, EXTERNAL)


class Projector(Device):
    role = "projector"

    def __init__(self, name: str | None = None):
        super().__init__(name)
        self._preloaded: list[np.ndarray] = []
        self._sequence_running = False
        self._blank = True

    @abc.abstractmethod
    def capabilities(self) -> ProjectorCaps: ...

    @property
    @abc.abstractmethod
    def resolution(self) -> tuple[int, int]:
        """``(width, height)`` in projector pixels."""

    @property
    def bit_depth(self) -> int:
        return 8

    @property
    def is_blank(self) -> bool:
        return self._blank

    @property
    def sequence_running(self) -> bool:
        return self._sequence_running

    def _check_image(self, image) -> np.ndarray:
        img = np.asarray(image)
        w, h = self.resolution
        if img.ndim != 2 or img.shape != (h, w):
            raise ValueError(f"projector {self.name!r}: image shape {img.shape} does not match "
                             f"the {w}x{h} projector (expected ({h}, {w}))")
        if img.dtype.kind not in "ub":
            raise ValueError(f"projector image must be unsigned integers, got {img.dtype}")
        mx = (1 << self.bit_depth) - 1
        if img.size and int(img.max()) > mx:
            raise ValueError(f"projector image values exceed {mx} ({self.bit_depth} bit)")
        return img

    # -- immediate display -------------------------------------------------------------
    @locked
    def show(self, image, timeout_s: float = 2.0) -> None:
        """Display ``image`` ``(H, W)``; returns when it is presented (or raises a timeout)."""
        self._require_open()
        if ProjectorCaps.SHOW_IMAGE not in self.capabilities():
            raise ValueError(f"projector {self.name!r} cannot show arbitrary images; "
                             f"preload them and use show_index()")
        if self._sequence_running:
            raise DeviceStateError(f"projector {self.name!r}: stop the sequence before show()")
        img = self._check_image(image)
        t = check_timeout(timeout_s)
        self._do_show(img, t)
        self._blank = False

    @locked
    def show_index(self, index: int, timeout_s: float = 2.0) -> None:
        """Display preloaded image ``index``."""
        self._require_open()
        if not 0 <= int(index) < len(self._preloaded):
            raise ValueError(f"projector {self.name!r}: no preloaded image {index} "
                             f"({len(self._preloaded)} preloaded)")
        if self._sequence_running:
            raise DeviceStateError(f"projector {self.name!r}: stop the sequence before show_index()")
        self._do_show_index(int(index), check_timeout(timeout_s))
        self._blank = False

    @locked
    def blank(self, timeout_s: float = 2.0) -> None:
        """Black output (stops a running sequence first). Safe to call in any state."""
        if not self._opened:
            return
        if self._sequence_running:
            self.stop_sequence()
        self._do_blank(check_timeout(timeout_s))
        self._blank = True

    # -- preloaded sequences -----------------------------------------------------------
    @locked
    def preload(self, images: Sequence[np.ndarray]) -> int:
        """Store images for ``show_index``/``start_sequence``; returns how many."""
        self._require_open()
        if ProjectorCaps.PRELOAD not in self.capabilities():
            raise ValueError(f"projector {self.name!r} cannot preload images")
        if self._sequence_running:
            raise DeviceStateError(f"projector {self.name!r}: stop the sequence before preload()")
        imgs = [self._check_image(im) for im in images]
        if not imgs:
            raise ValueError("preload() needs at least one image")
        limit = self.max_preload()
        if len(imgs) > limit:
            raise ValueError(f"projector {self.name!r} holds at most {limit} images, "
                             f"got {len(imgs)}")
        self._do_preload(imgs)
        self._preloaded = imgs
        return len(imgs)

    def max_preload(self) -> int:
        return 4096

    @property
    def preloaded_count(self) -> int:
        return len(self._preloaded)

    @locked
    def start_sequence(self, order: Sequence[int], trigger: str = SequenceTrigger.EXTERNAL,
                       repeat: bool = False) -> None:
        """Run preloaded images in ``order``; ``external`` = one per trigger pulse."""
        self._require_open()
        caps = self.capabilities()
        if ProjectorCaps.SEQUENCE not in caps:
            raise ValueError(f"projector {self.name!r} has no hardware sequencer")
        if trigger not in SequenceTrigger.ALL:
            raise ValueError(f"sequence trigger must be one of {SequenceTrigger.ALL}, got {trigger!r}")
        if trigger == SequenceTrigger.EXTERNAL and ProjectorCaps.TRIGGER_INPUT not in caps:
            raise ValueError(f"projector {self.name!r} has no trigger input")
        order = [int(i) for i in order]
        if not order:
            raise ValueError("sequence order is empty")
        bad = [i for i in order if not 0 <= i < len(self._preloaded)]
        if bad:
            raise ValueError(f"sequence refers to images not preloaded: {bad[:5]}")
        if self._sequence_running:
            self.stop_sequence()
        self._do_start_sequence(order, trigger, bool(repeat))
        self._sequence_running = True
        self._blank = False

    @locked
    def stop_sequence(self) -> None:
        if self._sequence_running:
            try:
                self._do_stop_sequence()
            finally:
                self._sequence_running = False

    # -- illumination ------------------------------------------------------------------
    @property
    def illumination_us(self) -> float | None:
        with self._lock:
            return self._do_get_illumination() if self._opened else None

    @locked
    def set_illumination(self, illumination_us: float, period_us: float | None = None) -> None:
        """Per-pattern illumination (exposure) time and optional pattern period (µs)."""
        self._require_open()
        if ProjectorCaps.ILLUMINATION_TIME not in self.capabilities():
            raise ValueError(f"projector {self.name!r} has no settable illumination time")
        e = float(illumination_us)
        p = e if period_us is None else float(period_us)
        if not (e > 0 and p >= e):
            raise ValueError(f"illumination {e:g} us must be > 0 and <= period {p:g} us")
        self._do_set_illumination(e, p)

    @property
    def power(self) -> float | None:
        with self._lock:
            return self._do_get_power() if self._opened else None

    @locked
    def set_power(self, fraction: float) -> None:
        """LED/lamp power as a fraction 0..1 (thesis Table 19: 25 %)."""
        self._require_open()
        if ProjectorCaps.POWER not in self.capabilities():
            raise ValueError(f"projector {self.name!r} has no settable power")
        f = float(fraction)
        if not 0.0 <= f <= 1.0:
            raise ValueError(f"projector power must be within 0..1, got {fraction!r}")
        self._do_set_power(f)

    def _do_close(self) -> None:
        try:
            if self._sequence_running:
                try:
                    self._do_stop_sequence()
                finally:
                    self._sequence_running = False
            self._do_blank(1.0)
            self._blank = True
        finally:
            self._do_release()

    # -- hooks -------------------------------------------------------------------------
    @abc.abstractmethod
    def _do_show(self, image: np.ndarray, timeout_s: float) -> None: ...

    @abc.abstractmethod
    def _do_blank(self, timeout_s: float) -> None: ...

    def _do_show_index(self, index: int, timeout_s: float) -> None:
        self._do_show(self._preloaded[index], timeout_s)

    def _do_preload(self, images: list[np.ndarray]) -> None:
        """Default: keep the images host-side (show_index shows them)."""

    def _do_start_sequence(self, order: list[int], trigger: str, repeat: bool) -> None:
        raise NotImplementedError

    def _do_stop_sequence(self) -> None:
        raise NotImplementedError

    def _do_get_illumination(self) -> float | None:
        return None

    def _do_set_illumination(self, illumination_us: float, period_us: float) -> None:
        raise NotImplementedError

    def _do_get_power(self) -> float | None:
        return None

    def _do_set_power(self, fraction: float) -> None:
        raise NotImplementedError

    @abc.abstractmethod
    def _do_release(self) -> None: ...
