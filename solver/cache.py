"""A small thread-safe LRU cache: what depends on geometry is built once per key."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar("T")


class LRU(Generic[T]):
    """``get(key, build)``: the cached value, or ``build()`` stored under ``key``.

    The build runs outside the lock (it may take milliseconds); two threads that
    miss the same key at once both build, and the last one is kept.
    """

    def __init__(self, size: int = 256):
        self.size = size
        self._items: OrderedDict[str, T] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str, build: Callable[[], T]) -> T:
        with self._lock:
            hit = self._items.get(key)
            if hit is not None:
                self._items.move_to_end(key)
                return hit
        value = build()
        with self._lock:
            self._items[key] = value
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
