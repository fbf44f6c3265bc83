"""Frame buffers of the engine: a bounded ring of recent frames and a latest-frame slot.

Both are lock-protected and never block the producer: the ring drops its oldest frame,
the latest-frame slot keeps only the newest (the GUI preview reads it at ~30 Hz).
"""
from __future__ import annotations

import collections
import threading

__all__ = ["FrameRing", "LatestFrame"]


class FrameRing:
    def __init__(self, capacity: int = 64):
        if int(capacity) < 1:
            raise ValueError("ring capacity must be >= 1")
        self._d: collections.deque = collections.deque(maxlen=int(capacity))
        self._lock = threading.Lock()
        self.total = 0

    @property
    def capacity(self) -> int:
        return self._d.maxlen

    def push(self, item) -> None:
        with self._lock:
            self._d.append(item)
            self.total += 1

    def recent(self, n: int | None = None) -> list:
        """The last ``n`` items (all if None), oldest first."""
        with self._lock:
            items = list(self._d)
        return items if n is None else items[-int(n):] if n > 0 else []

    def clear(self) -> None:
        with self._lock:
            self._d.clear()

    def __len__(self) -> int:
        return len(self._d)


class LatestFrame:
    def __init__(self):
        self._lock = threading.Lock()
        self._item = None
        self._seq = 0

    def put(self, item) -> None:
        with self._lock:
            self._item = item
            self._seq += 1

    def get(self):
        """``(item, sequence_number)``; the number changes whenever a new item arrives."""
        with self._lock:
            return self._item, self._seq
