"""MP dataset: verified download (against a real local HTTP server), copy and loading."""

from __future__ import annotations

import http.server
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest

from conftest import require_shared
from transpath.data.mp import (
    MP_CLASSES,
    MP_SHA256,
    MP_SPLIT_SIZES,
    default_mp_dir,
    fetch_mp,
    load_mp,
    mp_filename,
    mp_source_checksums,
)
from transpath.errors import TranspathError

FIRST = next(iter(MP_SHA256))  # the first file fetch_mp transfers


class _Server:
    """A real HTTP server on 127.0.0.1 (port 0) serving ``root`` in a thread."""

    def __init__(self, root: Path, truncate: str | None = None) -> None:
        self.requests: list[str] = []
        server = self

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_message(self, *args: object) -> None:  # keep test output clean
                pass

            def translate_path(self, path: str) -> str:  # serve "/mpd/<file>" from root
                return str(root / path.rsplit("/", 1)[-1])

            def do_GET(self) -> None:  # noqa: N802 - http.server API
                server.requests.append(self.path)
                name = self.path.rsplit("/", 1)[-1]
                if truncate is not None and name == truncate:
                    data = (root / name).read_bytes()
                    self.send_response(200)
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data[: len(data) // 3])  # then hang up
                    self.wfile.flush()
                    self.close_connection = True
                    return
                super().do_GET()

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/mpd/"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> _Server:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(5)


@pytest.fixture(autouse=True)
def _no_proxy(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("http_proxy", "HTTP_PROXY", "https_proxy", "HTTPS_PROXY", "all_proxy",
                "ALL_PROXY", "TRANSPATH_MP_URL", "TRANSPATH_DATA"):
        monkeypatch.delenv(var, raising=False)


@pytest.fixture(scope="module")
def shared_mp() -> Path:
    return require_shared("mp")


def _leftovers(d: Path) -> list[str]:
    """Hidden (temporary) files left in ``d``; none when the failed fetch removed ``d``."""
    return sorted(p.name for p in d.iterdir() if p.name.startswith(".")) if d.exists() else []


def _sha_of_files(d: Path) -> dict[str, str]:
    return mp_source_checksums(d)


def test_fetch_from_local_server_then_skip(shared_mp: Path, tmp_path: Path) -> None:
    dest = tmp_path / "mp"
    with _Server(shared_mp) as srv:
        out = fetch_mp(dest, base_url=srv.url, progress=False)
        assert out == dest
        assert sorted(p.name for p in dest.iterdir()) == sorted(MP_SHA256)
        assert _sha_of_files(dest) == MP_SHA256
        assert len(srv.requests) == len(MP_SHA256)
        # a rerun finds every file verified and transfers nothing
        fetch_mp(dest, base_url=srv.url, progress=False)
        assert len(srv.requests) == len(MP_SHA256)
        # a damaged local file is fetched again
        victim = dest / mp_filename("mazes")
        victim.write_bytes(b"junk")
        fetch_mp(dest, base_url=srv.url + "{file}", progress=False)
        assert srv.requests[-1].endswith(victim.name)
        assert len(srv.requests) == len(MP_SHA256) + 1
    assert _sha_of_files(dest) == MP_SHA256
    maps = load_mp(dest, "val")
    assert tuple(maps) == MP_CLASSES


def test_env_base_url_and_default_dest(shared_mp: Path, tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    with _Server(shared_mp) as srv:
        monkeypatch.setenv("TRANSPATH_MP_URL", srv.url)
        monkeypatch.setenv("TRANSPATH_DATA", str(tmp_path / "data"))
        assert default_mp_dir() == tmp_path / "data"
        out = fetch_mp(progress=False)
        assert out == tmp_path / "data"
        assert len(srv.requests) == len(MP_SHA256)
    assert _sha_of_files(out) == MP_SHA256


def test_checksum_mismatch_leaves_nothing(shared_mp: Path, tmp_path: Path) -> None:
    bad = tmp_path / "served"
    bad.mkdir()
    data = bytearray((shared_mp / FIRST).read_bytes())
    data[len(data) // 2] ^= 0x01  # flip one bit
    (bad / FIRST).write_bytes(bytes(data))
    dest = tmp_path / "mp"
    with _Server(bad) as srv, pytest.raises(TranspathError) as exc:
        fetch_mp(dest, base_url=srv.url, progress=False)
    msg = str(exc.value)
    assert FIRST in msg and "checksum" in msg
    assert MP_SHA256[FIRST] in msg
    import hashlib

    assert hashlib.sha256(bytes(data)).hexdigest() in msg
    assert not dest.exists()  # the fetch created it and got nothing: removed again


def test_interrupted_transfer_then_resume(shared_mp: Path, tmp_path: Path) -> None:
    dest = tmp_path / "mp"
    victim = mp_filename("forest")
    with _Server(shared_mp, truncate=victim) as srv, pytest.raises(TranspathError) as exc:
        fetch_mp(dest, base_url=srv.url, progress=False)
    msg = str(exc.value)
    assert victim in msg and "interrupted" in msg
    assert not (dest / victim).exists()
    assert _leftovers(dest) == []
    # files before the broken one were completed and verified; a rerun finishes the rest
    with _Server(shared_mp) as srv:
        fetch_mp(dest, base_url=srv.url, progress=False)
        done_before = list(MP_SHA256).index(victim)
        assert len(srv.requests) == len(MP_SHA256) - done_before
    assert _sha_of_files(dest) == MP_SHA256
    assert _leftovers(dest) == []


def test_unreachable_server_is_a_clear_error(tmp_path: Path) -> None:
    with _Server(tmp_path) as srv:  # empty folder: HTTP 404
        with pytest.raises(TranspathError, match=r"HTTP 404"):
            fetch_mp(tmp_path / "mp", base_url=srv.url, progress=False)
        url = srv.url
    with pytest.raises(TranspathError, match="download failed"):  # server gone
        fetch_mp(tmp_path / "mp", base_url=url, progress=False)
    assert not (tmp_path / "mp").exists()


def test_fetch_from_dir(shared_mp: Path, tmp_path: Path) -> None:
    dest = fetch_mp(tmp_path / "mp", from_dir=shared_mp, progress=False)
    assert _sha_of_files(dest) == MP_SHA256
    # a corrupted local source is refused and not copied
    src = tmp_path / "src"
    shutil.copytree(shared_mp, src)
    (src / FIRST).chmod(0o644)
    with open(src / FIRST, "r+b") as f:
        f.seek(100)
        b = f.read(1)
        f.seek(100)
        f.write(bytes([b[0] ^ 0xFF]))
    dest2 = tmp_path / "mp2"
    with pytest.raises(TranspathError, match="checksum mismatch"):
        fetch_mp(dest2, from_dir=src, progress=False)
    assert not dest2.exists()
    with pytest.raises(TranspathError, match="not a folder"):
        fetch_mp(dest2, from_dir=tmp_path / "nope", progress=False)


def test_load_mp_real(shared_mp: Path) -> None:
    maps = load_mp(shared_mp, "test")
    assert tuple(maps) == MP_CLASSES
    raw = np.load(shared_mp / mp_filename("mazes"))["arr_8"]
    for cls, arr in maps.items():
        assert arr.shape == (MP_SPLIT_SIZES["test"], 32, 32) and arr.dtype == np.bool_
        assert 0.02 < arr.mean() < 0.5, cls  # blocked share: True = blocked
    np.testing.assert_array_equal(maps["mazes"], raw == 0)
    sub = load_mp(shared_mp, "train", classes=["forest"])
    assert list(sub) == ["forest"] and sub["forest"].shape == (800, 32, 32)


def test_load_mp_errors(shared_mp: Path, tmp_path: Path) -> None:
    with pytest.raises(TranspathError, match="fetch-mp"):
        load_mp(tmp_path / "missing", "train")
    with pytest.raises(TranspathError, match=r"fetch-mp"):
        load_mp(tmp_path, "train")  # folder exists, files do not
    with pytest.raises(TranspathError, match="split"):
        load_mp(shared_mp, "training")
    with pytest.raises(TranspathError, match="unknown MP class"):
        load_mp(shared_mp, "train", classes=["caves"])
    bad = tmp_path / "bad"
    bad.mkdir()
    np.savez(bad / mp_filename("forest"), np.ones((800, 16, 16), np.float32))
    with pytest.raises(TranspathError, match=r"shape \(800, 16, 16\)"):
        load_mp(bad, "train", classes=["forest"])
    (bad / mp_filename("mazes")).write_bytes(b"not a zip")
    with pytest.raises(TranspathError, match="cannot read"):
        load_mp(bad, "train", classes=["mazes"])
    with pytest.raises(TranspathError, match="MP file missing"):
        mp_source_checksums(bad)


def test_download_refuses_other_url_schemes(tmp_path: Path) -> None:
    from transpath.io.download import download_verified

    for url in ("file:///etc/hostname", "/etc/hostname", "gopher://x/y"):
        with pytest.raises(TranspathError, match="expected an http"):
            download_verified(url, tmp_path / "f.bin", "0" * 64, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_one_user_cache_for_every_cached_file(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """The MP and MovingAI maps, the official weights and the compiled kernels share one cache
    rule (`io.cache.user_cache_dir`); the per-kind variables still come first."""
    from transpath.data.movingai import default_movingai_dir
    from transpath.nn.official import cache_dir as weights_dir
    from transpath.search._jit import cache_dir as kernels_dir

    monkeypatch.delenv("TRANSPATH_MOVINGAI_DIR", raising=False)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path / "c"))
    got = [default_mp_dir(), default_movingai_dir(), weights_dir()]
    assert got == [tmp_path / "c" / k for k in ("mp", "movingai", "weights")]
    monkeypatch.delenv("TRANSPATH_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert default_mp_dir() == tmp_path / "x" / "transpath" / "mp"
    assert weights_dir() == tmp_path / "x" / "transpath" / "weights"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "h"))
    assert default_movingai_dir() == tmp_path / "h" / ".cache" / "transpath" / "movingai"
    monkeypatch.setenv("TRANSPATH_DATA", str(tmp_path / "d"))
    assert default_mp_dir() == tmp_path / "d"
    from numba.core import config

    if not config.CACHE_DIR:
        assert kernels_dir() == tmp_path / "h" / ".cache" / "transpath" / "numba"
