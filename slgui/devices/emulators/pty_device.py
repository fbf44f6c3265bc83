"""A line-protocol device emulator on a pseudo-terminal pair (``os.openpty``).

The emulator owns the master side and serves it from a thread; drivers open the slave
path (``emulator.port``) with real pyserial, exactly as they would open ``/dev/ttyUSB0``.
Fault injection: garbage bytes on the wire, replies replaced by garbage, replies dropped,
slow replies, and a disconnect (master closed: the driver's next read fails).
"""
from __future__ import annotations

import logging
import os
import select
import threading
import time
import tty

__all__ = ["PtyEmulator"]

log = logging.getLogger("slgui.devices.emulators")


class PtyEmulator:
    """Base: subclasses implement :meth:`handle_line` (bytes without EOL -> reply or None)."""

    eol = b"\n"
    max_line = 256

    def __init__(self, name: str = "emulator"):
        self.name = name
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        tty.setraw(self._master)
        self.port = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._wlock = threading.Lock()
        self._garbage_replies = 0
        self._drop_replies = 0
        self.reply_delay_s = 0.0
        self.connected = True
        self.received: list[bytes] = []    # every line received (for tests)

    # -- lifecycle ---------------------------------------------------------------------
    def start(self) -> "PtyEmulator":
        if self._thread is None:
            self._thread = threading.Thread(target=self._serve, name=f"{self.name}-pty",
                                            daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self._close_fds()
        self.on_stop()

    def on_stop(self) -> None:
        """Hook for subclasses (stop their own threads)."""

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False

    def _close_fds(self) -> None:
        for attr in ("_master", "_slave"):
            fd = getattr(self, attr)
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
                setattr(self, attr, None)

    # -- fault injection ---------------------------------------------------------------
    def inject_garbage(self, data: bytes = b"\x00\xff#!garbage\xfe") -> None:
        """Write bytes to the driver now, as line noise would."""
        self.write(data)

    def garble_next_replies(self, n: int = 1) -> None:
        """Replace the next ``n`` replies by garbage (a corrupted answer)."""
        self._garbage_replies += int(n)

    def drop_next_replies(self, n: int = 1) -> None:
        """Swallow the next ``n`` replies (the driver times out)."""
        self._drop_replies += int(n)

    def disconnect(self) -> None:
        """The device vanishes: the master side closes, the driver's reads fail."""
        self.connected = False
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
            self._thread = None
        self._close_fds()
        self.on_stop()

    # -- I/O ---------------------------------------------------------------------------
    def write(self, data: bytes) -> None:
        with self._wlock:
            if self._master is None:
                return
            try:
                os.write(self._master, data)
            except OSError:
                pass

    def reply(self, text: bytes | str) -> None:
        if isinstance(text, str):
            text = text.encode("ascii")
        if self._drop_replies > 0:
            self._drop_replies -= 1
            return
        if self._garbage_replies > 0:
            self._garbage_replies -= 1
            text = b"\xa5\x5a?" + bytes(reversed(text))[:8]
        if self.reply_delay_s:
            time.sleep(self.reply_delay_s)
        self.write(text + self.eol)

    def _serve(self) -> None:
        buf = b""
        while not self._stop.is_set():
            fd = self._master
            if fd is None:
                return
            try:
                r, _, _ = select.select([fd], [], [], 0.05)
            except (OSError, ValueError):
                return
            if not r:
                continue
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                return
            if not chunk:
                continue
            buf += chunk
            buf = self._split(buf)

    def _split(self, buf: bytes) -> bytes:
        """Cut complete lines out of ``buf``; subclasses may also react to single bytes."""
        while True:
            i = buf.find(b"\n")
            if i < 0:
                if len(buf) > self.max_line:
                    self.on_overlong(buf)
                    return b""
                return buf
            line, buf = buf[:i].rstrip(b"\r"), buf[i + 1:]
            self.received.append(line)
            try:
                self.handle_line(line)
            except Exception:  # an emulator bug must not kill the serving thread silently
                log.exception("%s: handler failed on %r", self.name, line)

    def on_overlong(self, buf: bytes) -> None:
        pass

    def handle_line(self, line: bytes) -> None:
        raise NotImplementedError
