"""Verified, atomic file transfer: download (or copy) a file and check its sha256.

The bytes are streamed into a hidden temporary file next to the destination;
only once the size and the sha256 match is it renamed (``os.replace``) onto the
final name. An interrupted transfer or a checksum mismatch therefore never
leaves a file that looks complete: the temporary file is removed and a
:class:`~transpath.errors.TranspathError` names the file (and both hashes).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

from transpath.errors import TranspathError

_CHUNK = 1 << 16


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def has_sha256(path: str | Path, sha256: str) -> bool:
    """Whether ``path`` is an existing regular file whose sha256 is ``sha256``."""
    p = Path(path)
    return p.is_file() and sha256_file(p) == sha256.lower()


@contextlib.contextmanager
def _temp_next_to(dest: Path) -> Iterator[tuple[BinaryIO, Path]]:
    """A temporary file in ``dest``'s folder; removed unless the caller renamed it."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".part", dir=dest.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as f:
            yield f, tmp
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _finish(tmp: Path, dest: Path, digest: str, sha256: str, origin: str) -> None:
    """Check ``digest`` against ``sha256`` and move ``tmp`` onto ``dest``."""
    if digest != sha256.lower():
        raise TranspathError(
            f"{dest.name}: checksum mismatch for {origin}: expected sha256 {sha256.lower()}, "
            f"got {digest}; the file was not saved"
        )
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual file mode
    os.replace(tmp, dest)


def download_verified(url: str, dest: str | Path, sha256: str, *, progress: bool = True,
                      timeout: float = 60.0) -> Path:
    """Download ``url`` to ``dest`` and verify its sha256; returns ``dest``.

    The body is streamed into a temporary file in ``dest``'s folder, then renamed.
    Raises :class:`TranspathError` (naming the file and URL) on a network error, a
    body shorter than its ``Content-Length``, or a checksum mismatch; no file is
    left under ``dest``'s name in those cases.
    """
    dest = Path(dest)
    with _temp_next_to(dest) as (out, tmp):
        h = hashlib.sha256()
        received = 0
        expected: int | None = None
        try:
            with urllib.request.urlopen(url, timeout=timeout) as resp:
                length = resp.headers.get("Content-Length")
                expected = int(length) if length and length.isdigit() else None
                bar = _progress_bar(dest.name, expected, progress)
                try:
                    while True:
                        block = resp.read(_CHUNK)
                        if not block:
                            break
                        out.write(block)
                        h.update(block)
                        received += len(block)
                        bar.update(len(block))
                finally:
                    bar.close()
        except urllib.error.HTTPError as e:
            raise TranspathError(f"{dest.name}: download failed: HTTP {e.code} {e.reason} "
                                 f"for {url}") from None
        except (urllib.error.URLError, OSError) as e:
            reason = getattr(e, "reason", e)
            raise TranspathError(f"{dest.name}: download failed for {url}: {reason} "
                                 f"(received {received} bytes); nothing was saved") from None
        if expected is not None and received != expected:
            raise TranspathError(
                f"{dest.name}: download from {url} was interrupted: received {received} of "
                f"{expected} bytes; nothing was saved, run the command again"
            )
        out.flush()
        os.fsync(out.fileno())
        out.close()
        _finish(tmp, dest, h.hexdigest(), sha256, url)
    return dest


def copy_verified(src: str | Path, dest: str | Path, sha256: str) -> Path:
    """Copy the local file ``src`` to ``dest`` (atomically) and verify its sha256.

    Raises :class:`TranspathError` if ``src`` is missing or its checksum is wrong;
    ``dest`` is not created in that case. Returns ``dest``.
    """
    src, dest = Path(src), Path(dest)
    if not src.is_file():
        raise TranspathError(f"{src}: file not found")
    with _temp_next_to(dest) as (out, tmp):
        h = hashlib.sha256()
        with open(src, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                out.write(block)
                h.update(block)
        out.flush()
        os.fsync(out.fileno())
        out.close()
        _finish(tmp, dest, h.hexdigest(), sha256, str(src))
    return dest


class _NoBar:
    """Stand-in for a tqdm bar when progress is off."""

    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(name: str, total: int | None, enabled: bool) -> Any:
    if not enabled:
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=name, unit="B", unit_scale=True, unit_divisor=1024,
                leave=False)
