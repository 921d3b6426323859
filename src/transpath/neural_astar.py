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
   inserted;
3. closes it and opens or improves its 8 neighbours: ``g(n) = g(v) + c(v, n) + phi(n)``
   with ``c`` = 1 (cardinal) or sqrt(2) (diagonal), ``phi`` the (learned) per-cell
   cost map, and the corner-cutting rule of :mod:`transpath.grid`.

A task stops when its goal is selected (that selection counts as an expansion). With
``phi = 0`` and ``exact=True`` the expanded cells, the expansion count, the path and
its cost equal :func:`transpath.search.astar` (``tests/test_neural_astar.py``).
Training (Neural A*): ``phi`` from an encoder, loss L1 between the CLOSED map and the
optimal path's map; gradients flow through the selections into ``g`` and ``phi``.

Arrays: ``grids`` (B, H, W) bool, True = blocked; ``starts``/``goals`` (B, 2) int
(row, col); ``cost_maps`` (B, H, W) float >= 0. Works on CPU and CUDA (the device of
``cost_maps``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from transpath.errors import TranspathError
from transpath.grid import MOVE_COSTS, MOVES

#: sqrt(2) - 1, as in the compiled engine's octile distance
_OCT = math.sqrt(2.0) - 1.0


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
    no gradient flows through the selection then.
    """

    def __init__(self, g_ratio: float = 0.5, tau: float = 1.0, corner_cutting: bool = True,
                 max_iters: int | None = None, exact: bool = False):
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

    def forward(self, cost_maps: torch.Tensor, grids: torch.Tensor, starts: torch.Tensor,
                goals: torch.Tensor) -> DiffAstarResult:
        """Search every task of the batch; see :class:`DiffAstarResult`."""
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
        hmap = octile_maps(goals, h, w, dt, dev)
        goal_map = torch.zeros(b, h, w, device=dev, dtype=dt)
        goal_map[ar, goals[:, 0], goals[:, 1]] = 1.0

        opened = torch.zeros(b, h, w, device=dev, dtype=dt)
        opened[ar, starts[:, 0], starts[:, 1]] = 1.0
        closed = torch.zeros_like(opened)
        g = torch.zeros_like(opened)
        seq = torch.zeros_like(opened)  # insertion order (exact selection's last key)
        parents = torch.full((b, h * w), -1, device=dev, dtype=torch.long)
        done = torch.zeros(b, device=dev, dtype=torch.bool)
        found = torch.zeros(b, device=dev, dtype=torch.bool)
        expansions = torch.zeros(b, device=dev, dtype=torch.long)

        # the 8 moves in the compiled engine's order, with their side-cell masks
        moves = []
        for k, ((dr, dc), step) in enumerate(zip(MOVES.tolist(), MOVE_COSTS.tolist(),
                                                 strict=True)):
            ok = free
            if dr and dc and not self.corner_cutting:
                ok = ok * _shift(free, 0, dc) * _shift(free, dr, 0)
            moves.append((k, int(dr), int(dc), float(step), ok))

        iters = h * w if self.max_iters is None else int(self.max_iters)
        for t in range(iters):
            active = ~done & (opened.flatten(1).sum(1) > 0)
            if not bool(active.any()):
                break
            act = active.to(dt)[:, None, None]
            f = self.g_ratio * g + (1.0 - self.g_ratio) * hmap
            sel = self._select(f, g, seq, opened) * act
            sel_hard = (sel.detach() > 0.5).to(dt)
            expansions += active.long()
            closed = torch.clamp(closed + sel, 0.0, 1.0)
            # OPEN only gates later selections (through detached masks): no gradient path,
            # so it stays out of the autograd graph (memory)
            opened = torch.clamp(opened - sel_hard, 0.0, 1.0)
            hit = (sel_hard * goal_map).flatten(1).sum(1) > 0.5
            found |= hit
            done |= hit
            go = (active & ~hit).to(dt)[:, None, None]
            # neighbours of the selected cell, their g and their push order
            gv = (sel * g).flatten(1).sum(1)[:, None, None]
            nbr = torch.zeros_like(opened)
            step = torch.zeros_like(opened)
            order = torch.zeros_like(opened)
            for k, dr, dc, c, ok in moves:
                m = _shift(sel_hard, dr, dc) * ok
                nbr = nbr + m
                step = step + m * c
                order = order + m * k
            g2 = gv + step + cost_maps
            new = (1.0 - opened) * (1.0 - closed.detach())
            better = opened * (g2.detach() < g.detach()).to(dt)
            upd = (nbr * (new + better) * go).detach()
            g = g2 * upd + g * (1.0 - upd)
            opened = torch.clamp(opened + upd, 0.0, 1.0)
            seq = torch.where(upd > 0, 8.0 * (t + 1) + order, seq)
            vidx = sel_hard.flatten(1).argmax(1)
            parents = torch.where(upd.flatten(1) > 0, vidx[:, None], parents)

        paths = self._trace(parents, starts, goals, found, h, w, dt)
        costs = torch.where(found, g[ar, goals[:, 0], goals[:, 1]].detach(),
                            torch.full((b,), math.inf, device=dev, dtype=dt))
        return DiffAstarResult(closed, paths, expansions, found, costs)

    def _select(self, f: torch.Tensor, g: torch.Tensor, seq: torch.Tensor,
                opened: torch.Tensor) -> torch.Tensor:
        b = f.shape[0]
        is_open = opened.detach() > 0.5
        if self.exact:
            inf = torch.tensor(math.inf, device=f.device, dtype=f.dtype)
            fo = torch.where(is_open, f.detach(), inf)
            cand = is_open & (fo == fo.flatten(1).amin(1)[:, None, None])
            go = torch.where(cand, g.detach(), -inf)
            cand &= go == go.flatten(1).amax(1)[:, None, None]
            so = torch.where(cand, seq, inf).flatten(1)
            one = F.one_hot(so.argmin(1), f[0].numel()).to(f.dtype)
            return one.reshape_as(f)
        logits = torch.where(is_open, -f / self.tau, torch.full_like(f, -math.inf)).flatten(1)
        # a task with no open cell gets an all -inf row: keep it finite (it is masked out)
        logits = torch.where(is_open.flatten(1).any(1, keepdim=True), logits,
                             torch.zeros_like(logits))
        soft = torch.softmax(logits, dim=1)
        hard = F.one_hot(soft.argmax(1), soft.shape[1]).to(soft.dtype)
        return (hard + soft - soft.detach()).reshape(b, *f.shape[1:])

    @staticmethod
    def _trace(parents: torch.Tensor, starts: torch.Tensor, goals: torch.Tensor,
               found: torch.Tensor, h: int, w: int, dt: torch.dtype) -> torch.Tensor:
        b = parents.shape[0]
        paths = torch.zeros(b, h * w, device=parents.device, dtype=dt)
        par = parents.cpu()
        for i in range(b):
            if not bool(found[i]):
                continue
            n = int(goals[i, 0]) * w + int(goals[i, 1])
            s = int(starts[i, 0]) * w + int(starts[i, 1])
            for _ in range(h * w):
                paths[i, n] = 1.0
                if n == s:
                    break
                n = int(par[i, n])
        return paths.reshape(b, h, w)
