"""Distillation (``TrainConfig.teacher``, ``transpath train --teacher``): the targets are the
teacher's maps blended with the ground truth, the teacher stays out of the checkpoint, and
the exported weights count the teacher's training hours."""

from __future__ import annotations

import pytest
import torch

from test_train import tiny_config
from transpath.errors import TranspathError
from transpath.train import TransPathModule, export_run, fit


def _batch(tiny_data):
    from transpath.train.data import TaskDataModule

    dm = TaskDataModule(tiny_config(), tiny_data)
    return next(iter(dm.train_dataloader()))


def _teacher_file(tmp_path, module: TransPathModule, **meta: str):
    from transpath.nn.weights import save_weights

    path = tmp_path / "teacher.safetensors"
    save_weights(path, module.model, module.model_config, extra_metadata=meta)
    return path


def test_targets_blend_the_teacher_and_the_ground_truth(tiny_data, tmp_path):
    torch.manual_seed(0)
    plain = TransPathModule(tiny_config(seed=0)).eval()
    teacher = _teacher_file(tmp_path, plain)
    x, y = _batch(tiny_data)
    # a student equal to its teacher: with the teacher's map alone the loss is 0, and at
    # weight 1/2 the error halves ((p - (p + y) / 2)^2 = (p - y)^2 / 4 for L2)
    same = TransPathModule(tiny_config(teacher=str(teacher), init_weights=str(teacher))).eval()
    same.model.load_state_dict(plain.model.state_dict())
    half = TransPathModule(tiny_config(teacher=str(teacher), distill_weight=0.5)).eval()
    half.model.load_state_dict(plain.model.state_dict())
    with torch.no_grad():
        base = plain.step_loss(x, y)
        assert float(base) > 0
        assert float(same.step_loss(x, y)) == 0.0
        assert torch.allclose(half.step_loss(x, y), base / 4, rtol=1e-5)
        torch.testing.assert_close(half.targets(x, y), (plain(x) + y) / 2)
        assert plain.targets(x, y) is y
    # the teacher is not part of the student: not a submodule, not in the state dict
    assert set(half.state_dict()) == set(plain.state_dict())
    assert not any(p.requires_grad for p in half._teacher.parameters())


def test_a_teacher_of_another_mode_or_a_missing_file_is_refused(tiny_data, tmp_path):
    cf = TransPathModule(tiny_config(mode="cf"))
    path = _teacher_file(tmp_path, cf)
    with pytest.raises(TranspathError, match=r"a 'cf' network; this run trains 'ppm'"):
        TransPathModule(tiny_config(teacher=str(path)))
    with pytest.raises(FileNotFoundError, match="--teacher"):
        TransPathModule(tiny_config(teacher=str(tmp_path / "nope.safetensors")))
    for bad in (0, 1.5, True):
        with pytest.raises(TranspathError, match="distill_weight"):
            tiny_config(distill_weight=bad)
    with pytest.raises(TranspathError, match="positive_weight"):
        tiny_config(teacher=str(path), positive_weight=2.0)


def test_a_distilled_run_exports_and_counts_its_teachers_hours(tiny_data, tmp_path):
    from transpath.nn.weights import load_weights

    # the teacher: a bigger network than the student (any architecture may teach)
    big = TransPathModule(tiny_config(model_overrides=dict(
        widths=[8, 16, 16, 32], n_heads=2, n_transformer_blocks=1)))
    teacher = _teacher_file(tmp_path, big, training_hours="2.000", training_cpu_hours="3.000")
    run = tmp_path / "student"
    res = fit(tiny_config(epochs=1, teacher=str(teacher), distill_weight=0.7), run,
              data_dir=tiny_data)
    assert res.global_step == 6
    ck = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)
    assert not any(k.startswith("_teacher") for k in ck["state_dict"])
    model, meta = load_weights(export_run(run, tmp_path / "s.safetensors"))
    assert list(model.config.widths) == [8, 8, 16, 16]
    own = float(meta["wall_time_s"]) / 3600.0
    assert meta["teacher"] == str(teacher) and meta["teacher_training_hours"] == "2.000"
    assert float(meta["training_hours"]) == pytest.approx(2.0 + own, abs=1e-3)
    assert float(meta["training_cpu_hours"]) >= 3.0
