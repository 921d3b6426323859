"""Per-thread work buffers of the searches: g, parents, stamps, heaps, scratch arrays, and
the per-grid tables kept while the same grid is searched again (legal moves, JPS's bit
rows, JPS+'s jump table). Fresh memory can cost more than the search on large maps
(docs/results sessions 7-8), so every search and batch takes its arrays from here."""

from __future__ import annotations

import threading

import numpy as np

from transpath.search import _jps as J
from transpath.search import _kernels as K


class Workspace(threading.local):
    """Per-thread work buffers reused by searches and batches (kept for grids up to
    ``MAX_CELLS`` cells; larger grids get fresh buffers each call). Only the pages a
    search touches become resident; :func:`release_buffers` drops them all."""

    MAX_CELLS = 1 << 26

    def __init__(self) -> None:
        self.cells = 0
        self.bufs: tuple[np.ndarray, ...] = ()
        self.heaps: dict[int, tuple[int, np.ndarray]] = {}
        self.scratches: dict[str, np.ndarray] = {}
        self.moves_key: tuple[int, int, bool] | None = None
        self.moves_grid = b""
        self.moves = np.zeros(0, np.uint8)
        self.jps_key: tuple[int, int] | None = None
        self.jps_content = b""
        self.jps_enc: tuple[np.ndarray, ...] = ()
        self.table_key: tuple[int, int, bool] | None = None
        self.table_content = b""
        self.table: tuple[np.ndarray, ...] = ()

    def legal_moves(self, flat: np.ndarray, h: int, w: int, cc: bool) -> np.ndarray:
        """:func:`_kernels.legal_moves` of a flat grid, reused while the same grid (by
        content: a byte comparison) is searched again with the same rule."""
        key = (h, w, cc)
        content = flat.tobytes()  # one byte per cell: a copy and a compare beat array_equal
        if key == self.moves_key and content == self.moves_grid:
            return self.moves
        moves = np.empty(h * w, np.uint8)
        K.legal_moves(flat, h, w, cc, moves)
        if h * w <= self.MAX_CELLS:
            self.moves_key, self.moves_grid, self.moves = key, content, moves
        return moves

    def jps_grid(self, flat: np.ndarray, h: int, w: int) -> tuple[np.ndarray, ...]:
        """:func:`_jps.encode` of a flat grid (padded grid, bit rows, bit columns), reused
        while the same grid (by content) is searched again."""
        content = flat.tobytes()
        if (h, w) == self.jps_key and content == self.jps_content:
            return self.jps_enc
        nw = J.line_words(h, w)
        enc = (np.empty((h + 2) * (w + 2), np.uint8), np.empty((h + 2, nw), np.uint64),
               np.empty((w + 2, nw), np.uint64))
        J.encode(flat, h, w, *enc)
        if h * w <= self.MAX_CELLS:
            self.jps_key, self.jps_content, self.jps_enc = (h, w), content, enc
        return enc

    #: grids up to this many cells keep their JPS+ jump table (32 bytes a cell)
    TABLE_CELLS = 1 << 24

    def jump_table(self, flat: np.ndarray, h: int, w: int, cc: bool) -> tuple[np.ndarray, ...]:
        """JPS+'s padded grid and jump table (:func:`_jps.jump_table`) of a flat grid
        under rule ``cc``, kept while the same grid (by content) is searched again with
        the same rule; a new grid of the same shape reuses the arrays."""
        key = (h, w, bool(cc))
        content = flat.tobytes()
        if key == self.table_key and content == self.table_content:
            return self.table
        cells = (h + 2) * (w + 2)
        if self.table and self.table[0].shape[0] == cells:
            pg, dist = self.table
        else:
            pg, dist = np.empty(cells, np.uint8), np.empty((cells, 8), np.int32)
        self.table_key, self.table_content, self.table = None, b"", ()
        J.pad_grid(flat, h, w, pg)
        J.jump_table(pg, h, w, bool(cc), dist)
        if h * w <= self.TABLE_CELLS:
            self.table_key, self.table_content, self.table = key, content, (pg, dist)
        return pg, dist

    def get(self, cells: int) -> tuple[np.ndarray, ...]:
        """(g, hval, cnt, parent, state, path) for ``cells`` cells; ``cnt`` the move counts
        of g (int64, see ``_kernels``), ``state`` the kernels' stamp array (``cells + 1``
        uint32), valid across searches."""
        if cells <= self.cells:
            return self.bufs
        bufs = (np.empty(cells), np.empty(cells), np.empty(cells, np.int64),
                np.empty(cells, np.int64), np.zeros(cells + 1, np.uint32),
                np.empty(cells, np.int64))
        if cells <= self.MAX_CELLS:
            self.cells, self.bufs = cells, bufs
        return bufs

    def scratch(self, name: str, size: int, dtype: type) -> np.ndarray:
        """A 1-D array of ``size`` elements (contents undefined), kept under ``name`` while
        ``size`` stays within ``MAX_CELLS`` cells' worth of float64."""
        have = self.scratches.get(name)
        if have is not None and have.dtype == dtype and have.size >= size:
            return have[:size]
        arr = np.empty(size, dtype)
        if arr.nbytes <= 8 * self.MAX_CELLS:
            self.scratches[name] = arr
        return arr

    def as_float64(self, name: str, arr: np.ndarray) -> np.ndarray:
        """``arr`` as a C-contiguous float64 array: itself when it is one, else converted
        into the reused scratch ``name`` (not fresh memory, which large maps pay for)."""
        a = np.asarray(arr)
        if a.dtype == np.float64 and a.flags.c_contiguous:
            return a
        buf = self.scratch(name, a.size, np.float64).reshape(a.shape)
        np.copyto(buf, a)
        return buf

    def heap(self, cells: int, words: int, slot: int = 0) -> np.ndarray:
        """A heap of ``words``-word entries (uint64 rows) for ``cells`` cells; ``slot``
        tells apart the heaps one search uses at once."""
        key = 8 * slot + words
        have = self.heaps.get(key)
        if have is not None and have[0] >= cells:
            return have[1]
        arr = np.empty((K.heap_capacity(cells), words), np.uint64)
        if cells <= self.MAX_CELLS:
            self.heaps[key] = (cells, arr)
        return arr


#: Stand-ins for the heaps and the distance array a kernel call does not use.
NO_HEAP = np.empty((1, 3), np.uint64)
NO_HEAP4 = np.empty((1, 4), np.uint64)
NO_DIST = np.empty(0, np.float64)
#: This thread's work buffers.
WORKSPACE = Workspace()


def jps_buffers(cells: int) -> tuple[np.ndarray, ...]:
    """(g, move counts, parent, state, path, 3-word heap) for a JPS search on ``cells``
    padded cells: the thread's reused buffers."""
    g, _, cnt, parent, state, path = WORKSPACE.get(cells)
    return g, cnt, parent, state, path, WORKSPACE.heap(cells, 3)


def release_buffers() -> None:
    """Drop the work buffers this thread's searches keep for reuse (they grow to the
    largest grid searched, up to 2**26 cells)."""
    WORKSPACE.__init__()

