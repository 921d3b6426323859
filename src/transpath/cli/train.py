"""``transpath train`` and ``transpath export``: train a network, export its weights.

Heavy imports (torch, Lightning) happen inside the commands so that ``transpath
--help`` stays fast.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer

from transpath.errors import TranspathError

#: TrainConfig fields set by the hand-written options of :func:`train`, or internal; every
#: other field is an option of :func:`train` of the same name (a test asserts this).
OTHER_FIELDS = ("init_weights", "model_overrides", "extra_train_data", "head_weights",
                "devices", "hard_min_hardness", "checkpoint_every_steps")
#: the options of :func:`train` that are not TrainConfig fields
HAND_WRITTEN = ("data", "out", "resume", "head_weights", "extra_data", "devices", "init",
                "model_set")


def train(
    data: Path | None = typer.Option(
        None, "--data", help="Dataset folder built by `transpath data build` (not needed "
        "with --resume: the run remembers it)."),
    out: Path = typer.Option(..., "--out", help="Run folder: checkpoints, logs, snapshots."),
    resume: bool = typer.Option(False, "--resume", help="Continue the run in --out from its "
                                "last checkpoint (also after a crash or kill -9)."),
    head_weights: str | None = typer.Option(
        None, "--head-weights", help="field mode: loss weights of the ppm, cf and h heads "
        "(ppm unused), comma-separated (default: 1,1,1)."),
    extra_data: list[Path] | None = typer.Option(
        None, "--extra-data", help="Another dataset folder whose training split is added "
        "(repeatable; e.g. one built with --source diverse)."),
    devices: str | None = typer.Option(None, "--devices", help="Number of devices or 'auto' "
                                       "(default: auto = all GPUs, 1 CPU process)."),
    teacher: str | None = typer.Option(
        None, "--teacher", help="Distil: this .safetensors network of the same mode (any "
        "architecture, e.g. the shipped one) gives the training targets, blended with the "
        "ground truth by --distill-weight."),
    distill_weight: float | None = typer.Option(
        None, "--distill-weight", help="With --teacher: the teacher's share of the target, "
        "in (0, 1] (default: 1 = the teacher's map alone)."),
    init: Path | None = typer.Option(None, "--init", help="Start from these weights "
                                     "(.safetensors of the same architecture, any mode, e.g. "
                                     "h from cf; 'official': the official TransPath weights, "
                                     "preset paper)."),
    model_set: list[str] | None = typer.Option(None, "--model-set", help="Override one "
                                               "field of the preset's ModelConfig, KEY=VALUE "
                                               "(VALUE as JSON), repeatable; e.g. "
                                               "n_transformer_blocks=0 for the compact CNN "
                                               "ablation."),
    # one option per TrainConfig field (None: the config's default)
    mode: str | None = typer.Option(
        None, '--mode', help="What to learn: ppm | cf | h | field (cf + h heads in one network, goal-only input) | cost (Neural A*'s cost map; needs --objective diff-astar) (default: ppm)."),
    objective: str | None = typer.Option(
        None, '--objective', help='direct (fit the ground truth) | diff-astar (Neural A*: through differentiable A*, L1 between its expanded cells and an optimal path; modes cost and cf) (default: direct).'),
    search_tmax: float | None = typer.Option(
        None, '--search-tmax', help="diff-astar: search iterations at most, as a fraction of H * W (default: 0.25, Neural A*'s Tmax)."),
    search_tau: float | None = typer.Option(
        None, '--search-tau', help="diff-astar: softmax temperature of the node selection (default: sqrt(width), Neural A*'s)."),
    search_checkpoint: int | None = typer.Option(
        None, '--search-checkpoint', help="diff-astar: keep the search's state for backward every K iterations only and recompute the rest (memory bounded on large maps, ~1.6x the time; default: keep all)."),
    preset: str | None = typer.Option(
        None, '--preset', help='Network: compact | paper | cnn (default: compact).'),
    max_minutes: float | None = typer.Option(
        None, '--max-minutes', help='Stop cleanly (with a checkpoint) after this many minutes of this session; continue later with --resume.'),
    epochs: int | None = typer.Option(
        None, '--epochs', help='Epochs (default: 10).'),
    plan_minutes: float | None = typer.Option(
        None, '--plan-minutes', help='Measure the training speed first and choose --epochs (and if needed --samples-per-epoch) so the whole one-cycle schedule takes about this long.'),
    samples_per_epoch: int | None = typer.Option(
        None, '--samples-per-epoch', help='Training tasks per epoch (default: the whole training split).'),
    batch_size: int | None = typer.Option(
        None, '--batch-size', help='Batch size per device (default: 64).'),
    max_lr: float | None = typer.Option(
        None, '--lr', help="Peak learning rate of the one-cycle schedule (default: 4e-4, the paper's)."),
    weight_decay: float | None = typer.Option(
        None, '--weight-decay', help='Adam weight decay (default: 0).'),
    pct_start: float | None = typer.Option(
        None, '--pct-start', help='Share of the one-cycle schedule spent warming up (default: 0.3).'),
    positive_weight: float | None = typer.Option(
        None, '--positive-weight', help='Loss weight of cells whose target is > 0 (for the sparse PPM) (default: 1 = plain loss).'),
    mask_blocked: bool | None = typer.Option(
        None, '--mask-blocked/--no-mask-blocked', help='Average the loss over free cells only (default: no).'),
    train_min_hardness: float | None = typer.Option(
        None, '--train-min-hardness', help='Train only on tasks at least this hard, e.g. 1.05 (default: all; validation always uses all).'),
    ppm_floor: float | None = typer.Option(
        None, '--ppm-floor', help="Rescale the PPM target's values v >= 0.95 to (v - F) / (1 - F), e.g. 0.95: a sharper ridge, same ranking (default: as stored)."),
    grad_clip: float | None = typer.Option(
        None, '--grad-clip', help='Clip the gradient norm to this (default: no clipping).'),
    seed: int | None = typer.Option(
        None, '--seed', help='Seed of init, data order, dropout (default: 0).'),
    val_samples: int | None = typer.Option(
        None, '--val-samples', help='Validation tasks used each epoch (default: 2048).'),
    threads: int | None = typer.Option(
        None, '--threads', help="Torch threads (default: torch's choice)."),
    workers: int | None = typer.Option(
        None, '--workers', help='DataLoader worker processes (default: auto).'),
    precision: str | None = typer.Option(
        None, '--precision', help='auto | 32-true | bf16-mixed | 16-mixed (default: auto = bf16 where the hardware has it).'),
    compile: bool | None = typer.Option(
        None, '--compile/--no-compile', help='torch.compile the network for training (about 10% faster on this CPU; needs a C++ compiler) (default: no).'),
    channels_last: bool | None = typer.Option(
        None, '--channels-last/--no-channels-last', help='Memory layout of the network (default: channels_last on CPU and with mixed precision).'),
    accelerator: str | None = typer.Option(
        None, '--accelerator', help='auto | cpu | cuda (default: auto).'),
    num_nodes: int | None = typer.Option(
        None, '--num-nodes', help="Machines of a multi-node run, each running --devices processes started by torchrun or SLURM's srun (docs/at_scale.md) (default: 1)."),
    checkpoint_minutes: float | None = typer.Option(
        None, '--checkpoint-minutes', help='Checkpoint every this many minutes (default: 5).'),
    progress: bool | None = typer.Option(
        None, '--progress/--no-progress', help='Progress bar (default: when stderr is a terminal; else a line every 30 s).'),
) -> None:
    """Train a TransPath network on a built dataset (resumable; CPU or GPU)."""
    options = {k: v for k, v in locals().items() if k not in HAND_WRITTEN}
    from transpath.io.atomic import check_writable_folder

    check_writable_folder(out, f"--out {out}", missing_ok=True)  # before torch is loaded
    from transpath.train import read_run_info

    given: dict[str, Any] = dict(options)
    if init is not None:
        given["init_weights"] = str(init)
    if model_set:
        given["model_overrides"] = _parse_model_set(model_set)
    if extra_data:
        for d in extra_data:
            if not d.is_dir():
                raise TranspathError(f"--extra-data {d}: no such dataset folder")
        given["extra_train_data"] = [str(d) for d in extra_data]
    if head_weights is not None:
        try:
            given["head_weights"] = [float(v) for v in head_weights.split(",")]
        except ValueError:
            raise TranspathError(f"--head-weights {head_weights!r}: expected three numbers "
                                 "separated by commas, e.g. 1,2,1") from None
    if devices is not None:
        given["devices"] = int(devices) if devices.isdigit() else devices
    given = {k: v for k, v in given.items() if v is not None}
    if teacher is not None and not Path(teacher).is_file():
        raise FileNotFoundError(f"--teacher {teacher}: no such file")
    if init is not None and str(init) != "official" and not init.is_file():
        raise FileNotFoundError(f"--init {init}: no such file")

    from transpath.train import TrainConfig, fit

    if resume:
        info = read_run_info(out)
        if "train_config" not in info:
            raise TranspathError(f"--resume: {out} holds no run to resume "
                                 f"({out / 'train_config.json'} is missing)")
        base = dict(info["train_config"])
        base.update(given)
        config = TrainConfig.from_dict(base)
        data_dir = data if data is not None else info.get("data_dir")
        if data_dir is None:
            raise TranspathError("--resume: the run does not record its dataset; pass --data")
    else:
        if data is None:
            raise TranspathError("--data is required (a folder built by `transpath data build`)")
        config = TrainConfig.from_dict(given)
        data_dir = data
    res = fit(config, out, data_dir=data_dir, resume=resume)
    typer.echo(json.dumps({
        "run_dir": str(res.run_dir), "checkpoint": str(res.checkpoint),
        "global_step": res.global_step, "samples_seen": res.samples_seen,
        "wall_minutes": round(res.wall_seconds / 60.0, 2),
        "stopped_on_time": res.stopped_on_time, "stop_reason": res.stop_reason,
        "val_metrics": res.val_metrics,
    }, indent=1, sort_keys=True))


def _parse_model_set(items: list[str]) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` (VALUE parsed as JSON, else kept as a string) -> dict."""
    import dataclasses

    from transpath.nn.model import ModelConfig

    fields = {f.name for f in dataclasses.fields(ModelConfig)} - {"name", "mode"}
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or key not in fields:
            raise TranspathError(f"--model-set {item!r}: expected KEY=VALUE with KEY one of "
                                 f"{', '.join(sorted(fields))}")
        try:
            out[key] = json.loads(raw)
        except json.JSONDecodeError:
            out[key] = raw
    return out


def export(
    source: Path = typer.Argument(..., metavar="RUN_DIR_OR_WEIGHTS",
                                  help="A run folder written by `transpath train` (or, for "
                                       "--format onnx, a .safetensors weights file)."),
    out: Path = typer.Option(..., "--out", help="File to write (.safetensors or .onnx)."),
    fmt: str = typer.Option("safetensors", "--format",
                            help="safetensors (weights + config + metrics) or onnx (the "
                                 "network graph, dynamic batch/height/width)."),
    dtype: str = typer.Option("fp32", "--dtype", help="fp32 | fp16 (half the size; "
                                                      "safetensors only)."),
    checkpoint: Path | None = typer.Option(None, "--checkpoint", help="A checkpoint other "
                                           "than RUN_DIR/checkpoints/last.ckpt."),
) -> None:
    """Export a run's weights to .safetensors, or a network to ONNX."""
    from transpath.io.atomic import check_writable_file

    if fmt not in ("safetensors", "onnx"):
        raise TranspathError(f"--format: expected safetensors or onnx, got {fmt!r}")
    check_writable_file(out, f"--out {out}")
    if fmt == "safetensors":
        from transpath.train import export_run

        path = export_run(source, out, dtype=dtype, checkpoint=checkpoint)
    else:
        import tempfile

        from transpath.nn.onnx import export_onnx
        from transpath.nn.weights import load_weights

        if dtype != "fp32":
            raise TranspathError("--dtype: ONNX models are exported in fp32")
        if source.is_dir():
            from transpath.train import export_run

            with tempfile.TemporaryDirectory() as tmp:
                weights = export_run(source, Path(tmp) / "w.safetensors", checkpoint=checkpoint)
                model, _ = load_weights(weights)
        elif source.is_file():
            model, _ = load_weights(source)
        else:
            raise TranspathError(f"{source}: no such run folder or weights file")
        path = export_onnx(model, out)
    typer.echo(str(path))
