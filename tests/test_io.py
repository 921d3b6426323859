"""MovingAI .map / .scen reading and writing, atomic writes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import require_shared
from transpath.errors import TranspathError
from transpath.io import (
    ScenEntry,
    atomic_path,
    atomic_write_text,
    read_map,
    read_scen,
    write_map,
    write_scen,
)

SMALL = "type octile\nheight 3\nwidth 4\nmap\n.@G.\nS.TW\n..O.\n"
SMALL_GRID = np.array([[0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 1, 0]], dtype=bool)


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


def test_read_map_chars_and_orientation(tmp_path: Path) -> None:
    g = read_map(_write(tmp_path, "a.map", SMALL))
    assert g.dtype == np.bool_ and g.shape == (3, 4)
    np.testing.assert_array_equal(g, SMALL_GRID)
    assert g.flags.c_contiguous


def test_read_map_crlf_and_trailing_blank_lines(tmp_path: Path) -> None:
    text = SMALL.replace("\n", "\r\n") + "\r\n\r\n"
    np.testing.assert_array_equal(read_map(_write(tmp_path, "crlf.map", text)), SMALL_GRID)
    # no final newline at all
    np.testing.assert_array_equal(read_map(_write(tmp_path, "nonl.map", SMALL.rstrip("\n"))),
                                  SMALL_GRID)


def test_write_read_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    g = rng.random((7, 11)) < 0.3
    p = tmp_path / "rt.map"
    write_map(p, g)
    text = p.read_text()
    assert text.startswith("type octile\nheight 7\nwidth 11\nmap\n")
    assert set(text.splitlines()[4]) <= {".", "@"}
    np.testing.assert_array_equal(read_map(p), g)
    assert [q.name for q in tmp_path.iterdir()] == ["rt.map"]  # no temp file left


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", 1, "missing header"),
        ("type grid\nheight 3\nwidth 4\nmap\n", 1, "unsupported map type"),
        ("kind octile\nheight 3\nwidth 4\nmap\n", 1, "expected header 'type'"),
        ("type octile\nheight x\nwidth 4\nmap\n", 2, "not an integer"),
        ("type octile\nheight 3\nwidth 4.5\nmap\n", 3, "not an integer"),
        ("type octile\nheight 3\nheight 4\nmap\n", 3, "expected header 'width'"),
        ("type octile\nheight 3\nwidth 4\nmapp\n.@G.\n", 4, "expected header 'map'"),
        ("type octile\nheight 3\nwidth 4\nmap\n....\n....\n", 6, "row count mismatch"),
        ("type octile\nheight 2\nwidth 4\nmap\n....\n....\n....\n", 7, "row count mismatch"),
        ("type octile\nheight 2\nwidth 4\nmap\n....\n...\n", 6, "row width mismatch"),
        ("type octile\nheight 0\nwidth 4\nmap\n", 2, "must be positive"),
    ],
)
def test_read_map_errors_name_file_and_line(tmp_path: Path, text: str, line: int,
                                            words: str) -> None:
    p = _write(tmp_path, "bad.map", text)
    with pytest.raises(TranspathError, match=words) as exc:
        read_map(p)
    assert f"{p}:{line}:" in str(exc.value)


def test_read_map_accepts_width_before_height(tmp_path: Path) -> None:
    p = _write(tmp_path, "wh.map", "type octile\nwidth 4\nheight 3\nmap\n.@G.\nS.TW\n..O.\n")
    np.testing.assert_array_equal(read_map(p), SMALL_GRID)


SCEN = (
    "version 1\n"
    "0\tmaps/dao/x.map\t4\t3\t1\t2\t3\t0\t3.41421356\n"
    "3 maps/dao/x.map 4 3 0 0 2 1 2.41\n"
)


def test_read_scen_converts_x_y_to_row_col(tmp_path: Path) -> None:
    entries = read_scen(_write(tmp_path, "x.map.scen", SCEN))
    assert len(entries) == 2
    e = entries[0]
    assert e == ScenEntry(bucket=0, map="maps/dao/x.map", width=4, height=3, start=(2, 1),
                          goal=(0, 3), optimal_length=3.41421356, optimal_decimals=8)
    assert entries[1].start == (0, 0) and entries[1].goal == (1, 2) and entries[1].bucket == 3


def test_read_scen_version_1_0_crlf_and_precision(tmp_path: Path) -> None:
    text = SCEN.replace("version 1\n", "version 1.0\n").replace("3.41421356", "3.41")
    text = text.replace("\n", "\r\n") + "\r\n"
    entries = read_scen(_write(tmp_path, "v10.scen", text))
    assert [e.start for e in entries] == [(2, 1), (0, 0)]
    assert entries[0].optimal_decimals == 2
    # two-decimal file: the true cost 1 + sqrt(2) matches 2.41, 2.42 does not
    e = entries[1]
    assert e.matches(1 + np.sqrt(2))
    assert not e.matches(2.42)
    assert not e.matches(float("inf"))


def test_read_scen_tolerance_is_relative_for_precise_files() -> None:
    e = ScenEntry(0, "m", 10, 10, (0, 0), (1, 1), 100.0, optimal_decimals=8)
    assert e.matches(100.0 + 0.9e-2) and not e.matches(100.0 + 1.1e-2)


def test_read_scen_map_name_with_spaces(tmp_path: Path) -> None:
    text = "version 1\n0\tmy maps/a b.map\t4\t3\t0\t0\t1\t1\t1.41421\n" \
           "0 my maps/a b.map 4 3 0 0 1 1 1.41421\n"
    entries = read_scen(_write(tmp_path, "sp.scen", text))
    assert [e.map for e in entries] == ["my maps/a b.map"] * 2


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", 1, "expected 'version 1'"),
        ("version 2\n", 1, "expected 'version 1'"),
        ("0 m 4 3 0 0 1 1 1.0\n", 1, "expected 'version 1'"),
        ("version 1\n0 m 4 3 0 0 1 1 1.0\n0 m 4 3 0 0 1 1\n", 3, "expected 9 fields"),
        ("version 1\n\n0 m 4 3 0 x 1 1 1.0\n", 3, "start_y is not an integer"),
        ("version 1\n0 m 4 3 0 0 1 1 abc\n", 2, "not a number"),
        ("version 1\n0 m 4 3 0 0 1 1 -1\n", 2, ">= 0"),
        ("version 1\n0 m 4 3 4 0 1 1 1.0\n", 2, "outside the 4 x 3 map"),
        ("version 1\n0 m 4 3 0 0 1 3 1.0\n", 2, "goal"),
    ],
)
def test_read_scen_errors_name_file_and_line(tmp_path: Path, text: str, line: int,
                                             words: str) -> None:
    p = _write(tmp_path, "bad.scen", text)
    with pytest.raises(TranspathError, match=words) as exc:
        read_scen(p)
    assert f"{p}:{line}:" in str(exc.value)


def test_write_scen_round_trip(tmp_path: Path) -> None:
    entries = [ScenEntry(1, "a.map", 5, 4, (3, 0), (0, 4), 5.65685425),
               ScenEntry(2, "a.map", 5, 4, (1, 2), (1, 3), 1.0)]
    p = tmp_path / "a.map.scen"
    write_scen(p, entries)
    back = read_scen(p)
    assert [(e.bucket, e.map, e.start, e.goal) for e in back] == \
        [(e.bucket, e.map, e.start, e.goal) for e in entries]
    assert all(abs(a.optimal_length - b.optimal_length) < 1e-8 for a, b in zip(back, entries, strict=True))
    # x is the column: the first task's start (row 3, col 0) is written "0 3"
    assert p.read_text().splitlines()[1].split("\t")[4:6] == ["0", "3"]


def test_atomic_write_leaves_nothing_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["out.txt"]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        atomic_write_text(tmp_path / "no" / "x.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    new = tmp_path / "new.txt"
    atomic_write_text(new, "x")
    assert os.stat(new).st_mode & 0o777 == 0o666 & ~mask  # like open(), not mkstemp's 0600


def test_real_movingai_files() -> None:
    root = require_shared("movingai")
    g = read_map(root / "maps" / "Berlin_1_256.map")  # CRLF file
    assert g.shape == (256, 256) and 0.2 < g.mean() < 0.35
    entries = read_scen(root / "scen" / "Berlin_1_256.map.scen")
    assert len(entries) > 100
    assert all((e.height, e.width) == g.shape for e in entries)
    assert not any(g[e.start] or g[e.goal] for e in entries)  # tasks are on free cells
    g2 = read_map(root / "maps" / "brc202d.map")  # non-square: height 481, width 530
    e2 = read_scen(root / "scen" / "brc202d.map.scen")
    assert g2.shape == (481, 530)
    assert not any(g2[e.start] or g2[e.goal] for e in e2)
    assert read_scen(root / "scen" / "AR0011SR.map.scen")[0].optimal_decimals == 2


def test_parse_text_errors_name_the_given_source():
    from transpath.io import parse_map, parse_scen

    with pytest.raises(TranspathError) as e:
        parse_scen("version 1\n0\tm\t4\t3\tx\t0\t1\t1\t1.0\n", "upload.scen")
    assert str(e.value).startswith("upload.scen:2: start_x is not an integer")
    with pytest.raises(TranspathError) as e:
        parse_map("type octile\nheight 2\nwidth 2\nmap\n..\n.\n", "upload.map")
    assert str(e.value).startswith("upload.map:6: row width mismatch")
    assert parse_map(b"type octile\nheight 1\nwidth 2\nmap\n.@\n").tolist() == [[False, True]]
