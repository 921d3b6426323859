"""Training, the run folder: run info, snapshots, warm starts, :func:`load_checkpoint`, :func:`export_run`."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import warnings
from pathlib import Path
from typing import Any

import torch

from transpath.errors import TranspathError
from transpath.io.atomic import atomic_write_text, check_writable_folder
from transpath.nn.model import ModelConfig, TransPathNet
from transpath.train.config import (
    CHECKPOINT_NAME,
    RUNTIME_FIELDS,
    TRAIN_CONFIG_NAME,
    VAL_METRICS_NAME,
    TrainConfig,
)
from transpath.train.module import TransPathModule

# Snapshots, run folder, export


def _grid_rules_and_hash(data_dir: str | None) -> dict[str, str]:
    """Metadata about the training data: manifest sha256 and corner-cutting rule."""
    if not data_dir:
        return {}
    manifest = Path(data_dir) / "manifest.json"
    if not manifest.is_file():
        return {}
    raw = manifest.read_bytes()
    out = {"data_manifest_sha256": hashlib.sha256(raw).hexdigest()}
    with contextlib.suppress(Exception):
        m = json.loads(raw)
        cc = _find_key(m, "corner_cutting")
        if cc is not None:
            out["corner_cutting"] = json.dumps(bool(cc))
        src = _find_key(m, "source")
        if isinstance(src, str):
            out["data_source"] = src
    return out


def _find_key(obj: Any, key: str) -> Any:
    """First value stored under ``key`` anywhere in nested dicts (breadth first)."""
    queue = [obj]
    while queue:
        o = queue.pop(0)
        if isinstance(o, dict):
            if key in o:
                return o[key]
            queue.extend(o.values())
    return None


def _run_metadata(module: TransPathModule, step: int, val_metrics: dict[str, float],
                  data_dir: str | None) -> dict[str, str]:
    md = {
        "source": "transpath train",
        "train_config": json.dumps(module.config.to_dict(), sort_keys=True),
        "global_step": str(int(step)),
        "samples_seen": str(int(step) * module.config.batch_size *
                            (module.trainer.world_size if module._trainer is not None else 1)),
        "wall_time_s": f"{module.wall_seconds():.1f}",
        "val_metrics": json.dumps(val_metrics, sort_keys=True),
    }
    md.update(_grid_rules_and_hash(data_dir))
    return md


def write_snapshot(run_dir: Path, module: TransPathModule, step: int,
                   val_metrics: dict[str, float]) -> Path | None:
    """``RUN_DIR/snapshots/step_XXXXXXXX.safetensors`` (fp32) for learning curves."""
    try:
        from transpath.nn.weights import save_weights
    except ImportError:  # pragma: no cover - weights I/O not installed
        warnings.warn("transpath.nn.weights missing: no weights snapshot written", stacklevel=2)
        return None
    path = run_dir / "snapshots" / f"step_{int(step):08d}.safetensors"
    path.parent.mkdir(parents=True, exist_ok=True)
    data_dir = read_run_info(run_dir).get("data_dir")
    save_weights(path, module.model, module.model_config, dtype="fp32",
                 extra_metadata=_run_metadata(module, step, val_metrics, data_dir))
    return path


def read_run_info(run_dir: Path) -> dict[str, Any]:
    p = run_dir / TRAIN_CONFIG_NAME
    if not p.is_file():
        return {}
    try:
        return json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def prepare_run_dir(run_dir: Path, config: TrainConfig, data_dir: str | None,
                    resume: bool) -> TrainConfig:
    """Create/check the run folder; returns the config to use (the saved one on resume)."""
    ckpt = run_dir / "checkpoints" / CHECKPOINT_NAME
    info_path = run_dir / TRAIN_CONFIG_NAME
    if resume:
        if not ckpt.is_file():
            raise FileNotFoundError(f"--resume: no checkpoint {ckpt} (nothing to resume; "
                                    "start without --resume)")
        info = read_run_info(run_dir)
        if "train_config" not in info:
            raise TranspathError(f"--resume: {info_path} is missing or unreadable")
        saved = TrainConfig.from_dict(info["train_config"])
        sd, cd = saved.to_dict(), config.to_dict()
        if saved.plan_minutes is not None and saved.plan_minutes == config.plan_minutes:
            for k in ("epochs", "samples_per_epoch"):  # chosen by the plan
                cd[k] = sd[k]
        diffs = [k for k in sd if k not in RUNTIME_FIELDS and sd[k] != cd[k]]
        if diffs:
            raise TranspathError(
                f"--resume: {', '.join(diffs)} differ(s) from the run in {run_dir} "
                f"(saved: {', '.join(f'{d}={getattr(saved, d)!r}' for d in diffs)}); only "
                f"{', '.join(sorted(RUNTIME_FIELDS))} may change on resume"
            )
        for name in RUNTIME_FIELDS:
            setattr(saved, name, getattr(config, name))
        saved_data = info.get("data_dir")
        if data_dir is not None and saved_data is not None and \
                Path(data_dir).resolve() != Path(saved_data).resolve():
            warnings.warn(f"resuming with --data {data_dir}, the run used {saved_data}",
                          stacklevel=2)
        return saved
    if ckpt.exists():
        raise TranspathError(f"--out {run_dir} already holds a run ({ckpt}); pass --resume to "
                             "continue it or choose another folder")
    check_writable_folder(run_dir, f"--out {run_dir}", missing_ok=True)
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise TranspathError(f"--out {run_dir}: cannot create the run folder ({e.strerror})"
                             ) from None
    return config



def write_run_info(run_dir: Path, config: TrainConfig, data_dir: str | None,
                   extra: dict[str, Any] | None = None) -> None:
    """Write the run's info (:data:`TRAIN_CONFIG_NAME`): its configs, data folder, ``extra``."""
    info = {"train_config": config.to_dict(), "model_config": config.model_config().to_dict(),
            "data_dir": str(Path(data_dir).resolve()) if data_dir is not None else None,
            **(extra or {})}
    atomic_write_text(run_dir / TRAIN_CONFIG_NAME, json.dumps(info, indent=1, sort_keys=True)
                      + "\n")


def _init_training_hours(path: str) -> tuple[float | None, float | None]:
    """``(training_hours, training_cpu_hours)`` recorded in an ``--init`` weights file
    (None where unknown: the official weights, or a file without the metadata)."""
    if path == "official":
        return None, None
    try:
        from safetensors import safe_open

        with safe_open(path, framework="pt") as f:
            meta = f.metadata() or {}
        h = float(meta["training_hours"])
    except Exception:  # noqa: BLE001 - missing file or key: unknown, said so in the metadata
        return None, None
    try:
        cpu = float(meta.get("training_cpu_hours", "nan"))
    except ValueError:
        cpu = None
    return h, (cpu if cpu == cpu else None)


def load_init_weights(module: TransPathModule, path: str) -> None:
    """Copy weights from a .safetensors file (``'official'``: the official port)."""
    from transpath.nn.weights import load_weights

    if path == "official":
        from transpath.nn.official import official_weights_path

        p = official_weights_path(module.config.mode)
        if not p.is_file():
            raise FileNotFoundError(f"--init official: {p} is missing; run "
                                    "`transpath weights fetch-official` first")
        path = str(p)
    model, _ = load_weights(path)
    # A warm start may come from another mode (e.g. h from cf: same inputs, same shapes);
    # everything else about the architecture must match.
    theirs = {k: v for k, v in model.config.to_dict().items() if k != "mode"}
    ours = {k: v for k, v in module.model_config.to_dict().items() if k != "mode"}
    if theirs != ours:
        raise TranspathError(
            f"--init {path}: its architecture ({model.config.name}) does not match the "
            f"run's ({module.model_config.name}); only the mode may differ"
        )
    module.model.load_state_dict(model.state_dict())




def load_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read one of our Lightning checkpoints (``torch.load(weights_only=True)``)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such checkpoint")
    try:
        ckpt = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:
        raise TranspathError(f"{p}: not a readable transpath checkpoint ({e})") from None
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "transpath" not in ckpt:
        raise TranspathError(f"{p}: not a transpath training checkpoint")
    return ckpt


def _machine_description(tcfg: dict[str, Any]) -> str:
    """Where a run is exported (assumed to be where it trained): CPU/GPU, cores, threads."""
    import platform

    dev = "cuda" if tcfg.get("accelerator") == "cuda" or (
        tcfg.get("accelerator") == "auto" and torch.cuda.is_available()) else "cpu"
    if dev == "cuda":
        return f"cuda ({torch.cuda.get_device_name(0)})"
    return (f"cpu ({platform.machine()}, {os.cpu_count()} cores, "
            f"{tcfg.get('threads') or 'default'} torch threads)")


def _model_from_checkpoint(ckpt: dict[str, Any], mcfg: ModelConfig, ck_path: Path
                           ) -> TransPathNet:
    """The network of a Lightning checkpoint (its ``model.`` weights), in eval mode."""
    model = TransPathNet(mcfg)
    prefix = "model."
    sd = {k[len(prefix):]: v.contiguous() for k, v in ckpt["state_dict"].items()
          if k.startswith(prefix)}
    try:
        model.load_state_dict(sd)
    except RuntimeError as e:
        raise TranspathError(f"{ck_path}: weights do not match the saved model config ({e})") from None
    return model.eval()


def _checkpoint_val_metrics(ckpt: dict[str, Any], run: Path, step: int) -> dict[str, float]:
    """The validation metrics of the checkpoint's step (the run's metrics file when it is
    of that step, else those the checkpoint callback saved)."""
    val_metrics: dict[str, float] = {}
    for key, state in ckpt.get("callbacks", {}).items():
        if "RunCheckpoint" in str(key) and isinstance(state, dict):
            val_metrics = dict(state.get("val_metrics", {}))
    with contextlib.suppress(Exception):
        vm = json.loads((run / VAL_METRICS_NAME).read_text())
        if int(vm["global_step"]) == step:
            val_metrics = dict(vm["metrics"])
    return val_metrics


def _add_init_chain(md: dict[str, str], tcfg: dict[str, Any], info: dict[str, Any]) -> None:
    """A warm start counts the training that made its starting weights, and a distilled
    network its teacher's: the budget is "from scratch", so training_hours sums this run,
    its --init chain and its --teacher's."""
    h = float(info.get("wall_seconds", 0.0)) / 3600.0
    cpu = float(info.get("cpu_seconds", 0.0)) / 3600.0
    for key, label in (("init_weights", "init"), ("teacher", "teacher")):
        src = tcfg.get(key)
        if not src:
            continue
        prev_h, prev_cpu = _init_training_hours(str(src))
        md[key] = str(src)
        md[f"{label}_training_hours"] = "unknown" if prev_h is None else f"{prev_h:.3f}"
        if prev_h is not None:
            h += prev_h
            cpu += prev_cpu or 0.0
            md["training_hours"] = f"{h:.3f}"
            md["training_cpu_hours"] = f"{cpu:.3f}"


def _train_map_sizes(folders: list[Any]) -> list[int]:
    """The map sides of the training datasets (their manifests' ``map_size``), sorted;
    folders that are gone or unreadable are left out."""
    from transpath.data.dataset import read_manifest

    sizes = set()
    for d in folders:
        if d is None:
            continue
        with contextlib.suppress(Exception):
            sizes.add(int(read_manifest(d).get("map_size", 64)))
    return sorted(sizes)


def export_run(
    run_dir: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    dtype: str = "fp32",
    checkpoint: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the run's latest weights (or ``checkpoint``'s) to ``out`` (.safetensors).

    The file's metadata holds the model config (preset, mode), grid rules
    (corner_cutting), data manifest sha256, validation metrics, samples seen and
    training wall time; load it with :func:`transpath.nn.weights.load_weights`.
    """
    from transpath.nn.weights import save_weights

    run = Path(run_dir)
    if not run.is_dir():
        raise FileNotFoundError(f"{run}: no such run folder")
    ck_path = Path(checkpoint) if checkpoint is not None else run / "checkpoints" / CHECKPOINT_NAME
    if not ck_path.is_file():
        raise FileNotFoundError(f"{ck_path}: no checkpoint (has `transpath train --out {run}` "
                                "saved one yet?)")
    if dtype not in ("fp32", "fp16"):
        raise TranspathError(f"--dtype must be fp32 or fp16, got {dtype!r}")
    ckpt = load_checkpoint(ck_path)
    info = ckpt["transpath"]
    mcfg = ModelConfig.from_dict(info["model_config"])
    model = _model_from_checkpoint(ckpt, mcfg, ck_path)
    step = int(ckpt.get("global_step", 0))
    val_metrics = _checkpoint_val_metrics(ckpt, run, step)
    tcfg = info.get("train_config", {})
    samples_seen = int(info.get("samples_seen", 0))
    md = {
        "source": f"transpath train ({run.name})",
        "train_config": json.dumps(tcfg, sort_keys=True),
        "global_step": str(step),
        "epoch": str(int(ckpt.get("epoch", 0))),
        "samples_seen": str(samples_seen),
        "wall_time_s": f"{float(info.get('wall_seconds', 0.0)):.1f}",
        # the training budget, as the project counts it: wall-clock hours of training
        # (resumed sessions summed; data building and evaluation not included)
        "training_hours": f"{float(info.get('wall_seconds', 0.0)) / 3600.0:.3f}",
        "training_cpu_hours": f"{float(info.get('cpu_seconds', 0.0)) / 3600.0:.3f}",
        "training_machine": _machine_description(tcfg),
        "val_metrics": json.dumps(val_metrics, sort_keys=True),
    }
    _add_init_chain(md, tcfg, info)
    md.update(_grid_rules_and_hash(read_run_info(run).get("data_dir")))
    extra_hashes = {}
    for d in tcfg.get("extra_train_data", []) or []:
        with contextlib.suppress(Exception):
            from transpath.data import manifest_sha256

            extra_hashes[str(d)] = manifest_sha256(d)
    if extra_hashes:
        md["extra_data_manifest_sha256"] = json.dumps(extra_hashes, sort_keys=True)
    sizes = _train_map_sizes([read_run_info(run).get("data_dir"),
                              *(tcfg.get("extra_train_data", []) or [])])
    if sizes:  # what the planners run the network on whole (transpath.planning.pyramid.native_side)
        md["train_map_sizes"] = json.dumps(sizes)
    out_path = Path(out)
    if out_path.parent and not out_path.parent.exists():
        raise FileNotFoundError(f"--out {out_path}: folder {out_path.parent} does not exist")
    save_weights(out_path, model, mcfg, dtype=dtype, extra_metadata=md)
    return out_path
