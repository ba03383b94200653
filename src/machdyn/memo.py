"""Bounded memos of what a pose computes from inputs an earlier pose had bit for bit.

A sweep or a map places the machine at many poses, and most of what a pose computes for
one joint depends on a few axis values only: the coupling of the Z guides on the gantry
depends on Z alone (the relative transform of saddle and headstock), so in a sweep over X
it is the same at every pose, and in an X x Z map every Z value recurs for every X.
:mod:`machdyn.placement` computes these couplings, the bubble blocks of beam elements and
the screw laws from exactly those inputs and keeps them here, keyed by their inputs' bytes,
so a repeated input returns the very arrays the computation would produce again.

Each :class:`~machdyn.structure.Structure` owns one :class:`PlacementMemo` (no module
state: each worker of a parallel sweep prepares its own structure and fills its own memo).
Every table is a least-recently-used map of bounded size, so a map of 10,000 poses does not
grow memory; shared arrays are read-only.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

#: entries of each table: enough for the couplings of every value of one axis of a
#: 100 x 100 map (a few joint elements per axis value), a few MB at most
COUPLINGS = 1024
BLOCKS = 512
BEAMS = 256
LAWS = 512


class LRU:
    """A least-recently-used map of at most ``maxsize`` entries (``get`` / ``put``)."""

    def __init__(self, maxsize: int):
        self.maxsize = int(maxsize)
        self._d: OrderedDict = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key):
        with self._lock:
            value = self._d.get(key)
            if value is None:
                self.misses += 1
                return None
            self._d.move_to_end(key)
            self.hits += 1
            return value

    def put(self, key, value):
        with self._lock:
            self._d[key] = value
            self._d.move_to_end(key)
            while len(self._d) > self.maxsize:
                self._d.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._d)

    def clear(self) -> None:
        with self._lock:
            self._d.clear()
            self.hits = self.misses = 0


class PlacementMemo:
    """The tables of one structure: joint couplings, bubble blocks of beam elements, the
    bubbles' triplets of whole beams and screw laws; ``elements`` caches the structure's
    joint elements (pose-independent)."""

    def __init__(self):
        self.couplings = LRU(COUPLINGS)
        self.blocks = LRU(BLOCKS)
        self.beams = LRU(BEAMS)
        self.laws = LRU(LAWS)
        self.elements = None
        self.lineages: dict = {}

    @property
    def tables(self) -> dict[str, LRU]:
        return {"couplings": self.couplings, "blocks": self.blocks, "beams": self.beams,
                "laws": self.laws}

    def clear(self) -> None:
        for t in self.tables.values():
            t.clear()

    def __getstate__(self):  # a pickled structure starts with empty tables
        return {"empty": True}

    def __setstate__(self, state):
        self.__init__()
