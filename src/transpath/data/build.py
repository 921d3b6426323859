"""Build a TMP dataset: 64x64 maps (or ``map_size`` a side, for the whole-map sources),
tasks and stored PPM targets, on disk.

Layout of a dataset folder (every array a memory-mappable ``.npy``)::

    manifest.json               written last, atomically: the build is complete
    <split>/maps.npy            (M, S, S) bool (S = 64, or ``map_size``), True = blocked; map m is variant
                                m % 16 of base map m // 16
    <split>/tasks.npy           (T,) structured, see TASK_DTYPE; tasks of map m are
                                rows m * tasks_per_map ... (m + 1) * tasks_per_map - 1
    <split>/ppm_index.npy       (P,) uint16 flat cell index (r * S + c) of the PPM
                                target's nonzero cells, task by task
    <split>/ppm_value.npy       (P,) float16 their values (>= 0.95; 1 on the path)
    <split>/base_sources.npy    (B, 4, 2) int32 (class index, map index) of each
                                base map's quadrants in the source split
    <split>/variants.npy        (B, 16, 4) int8 quadrant transforms of each variant;
                                for the whole-map sources (families, maps) variants
                                1-7 are whole-map symmetries, stored as -t (t = 1..7)

Work is cut into chunks of :data:`CHUNK_BASE_MAPS` base maps; each chunk's
result is written atomically to ``.parts/`` so a killed build resumes where it
stopped. Every random draw is seeded from (seed, split, base map), so the bytes
do not depend on chunking, on the number of worker processes, nor on the executor
(:mod:`transpath.executor`: local processes or a Ray cluster). Local workers write
their chunk files themselves; Ray workers send them back to the driver, which
writes them, unless ``shared_out`` says that every node sees ``out`` at the same
path.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import shutil
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from transpath.data import groundtruth as G
from transpath.data.tmp import N_VARIANTS, make_variant, tile, transform, variant_transforms
from transpath.errors import TranspathError
from transpath.executor import Executor, LocalExecutor
from transpath.io.atomic import atomic_path, atomic_write_bytes
from transpath.io.download import sha256_file
from transpath.search import fields as F

FORMAT_VERSION = 2  # 2: PPM normalised by min(Theta*, best field route)
SPLITS = ("train", "val", "test")
_SPLIT_ID = {"train": 0, "val": 1, "test": 2}
SOURCES = ("mp", "procedural", "diverse", "families", "maps")
#: sources whose base maps are whole maps (not four independently drawn 32x32 quadrants)
WHOLE_MAP_SOURCES = ("families", "maps")
CHUNK_BASE_MAPS = 8
#: the default side of every map (the TMP format; quadrant sources are 64 only)
MAP_SIZE = 64
QUAD = 32
#: the sides a whole-map source may be built at (even: variants 8-15 mix its quadrants;
#: at most 256, so a flat cell index fits ppm_index's uint16)
MAP_SIZES = tuple(range(32, 257, 16))
MANIFEST = "manifest.json"
_PARTS = ".parts"

TASK_DTYPE = np.dtype([
    ("map", "<i4"),            # row of maps.npy
    ("start", "<i2", (2,)),    # (row, col)
    ("goal", "<i2", (2,)),     # (row, col)
    ("optimal_cost", "<f8"),   # 8-connected optimal cost (= h*(start))
    ("hardness", "<f8"),       # optimal_cost / octile(start, goal)
    ("theta_cost", "<f8"),     # Theta* path cost start -> goal
    ("ppm_offset", "<i8"),     # first entry in ppm_index / ppm_value
    ("ppm_count", "<i4"),      # number of entries
])


#: Upper bound of ``--base-maps`` (the paper's dataset has 4,000).
MAX_BASE_MAPS = 10_000_000


@dataclass(frozen=True)
class BuildConfig:
    """Everything that determines a dataset's bytes (stored in the manifest)."""

    source: str = "mp"
    base_maps: int = 4000
    tasks_per_map: int = 10
    seed: int = 0
    corner_cutting: bool = True
    ppm_costs: str = G.DEFAULT_PPM_COSTS
    min_component: int = G.MIN_COMPONENT
    #: diverse / families sources only: the classes to draw (None: the default set)
    classes: tuple[str, ...] | None = None
    #: maps source only: the user's .map files (sorted paths) and how they become 64x64
    #: maps ("tiles": every 64x64 window at stride 64 holding free space; "rescale": the
    #: whole map resampled; "both")
    map_files: tuple[str, ...] | None = None
    map_mode: str = "both"
    #: the side of every map (whole-map sources only may differ from 64)
    map_size: int = MAP_SIZE

    def __post_init__(self) -> None:
        if self.classes is not None and not isinstance(self.classes, tuple):
            object.__setattr__(self, "classes", tuple(self.classes))
        if self.map_files is not None and not isinstance(self.map_files, tuple):
            object.__setattr__(self, "map_files", tuple(str(f) for f in self.map_files))

    def split_sizes(self) -> dict[str, int]:
        """Base maps per split, 8:1:1 (val and test get floor(N/10), at least 1)."""
        n_val = max(1, self.base_maps // 10)
        return {"train": self.base_maps - 2 * n_val, "val": n_val, "test": n_val}

    def estimated_bytes(self, base_maps: int | None = None) -> float:
        """Rough size of the finished dataset on disk (maps, tasks, sparse PPM)."""
        n = self.base_maps if base_maps is None else base_maps
        maps = n * N_VARIANTS
        side = self.map_size / MAP_SIZE
        return maps * self.map_size ** 2 + maps * self.tasks_per_map * (64 + 150 * 4 * side)

    def validate(self) -> None:
        if self.source not in SOURCES:
            raise TranspathError(f"--source: expected one of {', '.join(SOURCES)}, got {self.source!r}")
        if self.base_maps < 3:
            raise TranspathError(f"--base-maps: need at least 3 (one per split), got {self.base_maps}")
        if self.base_maps > MAX_BASE_MAPS:
            raise TranspathError(f"--base-maps: at most {MAX_BASE_MAPS:,} (about "
                                 f"{self.estimated_bytes(MAX_BASE_MAPS) / 2**40:.0f} TiB), got "
                                 f"{self.base_maps:,}")
        if self.tasks_per_map < 1:
            raise TranspathError(f"--tasks-per-map: need at least 1, got {self.tasks_per_map}")
        if self.min_component < 2:
            raise TranspathError(f"min_component: need at least 2, got {self.min_component}")
        G.check_ppm_costs(self.ppm_costs)
        if self.classes is not None:
            from transpath.data.diverse import ALL_DIVERSE_CLASSES
            from transpath.data.families import TRAIN_FAMILIES

            if self.source not in ("diverse", "families"):
                raise TranspathError("--classes: only for --source diverse or families")
            known = ALL_DIVERSE_CLASSES if self.source == "diverse" else TRAIN_FAMILIES
            bad = [c for c in self.classes if c not in known]
            if bad or not self.classes or len(set(self.classes)) != len(self.classes):
                raise TranspathError(f"--classes: expected distinct names from "
                                     f"{', '.join(known)}, got {list(self.classes)}")
        if self.map_size not in MAP_SIZES:
            raise TranspathError(f"--map-size: expected a multiple of 16 in 32..256, got "
                                 f"{self.map_size}")
        if self.map_size != MAP_SIZE and self.source not in WHOLE_MAP_SOURCES:
            raise TranspathError(f"--map-size: only for --source {' or '.join(WHOLE_MAP_SOURCES)} "
                                 f"(the {self.source} maps are tiled from 32x32 quadrants)")
        if (self.source == "maps") != (self.map_files is not None):
            raise TranspathError("--maps: needed with --source maps, and only there")
        if self.source == "maps":
            from transpath.data.usermaps import MAP_MODES

            if not self.map_files:
                raise TranspathError("--maps: no .map files given")
            if self.map_mode not in MAP_MODES:
                raise TranspathError(f"--map-mode: expected one of {', '.join(MAP_MODES)}, "
                                     f"got {self.map_mode!r}")

    def manifest_config(self) -> dict:
        """The config as the manifest stores it (``classes`` only when set, so that the
        manifests of default builds stay as they were)."""
        cfg = asdict(self)
        if cfg["map_size"] == MAP_SIZE:  # manifests of 64x64 builds stay as they were
            del cfg["map_size"]
        if cfg["classes"] is None:
            del cfg["classes"]
        else:
            cfg["classes"] = list(cfg["classes"])
        if cfg["map_files"] is None:  # default builds' manifests stay as they were
            del cfg["map_files"], cfg["map_mode"]
        else:
            cfg["map_files"] = list(cfg["map_files"])
        return cfg


# --------------------------------------------------------------------------- sources


def load_source_pool(config: BuildConfig, split: str, mp_dir: Path | None
                     ) -> tuple[np.ndarray, np.ndarray, dict[str, str]]:
    """The split's 32x32 maps pooled over classes.

    Returns ``(maps (P, 32, 32) bool, ids (P, 2) int32 (class index, index), checksums)``.
    """
    if config.source in WHOLE_MAP_SOURCES:
        return _whole_map_pool(config, split)
    if config.source == "mp":
        from transpath.data.mp import MP_CLASSES, load_mp, mp_source_checksums

        by_class = load_mp(mp_dir, split)
        checks = mp_source_checksums(mp_dir)
        classes = list(MP_CLASSES)
    elif config.source == "diverse":
        from transpath.data.diverse import DIVERSE_CLASSES, generate_diverse_split

        classes = list(DIVERSE_CLASSES if config.classes is None else config.classes)
        n_base = config.split_sizes()[split]
        per_class = max(1, math.ceil(4 * n_base / len(classes)))
        by_class = generate_diverse_split(split, per_class, seed=config.seed, classes=classes)
        checks = {}
    else:
        from transpath.data.mp import MP_CLASSES
        from transpath.data.procedural import generate_split

        n_base = config.split_sizes()[split]
        per_class = max(1, math.ceil(4 * n_base / len(MP_CLASSES)))
        by_class = generate_split(split, per_class, seed=config.seed)
        classes = [c for c in MP_CLASSES if c in by_class]
        checks = {}
    maps, ids = [], []
    for ci, cls in enumerate(classes):
        arr = np.ascontiguousarray(by_class[cls], dtype=bool)
        if arr.ndim != 3 or arr.shape[1:] != (QUAD, QUAD):
            raise TranspathError(f"source {config.source}: class {cls} maps have shape {arr.shape}")
        maps.append(arr)
        ids.append(np.stack([np.full(len(arr), ci), np.arange(len(arr))], axis=1))
    pool = np.concatenate(maps)
    if config.source in ("procedural", "diverse"):
        checks = {f"{config.source}-{split}": hashlib.sha256(pool.tobytes()).hexdigest()}
    return pool, np.concatenate(ids).astype(np.int32), checks


def _whole_map_pool(config: BuildConfig, split: str
                    ) -> tuple[np.ndarray, np.ndarray, dict[str, str]]:
    """The quadrants of the split's whole ``map_size`` maps, four per map in order (see
    :func:`load_source_pool`); ``ids`` hold (class index, map index) of each quadrant."""
    n_base = config.split_sizes()[split]
    s, q = config.map_size, config.map_size // 2
    if config.source == "families":
        from transpath.data.families import TRAIN_FAMILIES, family_map

        classes = list(TRAIN_FAMILIES if config.classes is None else config.classes)
        cls = np.arange(n_base) % len(classes)
        whole = np.stack([family_map(classes[c], s, config.seed, i, split)
                          for i, c in enumerate(cls)]) if n_base else np.zeros((0, s, s), bool)
    else:
        from transpath.data.usermaps import user_map_split

        whole, cls = user_map_split([Path(f) for f in config.map_files or ()],
                                    split, n_base, config.seed, config.map_mode, s)
    quads = np.stack([whole[:, :q, :q], whole[:, :q, q:],
                      whole[:, q:, :q], whole[:, q:, q:]], axis=1)
    pool = np.ascontiguousarray(quads.reshape(-1, q, q))
    ids = np.stack([np.repeat(cls, 4), np.repeat(np.arange(len(whole)), 4)], axis=1)
    checks = {f"{config.source}-{split}": hashlib.sha256(pool.tobytes()).hexdigest()}
    return pool, ids.astype(np.int32), checks


def assign_quadrants(n_base: int, pool_size: int, seed: int, split: str) -> np.ndarray:
    """Pool indices of each base map's four quadrants, (n_base, 4) int64.

    Concatenated random permutations of the pool, cut into groups of four: every
    32x32 map is used floor or ceil(4 * n_base / pool_size) times.
    """
    rng = np.random.default_rng([seed, _SPLIT_ID[split], 0])
    need = 4 * n_base
    reps = math.ceil(need / pool_size)
    order = np.concatenate([rng.permutation(pool_size) for _ in range(reps)])[:need]
    return order.reshape(n_base, 4)


# --------------------------------------------------------------------------- one chunk


def build_chunk(config: BuildConfig, split: str, first_base: int,
                quadrants: np.ndarray) -> dict[str, np.ndarray]:
    """Maps, tasks and sparse PPM of base maps ``first_base ...`` (quadrants: (b, 4, S/2, S/2)).

    Task ``map`` indices and ``ppm_offset`` are local to the chunk.
    """
    cc = config.corner_cutting
    n_base = len(quadrants)
    side = config.map_size
    maps = np.empty((n_base * N_VARIANTS, side, side), dtype=bool)
    variants = np.empty((n_base, N_VARIANTS, 4), dtype=np.int8)
    tasks = np.zeros(n_base * N_VARIANTS * config.tasks_per_map, dtype=TASK_DTYPE)
    idx_parts: list[np.ndarray] = []
    val_parts: list[np.ndarray] = []
    offset = 0
    ti = 0
    for j in range(n_base):
        rng = np.random.default_rng([config.seed, _SPLIT_ID[split], 1, first_base + j])
        q = quadrants[j]
        variants[j] = variant_transforms(q, rng)
        whole = config.source in WHOLE_MAP_SOURCES
        if whole:  # variants 1-7: the whole map's symmetries; 8-15 mix quadrants as TMP
            variants[j, 1:8] = -np.arange(1, 8, dtype=np.int8)[:, None]
        for v in range(N_VARIANTS):
            m = j * N_VARIANTS + v
            if whole and 0 < v < 8:
                grid = transform(tile(q), v)
            else:
                grid = make_variant(q, variants[j, v]) if v else tile(q)
            maps[m] = grid
            flat = G.flat_grid(grid)
            for (sr, sc), (gr, gc), dist in G.sample_tasks(
                    grid, config.tasks_per_map, rng, corner_cutting=cc,
                    min_component=config.min_component):
                si, gi = sr * side + sc, gr * side + gc
                ppm, theta_cost, _ = G.ppm_flat(flat, side, side, si, gi,
                                                 config.ppm_costs, cc, G.PPM_THRESHOLD, dist)
                nz = np.flatnonzero(ppm)
                cost = float(dist[si])
                t = tasks[ti]
                t["map"] = m
                t["start"] = (sr, sc)
                t["goal"] = (gr, gc)
                t["optimal_cost"] = cost
                t["hardness"] = cost / G.octile((sr, sc), (gr, gc))
                t["theta_cost"] = theta_cost
                t["ppm_offset"] = offset
                t["ppm_count"] = nz.size
                idx_parts.append(nz.astype(np.uint16))
                val_parts.append(ppm[nz].astype(np.float16))
                offset += nz.size
                ti += 1
    return {
        "maps": maps,
        "tasks": tasks,
        "ppm_index": np.concatenate(idx_parts),
        "ppm_value": np.concatenate(val_parts),
        "variants": variants,
    }


def _chunk_job(args: tuple) -> tuple[str, int, int, bytes | None]:
    """Worker entry: build one chunk; write it atomically to its part file, or (part
    path None) return the file's bytes for the driver to write."""
    config_dict, split, chunk, first_base, quadrants, part_path = args
    config = BuildConfig(**config_dict)
    out = build_chunk(config, split, first_base, quadrants)
    if part_path is None:
        buf = io.BytesIO()
        np.savez(buf, **out)
        return split, chunk, len(out["tasks"]), buf.getvalue()
    with atomic_path(part_path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **out)
    return split, chunk, len(out["tasks"]), None


# --------------------------------------------------------------------------- assembly


def _save_npy(path: Path, arr: np.ndarray) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, arr, allow_pickle=False)


def _part_name(split: str, chunk: int) -> str:
    return f"{split}-{chunk:05d}.npz"


def _assemble_split(out: Path, split: str, n_chunks: int, base_sources: np.ndarray) -> int:
    parts = []
    for c in range(n_chunks):
        with np.load(out / _PARTS / _part_name(split, c), allow_pickle=False) as z:
            parts.append({k: z[k] for k in z.files})
    maps = np.concatenate([p["maps"] for p in parts])
    tasks = np.concatenate([p["tasks"] for p in parts])
    map_off = 0
    ppm_off = 0
    start = 0
    for p in parts:
        n = len(p["tasks"])
        tasks["map"][start:start + n] += map_off
        tasks["ppm_offset"][start:start + n] += ppm_off
        map_off += len(p["maps"])
        ppm_off += len(p["ppm_index"])
        start += n
    d = out / split
    d.mkdir(exist_ok=True)
    _save_npy(d / "maps.npy", maps)
    _save_npy(d / "tasks.npy", tasks)
    _save_npy(d / "ppm_index.npy", np.concatenate([p["ppm_index"] for p in parts]))
    _save_npy(d / "ppm_value.npy", np.concatenate([p["ppm_value"] for p in parts]))
    _save_npy(d / "variants.npy", np.concatenate([p["variants"] for p in parts]))
    _save_npy(d / "base_sources.npy", base_sources)
    return len(tasks)


# --------------------------------------------------------------------------- driver


def build_dataset(out: Path | str, config: BuildConfig | None = None, *,
                  mp_dir: Path | str | None = None, workers: int = 1,
                  progress: bool = True,
                  on_chunk: Callable[[int], None] | None = None,
                  executor: Executor | None = None, shared_out: bool = False) -> Path:
    """Build (or resume building) a TMP dataset in folder ``out``; returns its manifest path.

    Same ``config`` -> byte-identical files, whatever ``workers`` or ``executor``
    (default: ``workers`` local processes). An interrupted build (killed driver, or
    a task that failed beyond its retries) rerun with the same config reuses the
    finished chunks. With a non-local executor the chunks come back to this process,
    which writes them; ``shared_out``: the workers see ``out`` at the same path and
    write them there. Raises ``TranspathError`` if ``out`` holds a (partial or
    complete) build with a different config.
    """
    config = config or BuildConfig()
    config.validate()
    if workers < 1:
        raise TranspathError(f"--workers: need at least 1, got {workers}")
    if executor is None:
        executor = LocalExecutor(workers, initializer=_worker_init)
    workers_write = shared_out or executor.name == "local"
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise TranspathError(f"--out {out}: exists and is not a folder")
    cfg = config.manifest_config()
    manifest_path = out / MANIFEST
    if _complete(manifest_path, cfg, out):
        return manifest_path
    _check_disk(out, config)
    mp_dir = Path(mp_dir) if mp_dir is not None else None
    # every input is read and checked before anything is written
    sizes = config.split_sizes()
    pools = {split: load_source_pool(config, split, mp_dir) for split in SPLITS}
    checksums: dict[str, str] = {}
    for _, _, checks in pools.values():
        checksums.update(checks)
    parts_dir = _start_parts(out, cfg, checksums)

    jobs = []
    bases: dict[str, np.ndarray] = {}
    n_chunks: dict[str, int] = {}
    for split in SPLITS:
        pool, ids, _ = pools[split]
        if config.source in WHOLE_MAP_SOURCES:  # each base map is one whole map, in order
            assign = np.arange(4 * sizes[split]).reshape(-1, 4)
        else:
            assign = assign_quadrants(sizes[split], len(pool), config.seed, split)
        bases[split] = ids[assign]
        n_chunks[split] = math.ceil(sizes[split] / CHUNK_BASE_MAPS)
        for c in range(n_chunks[split]):
            lo = c * CHUNK_BASE_MAPS
            hi = min(lo + CHUNK_BASE_MAPS, sizes[split])
            part = parts_dir / _part_name(split, c)
            if part.exists():
                continue
            jobs.append((cfg, split, c, lo, pool[assign[lo:hi]],
                         part if workers_write else None,
                         (hi - lo) * N_VARIANTS * config.tasks_per_map))
    total = sum(sizes.values()) * N_VARIANTS * config.tasks_per_map
    _run_jobs(jobs, executor, parts_dir, total, progress, on_chunk)

    counts = {}
    for split in SPLITS:
        n = _assemble_split(out, split, n_chunks[split], bases[split])
        counts[split] = {"base_maps": sizes[split], "maps": sizes[split] * N_VARIANTS, "tasks": n}
    _write_manifest(out, cfg, counts, checksums)
    shutil.rmtree(parts_dir, ignore_errors=True)
    return manifest_path


def _complete(manifest_path: Path, cfg: dict, out: Path) -> bool:
    """Whether ``out`` already holds the complete build of ``cfg`` (another one: refused)."""
    if not manifest_path.exists():
        return False
    try:
        old = json.loads(manifest_path.read_text())["config"]
    except (ValueError, KeyError):
        raise TranspathError(f"{manifest_path}: unreadable manifest; remove {out} and rebuild") from None
    if old == cfg:
        return True
    raise TranspathError(f"--out {out}: holds a complete dataset built with other settings "
                         f"({old}); choose another folder or delete it")


def _start_parts(out: Path, cfg: dict, checksums: dict[str, str]) -> Path:
    """The folder of finished chunks, keyed by the settings and the sources' sha256 (a
    half-finished build of other settings or other source files is refused)."""
    cfg_bytes = json.dumps({**cfg, "source_checksums": checksums}, indent=2,
                           sort_keys=True).encode()
    parts_dir = out / _PARTS
    parts_dir.mkdir(parents=True, exist_ok=True)
    cfg_file = parts_dir / "config.json"
    started = any(parts_dir.glob("*.npz"))
    if cfg_file.exists() and started and cfg_file.read_bytes() != cfg_bytes:
        raise TranspathError(f"--out {out}: holds an unfinished build with other settings or "
                             f"source files ({cfg_file}); rerun it with those, or delete the folder")
    if not cfg_file.exists() or cfg_file.read_bytes() != cfg_bytes:  # new, or never started
        atomic_write_bytes(cfg_file, cfg_bytes)
    return parts_dir


def _run_jobs(jobs: list, executor: Executor, parts_dir: Path, total: int, progress: bool,
              on_chunk: Callable[[int], None] | None) -> None:
    """Build the missing chunks on ``executor``, with a progress bar; a chunk whose
    bytes come back is written here, atomically, as soon as it arrives."""
    from tqdm import tqdm

    done_tasks = total - sum(j[-1] for j in jobs)
    bar = tqdm(total=total, initial=done_tasks, unit="task", desc="build", disable=not progress,
               dynamic_ncols=True)
    finished = 0
    try:
        for split, chunk, n_tasks, data in executor.map_unordered(_chunk_job,
                                                                  [j[:-1] for j in jobs]):
            if data is not None:
                atomic_write_bytes(parts_dir / _part_name(split, chunk), data)
            bar.update(n_tasks)
            finished += 1
            if on_chunk is not None:
                on_chunk(finished)
    finally:
        bar.close()


def _write_manifest(out: Path, cfg: dict, counts: dict, checksums: dict[str, str]) -> None:
    """The manifest: settings, counts, sources' and files' sha256 (written last, atomically:
    its presence means the build is complete)."""
    files = {}
    for split in SPLITS:
        for name in ("maps", "tasks", "ppm_index", "ppm_value", "variants", "base_sources"):
            rel = f"{split}/{name}.npy"
            files[rel] = {"sha256": sha256_file(out / rel), "bytes": (out / rel).stat().st_size}
    manifest = {
        "format": "transpath-tmp-dataset",
        "format_version": FORMAT_VERSION,
        "config": cfg,
        "map_size": cfg.get("map_size", MAP_SIZE),
        "variants_per_base_map": N_VARIANTS,
        "ppm_threshold": G.PPM_THRESHOLD,
        "counts": counts,
        "source_checksums": checksums,
        "files": files,
    }
    atomic_write_bytes(out / MANIFEST,
                       (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode())


def _check_disk(out: Path, config: BuildConfig) -> None:
    """Refuse a build that cannot fit on the disk of ``out`` (before writing anything)."""
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    need = config.estimated_bytes() * 2  # chunks + assembled arrays exist at once
    if need > free:
        raise TranspathError(
            f"--base-maps {config.base_maps:,}: the build needs about {need / 2**30:.1f} GiB "
            f"of disk, {free / 2**30:.1f} GiB is free under {probe}")


def _worker_init() -> None:
    """Keep worker processes single-threaded (the pool provides the parallelism)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    F.distance_field  # noqa: B018 - import the kernels (numba cache) up front
