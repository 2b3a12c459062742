"""One thread-safe LRU cache, bounded in bytes: what depends on geometry is built once per key.

Decompositions (``analyse``) and compiled grasps (``solve``) share it, so the
process holds at most ``max_bytes`` of them however the calls mix. Keys are
SHA-256 digests of the spec's geometry (a URDF text is not kept twice), and an
entry larger than an eighth of the budget is returned without being cached,
so one huge grasp cannot evict everything else.
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")

#: Default budget of the shared cache [bytes]; the service sets it from GRASPOPT_CACHE_BYTES.
DEFAULT_BYTES = 256 * 2**20


def digest(*parts: str) -> str:
    """A fixed-size key for arbitrary text."""
    h = hashlib.sha256()
    for p in parts:
        h.update(p.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()


def nbytes(value: Any) -> int:
    """Bytes held by the numpy arrays reachable from ``value`` (dataclasses, tuples, lists, dicts),
    each array once.

    A walk with a stack rather than recursion, and scalars skipped by type: a compiled grasp
    holds a few hundred small objects, and sizing it must cost little beside building it.
    """
    total, seen, stack = 0, set(), [value]
    while stack:
        v = stack.pop()
        if type(v) in _LEAVES or id(v) in seen:
            continue
        seen.add(id(v))
        if isinstance(v, np.ndarray):
            total += int(v.nbytes)
        elif isinstance(v, tuple | list):
            stack.extend(v)
        elif isinstance(v, dict):
            stack.extend(v.values())
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            stack.extend(vars(v).values())  # the fields, and any cached properties
    return total


def shallow(*values: Any) -> int:
    """Bytes of the arrays that are direct attributes of each value (fields and cached
    properties): a cheap size for the cache's big entries, whose arrays sit one level down."""
    total = 0
    for v in values:
        for a in vars(v).values():
            if isinstance(a, np.ndarray):
                total += int(a.nbytes)
    return total


#: Types that hold no array.
_LEAVES = frozenset({int, float, bool, str, bytes, slice, type(None)})


class LRU:
    """``get(key, build)``: the cached value, or ``build()`` stored under ``key``.

    The build runs outside the lock (it may take milliseconds); two threads that
    miss the same key at once both build, and the last one is kept.
    """

    def __init__(self, max_bytes: int = DEFAULT_BYTES):
        self.max_bytes = max_bytes
        self._items: OrderedDict[str, tuple[Any, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    @property
    def bytes(self) -> int:
        return self._bytes

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: str, build: Callable[[], T], size: Callable[[T], int] = nbytes) -> T:
        with self._lock:
            hit = self._items.get(key)
            if hit is not None:
                self._items.move_to_end(key)
                return hit[0]  # type: ignore[no-any-return]
        value = build()
        n = size(value)
        if n > self.max_bytes // 8:
            return value  # too big to keep: it would push out a crowd of ordinary grasps
        with self._lock:
            old = self._items.pop(key, None)
            self._bytes -= old[1] if old else 0
            self._items[key] = (value, n)
            self._bytes += n
            while self._bytes > self.max_bytes and self._items:
                _, (_, m) = self._items.popitem(last=False)
                self._bytes -= m
        return value

    def resize(self, max_bytes: int) -> None:
        """Set the budget (evicting the oldest entries beyond it)."""
        with self._lock:
            self.max_bytes = max_bytes
            while self._bytes > self.max_bytes and self._items:
                _, (_, m) = self._items.popitem(last=False)
                self._bytes -= m

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self._bytes = 0


#: The process's one cache of decompositions and compiled grasps.
shared = LRU()
