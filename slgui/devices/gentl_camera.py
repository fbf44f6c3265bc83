"""GenICam GenTL camera through harvesters: discovery, node-map configuration, grabbing.

Producers (``.cti`` files) come from the rig profile or from ``GENICAM_GENTL64_PATH``
(every ``*.cti`` in its folders). Rules this driver keeps (harvesters / GenTL practice):

* node-map configuration only where the node exists and is writable; ``TriggerSelector``
  (FrameStart) is set *before* ``TriggerMode`` and ``TriggerSource``;
* buffer data is copied *inside* the ``fetch`` context and every buffer is requeued (the
  context exit queues it), so a long run never exhausts the buffer pool;
* every fetch has a timeout (``try_fetch`` against our own deadline, never an unbounded
  ``fetch``); incomplete buffers are counted, requeued by harvesters and skipped;
* stale frames are drained after ``start`` and before each software-triggered frame.

Mono pixel formats give ``uint8``/``uint16`` images; RGB(a)/BGR(a) formats are converted to
grey (the GenTL producers in the ``genicam`` wheel, Viky and TLSimu, serve RGBa8/Mono8).
"""
from __future__ import annotations

import glob
import os
import threading
import time
from pathlib import Path
from typing import Iterable

import numpy as np

from .base import DeviceInfo
from .camera import Camera, Frame, Roi, TriggerMode
from .capabilities import CameraCaps
from .errors import DeviceDisconnected, DeviceError, DeviceNotFound, DeviceTimeout, ProtocolError

__all__ = ["GenTLCamera", "list_gentl_devices", "producer_paths"]

_MONO_BITS = {"Mono8": 8, "Mono10": 10, "Mono12": 12, "Mono14": 14, "Mono16": 16}
_COLOR = {"RGB8": (3, (0, 1, 2)), "BGR8": (3, (2, 1, 0)), "RGBa8": (4, (0, 1, 2)),
          "BGRa8": (4, (2, 1, 0))}
_EXPOSURE_NODES = ("ExposureTime", "ExposureTimeAbs")


def producer_paths(ctis: Iterable[str | os.PathLike] | None = None) -> list[str]:
    """The producers to load: ``ctis`` if given, else every ``*.cti`` on GENICAM_GENTL64_PATH."""
    if ctis:
        out = []
        for c in ctis:
            p = Path(c).expanduser()
            if not p.is_file():
                raise ValueError(f"GenTL producer not found: {p}")
            out.append(str(p))
        return out
    env = os.environ.get("GENICAM_GENTL64_PATH", "")
    found = []
    for d in filter(None, env.split(os.pathsep)):
        found.extend(sorted(glob.glob(os.path.join(d, "*.cti"))))
    if not found:
        raise ValueError("no GenTL producer: list .cti files in the rig profile "
                         "(camera.producers) or set GENICAM_GENTL64_PATH")
    return found


class _Pool:
    """One harvesters.Harvester per set of producers, shared and reference counted."""

    _lock = threading.Lock()
    _items: dict[tuple[str, ...], list] = {}

    @classmethod
    def acquire(cls, ctis: list[str]):
        from harvesters.core import Harvester

        key = tuple(sorted(ctis))
        with cls._lock:
            item = cls._items.get(key)
            if item is None:
                h = Harvester()
                for c in key:
                    h.add_file(c, check_existence=True)
                h.update()
                item = cls._items[key] = [h, 0]
            item[1] += 1
            return item[0]

    @classmethod
    def release(cls, ctis: list[str]) -> None:
        key = tuple(sorted(ctis))
        with cls._lock:
            item = cls._items.get(key)
            if item is None:
                return
            item[1] -= 1
            if item[1] <= 0:
                try:
                    item[0].reset()
                finally:
                    del cls._items[key]


def _info_dict(d) -> dict:
    pd = d.property_dict
    return {k: pd.get(k) for k in ("id_", "serial_number", "model", "vendor", "display_name",
                                   "user_defined_name", "tl_type", "version")}


def list_gentl_devices(ctis: Iterable[str] | None = None) -> list[dict]:
    """Every device the producers see (id, serial, model, vendor, display name)."""
    paths = producer_paths(ctis)
    h = _Pool.acquire(paths)
    try:
        return [_info_dict(d) for d in h.device_info_list]
    finally:
        _Pool.release(paths)


class GenTLCamera(Camera):
    driver = "gentl"

    def __init__(self, producers: Iterable[str] | None = None, serial: str | None = None,
                 device_id: str | None = None, index: int | None = None,
                 pixel_format: str | None = None, hardware_line: str = "Line0",
                 num_buffers: int = 8, frame_rate_hz: float | None = None,
                 name: str | None = None):
        super().__init__(name or "gentl")
        self._ctis = producer_paths(producers)
        if sum(x is not None for x in (serial, device_id, index)) > 1:
            raise ValueError("choose the GenTL camera by one of serial, device_id or index")
        self.serial, self.device_id, self.index = serial, device_id, index
        self.pixel_format_wanted = pixel_format
        self.hardware_line = hardware_line
        if int(num_buffers) < 2:
            raise ValueError("num_buffers must be >= 2")
        self.num_buffers = int(num_buffers)
        self.frame_rate_hz = frame_rate_hz
        self._h = None
        self._ia = None
        self._nm = None
        self._caps = CameraCaps.NONE
        self._shape = (0, 0)
        self._fmt = "Mono8"
        self._exposure_node = None
        self._exposure_fallback = float("nan")
        self._frame_no = 0
        self.incomplete = 0            # incomplete buffers seen (requeued and skipped)
        self._dev_info: dict = {}

    # -- node helpers ------------------------------------------------------------------
    def _node(self, name: str):
        nm = self._nm
        if nm is None or not nm.has_node(name):
            return None
        return nm.get_node(name)

    @staticmethod
    def _access(node) -> int:
        try:
            return int(node.get_access_mode())
        except Exception:
            return 0

    def _writable(self, name: str) -> bool:
        n = self._node(name)
        return n is not None and self._access(n) in (2, 4)   # WO, RW

    def _readable(self, name: str) -> bool:
        n = self._node(name)
        return n is not None and self._access(n) in (3, 4)   # RO, RW

    def _symbols(self, name: str) -> tuple[str, ...]:
        n = self._node(name)
        try:
            return tuple(n.symbolics) if n is not None else ()
        except Exception:
            return ()

    def _set(self, name: str, value) -> bool:
        """Set a node if it exists and is writable; returns whether it was set."""
        if not self._writable(name):
            return False
        try:
            self._node(name).value = value
        except Exception as e:
            raise DeviceError(f"camera {self.name!r}: cannot set {name} = {value!r}: {e}") from None
        return True

    # -- description ---------------------------------------------------------------------
    def capabilities(self) -> CameraCaps:
        return self._caps

    def info(self) -> DeviceInfo:
        d = self._dev_info
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=str(d.get("model") or ""), serial=str(d.get("serial_number") or ""),
                          firmware=str(d.get("version") or ""),
                          extra={"id": d.get("id_"), "vendor": d.get("vendor"),
                                 "producers": list(self._ctis), "pixel_format": self._fmt})

    @property
    def sensor_shape(self) -> tuple[int, int]:
        return self._shape

    @property
    def bit_depth(self) -> int:
        return _MONO_BITS.get(self._fmt, 8)

    @property
    def pixel_format(self) -> str:
        return self._fmt

    def pixel_formats(self) -> tuple[str, ...]:
        return tuple(f for f in self._symbols("PixelFormat") if f in _MONO_BITS or f in _COLOR) \
            or (self._fmt,)

    def _do_set_pixel_format(self, fmt: str) -> None:
        self._set("PixelFormat", fmt)
        self._fmt = str(self._node("PixelFormat").value)
        self._shape = (int(self._node("Height").value), int(self._node("Width").value))

    def exposure_range_us(self) -> tuple[float, float]:
        n = self._node(self._exposure_node) if self._exposure_node else None
        if n is None:
            return super().exposure_range_us()
        try:
            return float(n.min), float(n.max)
        except Exception:
            return super().exposure_range_us()

    # -- open / close ----------------------------------------------------------------------
    def _do_open(self) -> None:
        self._h = _Pool.acquire(self._ctis)
        try:
            infos = list(self._h.device_info_list)
            if not infos:
                raise DeviceNotFound(f"camera {self.name!r}: no GenTL device found by "
                                     f"{', '.join(os.path.basename(c) for c in self._ctis)}")
            if self.serial is not None:
                match = [i for i, d in enumerate(infos)
                         if str(d.property_dict.get("serial_number")) == str(self.serial)]
            elif self.device_id is not None:
                match = [i for i, d in enumerate(infos) if d.property_dict.get("id_") == self.device_id]
            else:
                k = int(self.index or 0)
                match = [k] if 0 <= k < len(infos) else []
            if not match:
                avail = ", ".join(f"{d.property_dict.get('id_')}/{d.property_dict.get('serial_number')}"
                                  for d in infos)
                want = (f"serial {self.serial!r}" if self.serial is not None else
                        f"id {self.device_id!r}" if self.device_id is not None else f"index {self.index}")
                raise DeviceNotFound(f"camera {self.name!r}: no GenTL device with {want} "
                                     f"(available: {avail})")
            k = match[0]
            self._dev_info = _info_dict(infos[k])
            try:
                self._ia = self._h.create(k)
            except Exception as e:
                raise DeviceError(f"camera {self.name!r}: cannot open GenTL device "
                                  f"{self._dev_info.get('id_')}: {e}") from None
            n = max(self.num_buffers, int(getattr(self._ia, "min_num_buffers", 1)))
            if n != self.num_buffers:
                self.log.info("producer needs >= %d buffers; using %d", n, n)
            self._ia.num_buffers = n
            self._nm = self._ia.remote_device.node_map
            self._install_incomplete_counter()
            self._configure_initial()
        except BaseException:
            self._release_all()
            raise

    def _install_incomplete_counter(self) -> None:
        from harvesters.core import Callback

        cam = self

        class _Count(Callback):
            def emit(self, context=None):
                cam.incomplete += 1

        self._ia.add_callback(self._ia.Events.INCOMPLETE_BUFFER, _Count())

    def _configure_initial(self) -> None:
        fmts = self._symbols("PixelFormat")
        want = self.pixel_format_wanted
        if want:
            if want not in fmts:
                raise ValueError(f"camera {self.name!r}: pixel format {want!r} not offered "
                                 f"(offered: {', '.join(fmts)})")
            self._set("PixelFormat", want)
        elif fmts and self._node("PixelFormat").value not in _MONO_BITS:
            for f in ("Mono8", "Mono16", "Mono12", "Mono10"):
                if f in fmts and self._set("PixelFormat", f):
                    break
        self._fmt = str(self._node("PixelFormat").value) if self._readable("PixelFormat") else "Mono8"
        if self._fmt not in _MONO_BITS and self._fmt not in _COLOR:
            raise ProtocolError(f"camera {self.name!r}: pixel format {self._fmt} not supported "
                                f"(use a Mono or RGB/BGR 8-bit format)")
        self._shape = (int(self._node("Height").value), int(self._node("Width").value))
        self._exposure_node = next((n for n in _EXPOSURE_NODES if self._writable(n)), None)
        if self.frame_rate_hz:
            self._set("AcquisitionFrameRateEnable", True)
            if not self._set("AcquisitionFrameRate", float(self.frame_rate_hz)):
                self.log.info("no writable AcquisitionFrameRate; frame rate left as is")
        self._set("AcquisitionMode", "Continuous")
        caps = CameraCaps.FREE_RUN
        srcs = self._symbols("TriggerSource")
        trig_mode_ok = "On" in self._symbols("TriggerMode")
        if trig_mode_ok and "Software" in srcs and self._node("TriggerSoftware") is not None:
            caps |= CameraCaps.SOFTWARE_TRIGGER
        if trig_mode_ok and self.hardware_line in srcs:
            caps |= CameraCaps.HARDWARE_TRIGGER
        if self._exposure_node:
            caps |= CameraCaps.EXPOSURE
        if self._writable("Gain"):
            caps |= CameraCaps.GAIN
        if all(self._node(n) is not None for n in ("OffsetX", "OffsetY")) and self._writable("Width"):
            caps |= CameraCaps.ROI
        if self._writable("PixelFormat") and any(f in _MONO_BITS for f in fmts):
            caps |= CameraCaps.PIXEL_FORMAT
        self._caps = caps
        self._apply_trigger(TriggerMode.FREE_RUN)

    def _release_all(self) -> None:
        ia, self._ia = self._ia, None
        self._nm = None
        if ia is not None:
            try:
                if ia.is_acquiring():
                    ia.stop()
            except Exception:
                pass
            try:
                ia.destroy()
            except Exception:
                pass
        if self._h is not None:
            self._h = None
            _Pool.release(self._ctis)

    def _do_release(self) -> None:
        self._release_all()

    # -- settings ------------------------------------------------------------------------
    def _do_get_exposure(self) -> float:
        if self._exposure_node:
            return float(self._node(self._exposure_node).value)
        return self._exposure_fallback

    def _do_set_exposure(self, exposure_us: float) -> float:
        if not self._exposure_node:
            raise ValueError(f"camera {self.name!r} ({self._dev_info.get('model')}) has no "
                             f"writable ExposureTime node")
        self._set(self._exposure_node, float(exposure_us))
        return self._do_get_exposure()

    def _do_get_gain(self) -> float:
        return float(self._node("Gain").value) if self._readable("Gain") else 0.0

    def _do_set_gain(self, gain: float) -> float:
        self._set("Gain", gain)
        return self._do_get_gain()

    def _apply_trigger(self, mode: TriggerMode) -> None:
        # SFNC order: select the trigger first, then its mode and source
        if "FrameStart" in self._symbols("TriggerSelector"):
            self._set("TriggerSelector", "FrameStart")
        if mode is TriggerMode.FREE_RUN:
            self._set("TriggerMode", "Off")
            return
        src = "Software" if mode is TriggerMode.SOFTWARE else self.hardware_line
        self._set("TriggerMode", "On")
        self._set("TriggerSource", src)
        if mode is TriggerMode.HARDWARE:
            self._set("TriggerActivation", "RisingEdge")

    def _do_set_trigger_mode(self, mode: TriggerMode) -> None:
        self._apply_trigger(mode)

    def _do_set_roi(self, roi: Roi | None) -> None:
        if roi is None:
            self._set("OffsetX", 0)
            self._set("OffsetY", 0)
            roi = Roi(0, 0, int(self._node("WidthMax").value) if self._node("WidthMax") else self._shape[1],
                      int(self._node("HeightMax").value) if self._node("HeightMax") else self._shape[0])
        self._set("OffsetX", 0)
        self._set("OffsetY", 0)
        self._set("Width", roi.width)
        self._set("Height", roi.height)
        self._set("OffsetX", roi.x)
        self._set("OffsetY", roi.y)
        self._shape = (int(self._node("Height").value), int(self._node("Width").value))

    # -- acquisition ---------------------------------------------------------------------
    def _do_start(self) -> None:
        try:
            self._ia.start()
        except Exception as e:
            raise DeviceError(f"camera {self.name!r}: acquisition start failed: {e}") from None

    def _do_stop(self) -> None:
        try:
            self._ia.stop()
        except Exception as e:
            raise DeviceError(f"camera {self.name!r}: acquisition stop failed: {e}") from None

    def _do_flush(self) -> int:
        n = 0
        while True:
            buf = self._ia.try_fetch(timeout=0.002)
            if buf is None:
                return n
            buf.queue()
            n += 1

    def _do_trigger(self) -> None:
        self._do_flush()
        try:
            self._node("TriggerSoftware").execute()
        except Exception as e:
            raise DeviceError(f"camera {self.name!r}: TriggerSoftware failed: {e}") from None

    def _convert(self, data: np.ndarray, w: int, h: int, fmt: str) -> np.ndarray:
        """Copy the buffer out as grey, decoding the format the buffer *says* it holds."""
        if fmt in _MONO_BITS:
            dt = np.uint8 if _MONO_BITS[fmt] == 8 else np.uint16
            raw = np.ascontiguousarray(data).view(np.uint8).view(dt)
            if raw.size < w * h:
                raise ProtocolError(f"camera {self.name!r}: {fmt} buffer holds {raw.size} "
                                    f"pixels, expected {w}x{h}")
            return np.array(raw[: w * h].reshape(h, w), copy=True)
        if fmt not in _COLOR:
            raise ProtocolError(f"camera {self.name!r}: delivered pixel format {fmt} is not "
                                f"supported (use a Mono or RGB/BGR 8-bit format)")
        nch, (r, g, b) = _COLOR[fmt]
        px = data[: w * h * nch].reshape(h, w, nch).astype(np.float32)
        grey = 0.299 * px[..., r] + 0.587 * px[..., g] + 0.114 * px[..., b]
        return np.clip(np.rint(grey), 0, 255).astype(np.uint8)

    def _do_grab(self, timeout_s: float) -> Frame:
        from genicam.gentl import GenericException

        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise DeviceTimeout(f"camera {self.name!r}: no frame within {timeout_s:g} s "
                                    f"({self._mode.value} trigger, {self.incomplete} incomplete "
                                    f"buffer(s) so far)")
            try:
                buf = self._ia.try_fetch(timeout=max(remaining, 0.001))
            except GenericException as e:
                raise DeviceDisconnected(f"camera {self.name!r}: fetch failed: {e}") from None
            if buf is None:
                continue
            with buf:            # exit requeues the buffer
                comp = buf.payload.components[0]
                fmt = str(comp.data_format)
                img = self._convert(comp.data, int(comp.width), int(comp.height), fmt)
                meta = {"device_timestamp": buf.timestamp, "pixel_format": fmt}
                try:
                    meta["device_frame_id"] = int(buf.module.frame_id)
                except Exception:
                    pass
            self._frame_no += 1
            exp = self._do_get_exposure()
            if fmt != self._fmt and not getattr(self, "_warned_fmt", False):
                self._warned_fmt = True
                self.log.warning("producer delivers %s although PixelFormat is %s", fmt, self._fmt)
            return Frame(image=img, frame_id=self._frame_no, timestamp_s=time.monotonic(),
                         exposure_us=exp, gain=self._do_get_gain(), trigger_mode=self._mode,
                         bit_depth=_MONO_BITS.get(fmt, 8), meta=meta)
