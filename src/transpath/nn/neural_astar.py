"""Differentiable A* (Neural A*, Yonetani et al., ICML 2021) in torch, on our move model.

The matrix form: a batch of B tasks advances together, one expansion per task per
iteration. Per task the state is a set of (H, W) maps: OPEN, CLOSED (the "history"),
g, and the parents. Each iteration

1. scores the open cells with ``f = g_ratio * g + (1 - g_ratio) * h`` (``h`` = octile
   distance to the goal; Neural A*'s mixing, 0.5 by default);
2. selects one cell: a softmax over ``-f / tau`` on the open cells with a
   straight-through hard argmax (the forward pass uses the one-hot selection, the
   backward pass the softmax's gradient), or, with ``exact=True``, exactly what
   :func:`transpath.search.astar` pops: smallest f, then largest g, then the earliest
   inserted, with g and f computed from the move counts as the compiled engine does
   (exact ties; with ``move_costs``: ``g = a + b * sqrt(2)`` plus the cost map's sum,
   ``f = g + c * h`` with ``c = (1 - g_ratio) / g_ratio``, so ``g_ratio = 1 / 3`` is
   weighted A* with weight 2);
3. closes it and opens or improves its 8 neighbours (the corner-cutting rule of
   :mod:`transpath.grid`): ``g(n) = g(v) + phi(n)`` with ``phi`` the (learned) per-cell
   cost map -- Neural A*'s cost model: the learned cost replaces the move's -- or, with
   ``move_costs=True``, ``g(n) = g(v) + c(v, n) + phi(n)`` with ``c`` = 1 (cardinal) or
   sqrt(2) (diagonal): the true path cost when ``phi = 0`` (plain A*, or WA*+CF through
   the ``heuristic`` argument).

A closed cell is never re-opened (Neural A*'s rule; with a consistent h -- octile, with
or without a cost map -- nothing would re-open it anyway; with ``heuristic``, e.g.
octile / cf, it equals the compiled search with ``reopen=False``).
A task stops when its goal is selected (that selection counts as an expansion). With
``exact=True`` the expanded cells, the expansion count and the path equal the compiled
engine's: :func:`transpath.search.astar` (``move_costs=True``, ``phi = 0``),
:func:`transpath.search.astar_costmap` (``move_costs=False``) and
:func:`transpath.search.wastar_cf` without re-opening (``heuristic = octile / cf``)
(``tests/test_neural_astar.py``).
Training (Neural A*): ``phi`` from an encoder, loss L1 between the CLOSED map and the
optimal path's map; gradients flow through the selections into ``g`` and ``phi``.

Arrays: ``grids`` (B, H, W) bool, True = blocked; ``starts``/``goals`` (B, 2) int
(row, col); ``cost_maps`` (B, H, W) float >= 0. Works on CPU and CUDA (the device of
``cost_maps``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from torch.utils.checkpoint import checkpoint

from transpath.errors import TranspathError
from transpath.grid import MOVE_COSTS, MOVES

#: sqrt(2) - 1, as in the compiled engine's octile distance
_OCT = math.sqrt(2.0) - 1.0
_SQRT2 = math.sqrt(2.0)
#: a cardinal step in a move-count word (as ``search._kernels.CNT_CARD``); a diagonal adds 1
_CNT_CARD = 1 << 32


@dataclass
class DiffAstarResult:
    """Outcome of a batch of differentiable searches (all (B, ...) tensors).

    ``histories``: (B, H, W) the CLOSED maps (differentiable; the training target's
    counterpart); ``paths``: (B, H, W) 0/1 maps of the found paths (not
    differentiable); ``expansions``: (B,) int64; ``found``: (B,) bool; ``costs``:
    (B,) the g of the goal (``inf`` when not found; includes the cost map's terms).
    """

    histories: torch.Tensor
    paths: torch.Tensor
    expansions: torch.Tensor
    found: torch.Tensor
    costs: torch.Tensor


def _shift(x: torch.Tensor, dr: int, dc: int) -> torch.Tensor:
    """``out[..., r, c] = x[..., r - dr, c - dc]`` (0 outside the grid)."""
    h, w = x.shape[-2:]
    xp = F.pad(x, (1, 1, 1, 1))
    return xp[..., 1 - dr:1 - dr + h, 1 - dc:1 - dc + w]


def octile_maps(goals: torch.Tensor, height: int, width: int, dtype: torch.dtype,
                device: torch.device | str) -> torch.Tensor:
    """(B, H, W) octile distance of every cell to its task's goal (row, col)."""
    rows = torch.arange(height, device=device, dtype=dtype)[None, :, None]
    cols = torch.arange(width, device=device, dtype=dtype)[None, None, :]
    dr = (rows - goals[:, 0, None, None].to(dtype)).abs()
    dc = (cols - goals[:, 1, None, None].to(dtype)).abs()
    # the same float operations as search._kernels._octile
    return torch.where(dr < dc, _OCT * dr + dc, _OCT * dc + dr)


class DifferentiableAstar(nn.Module):
    """Batched differentiable A* (see the module docstring).

    ``g_ratio``: weight of g in f (Neural A*: 0.5; any value in (0, 1) orders like
    ``g + h * (1 - g_ratio) / g_ratio``). ``tau``: softmax temperature of the
    selection. ``corner_cutting``: the move rule. ``max_iters``: expansions per task
    at most (None: H * W). ``exact``: select exactly as the compiled A* does
    (smallest f, then largest g, then FIFO) instead of the straight-through softmax;
    no gradient flows through the selection then. ``checkpoint_every``: with gradients,
    keep only every this many iterations' state for backward and recompute the
    iterations in between (``torch.utils.checkpoint``): memory for backward grows with
    ``iterations / checkpoint_every + checkpoint_every`` instead of ``iterations``, for
    about one more forward pass of time; None: keep the whole graph. ``move_costs``:
    g adds the moves' lengths to the cost map (False: the cost map alone, Neural A*).
    """

    def __init__(self, g_ratio: float = 0.5, tau: float = 1.0, corner_cutting: bool = True,
                 max_iters: int | None = None, exact: bool = False,
                 checkpoint_every: int | None = None, move_costs: bool = True):
        super().__init__()
        if not 0.0 < g_ratio < 1.0:
            raise TranspathError(f"g_ratio: must be in (0, 1), got {g_ratio}")
        if not tau > 0:
            raise TranspathError(f"tau: must be > 0, got {tau}")
        self.g_ratio = float(g_ratio)
        self.tau = float(tau)
        self.corner_cutting = bool(corner_cutting)
        self.max_iters = max_iters
        self.exact = bool(exact)
        self.move_costs = bool(move_costs)
        if checkpoint_every is not None and int(checkpoint_every) < 1:
            raise TranspathError(f"checkpoint_every: must be >= 1, got {checkpoint_every}")
        self.checkpoint_every = None if checkpoint_every is None else int(checkpoint_every)

    def forward(self, cost_maps: torch.Tensor, grids: torch.Tensor, starts: torch.Tensor,
                goals: torch.Tensor, heuristic: torch.Tensor | None = None) -> DiffAstarResult:
        """Search every task of the batch; see :class:`DiffAstarResult`.

        ``heuristic``: (B, H, W) per-cell h replacing the octile distance (e.g.
        ``octile / cf`` for WA*+CF trained through the search; differentiable).
        """
        if cost_maps.ndim != 3 or grids.shape != cost_maps.shape:
            raise TranspathError(f"cost_maps and grids: expected the same (B, H, W) shape, got "
                                 f"{tuple(cost_maps.shape)} and {tuple(grids.shape)}")
        b, h, w = cost_maps.shape
        dev, dt = cost_maps.device, cost_maps.dtype
        starts = torch.as_tensor(starts, device=dev).long().reshape(b, 2)
        goals = torch.as_tensor(goals, device=dev).long().reshape(b, 2)
        free = (~torch.as_tensor(grids, device=dev).bool()).to(dt)
        ar = torch.arange(b, device=dev)
        if not (free[ar, starts[:, 0], starts[:, 1]].all() and
                free[ar, goals[:, 0], goals[:, 1]].all()):
            raise TranspathError("starts and goals must be free cells")
        if heuristic is None:
            hmap = octile_maps(goals, h, w, dt, dev)
        elif heuristic.shape != cost_maps.shape:
            raise TranspathError(f"heuristic: expected shape {tuple(cost_maps.shape)}, got "
                                 f"{tuple(heuristic.shape)}")
        else:
            hmap = heuristic.to(dt)

        opened = torch.zeros(b, h, w, device=dev, dtype=dt)
        opened[ar, starts[:, 0], starts[:, 1]] = 1.0
        closed = torch.zeros_like(opened)
        g = torch.zeros_like(opened)
        seq = torch.zeros_like(opened)  # insertion order (exact selection's last key)
        # exact selection's keys: g's move counts (cardinal << 32 | diagonal, as the
        # compiled engine's) and the cost map's sum along the path
        cnt = torch.zeros(b, h * w, device=dev, dtype=torch.long)
        psum = torch.zeros(b, h * w, device=dev, dtype=dt)
        parents = torch.full((b, h * w), -1, device=dev, dtype=torch.long)
        done = torch.zeros(b, device=dev, dtype=torch.bool)
        found = torch.zeros(b, device=dev, dtype=torch.bool)
        expansions = torch.zeros(b, device=dev, dtype=torch.long)

        # the 8 moves in the compiled engine's order: offsets, costs and, per task and
        # cell n, whether the move into n is legal (n free; without corner cutting also
        # the two side cells), (B, 8, H*W)
        mv = torch.as_tensor(MOVES, device=dev, dtype=torch.long)
        mcost = torch.as_tensor(MOVE_COSTS, device=dev, dtype=dt) * float(self.move_costs)
        oks = []
        for dr, dc in MOVES.tolist():
            ok = free
            if dr and dc and not self.corner_cutting:
                ok = ok * _shift(free, 0, dc) * _shift(free, dr, 0)
            oks.append(ok.flatten(1))
        legal = torch.stack(oks, 1)
        korder = torch.arange(8, device=dev, dtype=dt)[None]
        cstep = torch.tensor([1 if dr and dc else _CNT_CARD for dr, dc in MOVES.tolist()],
                             device=dev, dtype=torch.long)
        # octile = hc + hd * sqrt(2) (hc = max - min, hd = min of the distances): exact f
        rows = torch.arange(h, device=dev)[None, :, None]
        cols = torch.arange(w, device=dev)[None, None, :]
        adr = (rows - goals[:, 0, None, None]).abs()
        adc = (cols - goals[:, 1, None, None]).abs()
        hd = torch.minimum(adr, adc)
        hcd = (adr + adc - 2 * hd, hd) if heuristic is None else None

        iters = h * w if self.max_iters is None else int(self.max_iters)
        consts = (hmap, cost_maps.flatten(1), goals[:, 0] * w + goals[:, 1], legal, mv, mcost,
                  korder, cstep, hcd)
        state = (g, closed, opened, seq, parents, done, found, expansions, cnt, psum)
        chunk = self.checkpoint_every or iters
        grad = torch.is_grad_enabled() and (cost_maps.requires_grad or hmap.requires_grad)
        for t0 in range(0, iters, chunk):
            t1 = min(iters, t0 + chunk)
            if self.checkpoint_every and grad:
                # keep only the chunk boundaries' state for backward; the chunk's graph
                # is rebuilt (the same selections: they are deterministic) when needed
                state = checkpoint(self._iterate, t0, t1, consts, *state, use_reentrant=False)
            else:
                state = self._iterate(t0, t1, consts, *state)
            if not bool(self._active(state).any()):
                break
        g, closed, opened, seq, parents, done, found, expansions, cnt, psum = state

        paths = self._trace(parents, starts, goals, found, h, w, dt)
        costs = torch.where(found, g[ar, goals[:, 0], goals[:, 1]].detach(),
                            torch.full((b,), math.inf, device=dev, dtype=dt))
        return DiffAstarResult(closed, paths, expansions, found, costs)

    @staticmethod
    def _active(state: tuple[torch.Tensor, ...]) -> torch.Tensor:
        """Tasks still searching: not done, something open."""
        opened, done = state[2], state[5]
        return ~done & (opened.flatten(1).amax(1) > 0.5)

    def _iterate(self, t0: int, t1: int, consts: tuple[torch.Tensor, ...],
                 *state: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Iterations ``t0 .. t1 - 1`` of the search (functional: new state tensors)."""
        hmap, cost_flat, goal_flat, legal, mv, mcost, korder, cstep, hcd = consts
        g, closed, opened, seq, parents, done, found, expansions, cnt, psum = state
        b, h, w = g.shape
        dev, dt = g.device, g.dtype
        # exact selection with move costs: g and f from the move counts (canonical, as the
        # compiled engine's: exact ties) plus the cost map's sum; f = g + c * h with
        # c = (1 - g_ratio) / g_ratio, which orders like g_ratio * g + (1 - g_ratio) * h
        canon = self.exact and self.move_costs
        wh = (1.0 - self.g_ratio) / self.g_ratio
        for t in range(t0, t1):
            active = self._active((g, closed, opened, seq, parents, done))
            if not bool(active.any()):
                break
            if canon:
                gk = self._count_g(cnt).reshape(b, h, w) + psum.reshape(b, h, w)
                if hcd is None:
                    f = gk + wh * hmap
                else:
                    a = (cnt >> 32).to(dt).reshape(b, h, w)
                    d = (cnt & 0xFFFFFFFF).to(dt).reshape(b, h, w)
                    f = ((a + wh * hcd[0].to(dt)) + (d + wh * hcd[1].to(dt)) * _SQRT2
                         + psum.reshape(b, h, w))
                sel, vidx = self._select(f.to(dt), gk.to(dt), seq, opened)
            else:
                f = self.g_ratio * g + (1.0 - self.g_ratio) * hmap
                sel, vidx = self._select(f, g, seq, opened)
            sel = sel * active.to(dt)[:, None, None]
            expansions = expansions + active.long()
            closed = torch.clamp(closed + sel, 0.0, 1.0)
            hit = active & (vidx == goal_flat)
            found = found | hit
            done = done | hit
            go = active & ~hit
            # OPEN only gates later selections (through detached masks): no gradient path,
            # so it stays out of the autograd graph (memory)
            opened = opened.flatten(1).scatter(1, vidx[:, None], torch.where(
                active[:, None], 0.0, opened.flatten(1).gather(1, vidx[:, None]))).reshape(b, h, w)
            # the selected cell's g (differentiable through the selection) and its 8
            # neighbours by index arithmetic; an illegal move points at the selected cell
            # itself with nothing to update, so the scatters below never collide
            gv = (sel * g).flatten(1).sum(1, keepdim=True)
            rr = (vidx // w)[:, None] + mv[None, :, 0]
            cc = (vidx % w)[:, None] + mv[None, :, 1]
            inb = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
            nidx = torch.where(inb, rr * w + cc, vidx[:, None])
            legal_k = (legal.gather(2, nidx[:, :, None])[:, :, 0] > 0.5) & inb & go[:, None]
            g2 = gv + mcost + cost_flat.gather(1, nidx)
            cnt2 = cnt.gather(1, vidx[:, None]) + cstep[None]
            psum2 = psum.gather(1, vidx[:, None]) + cost_flat.detach().gather(1, nidx)
            if canon:
                g_new = self._count_g(cnt2) + psum2
                g_old = self._count_g(cnt.gather(1, nidx)) + psum.gather(1, nidx)
            else:
                g_new = g2.detach()
                g_old = g.detach().flatten(1).gather(1, nidx)
            op_k = opened.flatten(1).gather(1, nidx) > 0.5
            cl_k = closed.detach().flatten(1).gather(1, nidx) > 0.5
            upd_k = legal_k & ((~op_k & ~cl_k) | (op_k & (g_new < g_old)))
            upd = torch.zeros(b, h * w, device=dev, dtype=torch.bool).scatter(1, nidx, upd_k)
            g2map = torch.zeros(b, h * w, device=dev, dtype=dt).scatter(1, nidx, g2)
            g = torch.where(upd.reshape(b, h, w), g2map.reshape(b, h, w), g)
            opened = torch.where(upd.reshape(b, h, w), 1.0, opened)
            seqk = (8.0 * (t + 1) + korder).expand(b, 8)
            seq = torch.where(upd, torch.zeros_like(upd, dtype=dt).scatter(1, nidx, seqk),
                              seq.flatten(1)).reshape(b, h, w)
            parents = torch.where(upd, vidx[:, None], parents)
            cnt = torch.where(upd, torch.zeros_like(cnt).scatter(1, nidx, cnt2), cnt)
            psum = torch.where(upd, torch.zeros_like(psum).scatter(1, nidx, psum2), psum)
        return g, closed, opened, seq, parents, done, found, expansions, cnt, psum

    @staticmethod
    def _count_g(cnt: torch.Tensor) -> torch.Tensor:
        """The canonical g of move-count words (``search._kernels.count_g``), float64."""
        return (cnt >> 32).double() + (cnt & 0xFFFFFFFF).double() * _SQRT2

    def _select(self, f: torch.Tensor, g: torch.Tensor, seq: torch.Tensor,
                opened: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(selection map (B, H, W), selected flat cell (B,)); the map is one-hot in the
        forward pass, with the softmax's gradient unless ``exact``."""
        b = f.shape[0]
        is_open = opened.detach() > 0.5
        if self.exact:
            inf = torch.tensor(math.inf, device=f.device, dtype=f.dtype)
            fo = torch.where(is_open, f.detach(), inf)
            cand = is_open & (fo == fo.flatten(1).amin(1)[:, None, None])
            go = torch.where(cand, g.detach(), -inf)
            cand &= go == go.flatten(1).amax(1)[:, None, None]
            idx = torch.where(cand, seq, inf).flatten(1).argmin(1)
            return F.one_hot(idx, f[0].numel()).to(f.dtype).reshape_as(f), idx
        logits = torch.where(is_open, -f / self.tau, torch.full_like(f, -math.inf)).flatten(1)
        # a task with no open cell gets an all -inf row: keep it finite (it is masked out)
        logits = torch.where(is_open.flatten(1).any(1, keepdim=True), logits,
                             torch.zeros_like(logits))
        soft = torch.softmax(logits, dim=1)
        idx = soft.detach().argmax(1)
        hard = F.one_hot(idx, soft.shape[1]).to(soft.dtype)
        return (hard + soft - soft.detach()).reshape(b, *f.shape[1:]), idx

    @staticmethod
    def _trace(parents: torch.Tensor, starts: torch.Tensor, goals: torch.Tensor,
               found: torch.Tensor, h: int, w: int, dt: torch.dtype) -> torch.Tensor:
        b = parents.shape[0]
        paths = np.zeros((b, h * w), dtype=np.float32)
        par = parents.cpu().numpy()
        for i in np.flatnonzero(found.cpu().numpy()):
            n = int(goals[i, 0]) * w + int(goals[i, 1])
            s = int(starts[i, 0]) * w + int(starts[i, 1])
            for _ in range(h * w):
                paths[i, n] = 1.0
                if n == s:
                    break
                n = int(par[i, n])
        return torch.from_numpy(paths).to(device=parents.device, dtype=dt).reshape(b, h, w)
