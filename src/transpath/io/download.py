"""Verified, atomic file transfer: download (with :mod:`pooch`) or copy a file and check
its sha256.

The bytes go into a temporary file next to the destination; only once the size and the
sha256 match is it moved onto the final name. An interrupted transfer or a checksum
mismatch therefore never leaves a file that looks complete: the temporary file is removed
and a :class:`~transpath.errors.TranspathError` names the file (and both hashes).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from transpath.errors import TranspathError
from transpath.io.atomic import check_writable_folder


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


def fetch_folders(dest: str | os.PathLike[str] | None, default: Path,
                  from_dir: str | os.PathLike[str] | None, from_flag: str = "--from"
                  ) -> tuple[Path, Path | None]:
    """A fetch command's destination and source folders, checked before any transfer:
    ``dest`` (``default`` when None) is a folder or does not exist yet, and is writable;
    ``from_dir``, when given, is a folder. Returns (destination, source or None); raises
    :class:`TranspathError` naming the option (``--dest``, ``from_flag``)."""
    out = Path(dest).expanduser() if dest is not None else default
    src = Path(from_dir).expanduser() if from_dir is not None else None
    if src is not None and not src.is_dir():
        raise TranspathError(f"{from_flag} {src}: not a folder")
    if out.exists() and not out.is_dir():
        raise TranspathError(f"--dest {out}: exists and is not a folder")
    check_writable_folder(out, f"--dest {out}", missing_ok=True)
    return out, src


def download_verified(url: str, dest: str | Path, sha256: str, *, progress: bool = True,
                      timeout: float = 60.0) -> Path:
    """Download ``url`` to ``dest`` and verify its sha256; returns ``dest``.

    The transfer is :func:`pooch.retrieve` (streamed into a temporary file in ``dest``'s
    folder, checked against ``sha256``, then moved onto ``dest``). Raises
    :class:`TranspathError` (naming the file and URL) on a network error, a body shorter than
    its ``Content-Length``, or a checksum mismatch; no file is left under ``dest``'s name,
    nor a temporary one, in those cases.
    """
    import logging

    import pooch
    import requests

    dest = Path(dest)
    scheme = url.split("://", 1)[0].lower() if "://" in url else ""
    if scheme not in ("http", "https", "ftp"):
        raise TranspathError(f"{dest.name}: cannot download {url!r}: expected an http(s) or "
                             f"ftp URL (for files already on disk, use the fetch command's local folder option)")
    dest.parent.mkdir(parents=True, exist_ok=True)
    pooch.get_logger().setLevel(logging.WARNING)  # no "Downloading ..." lines of its own
    downloader = pooch.HTTPDownloader(progressbar=progress, timeout=timeout)
    before = set(dest.parent.iterdir())
    try:
        pooch.retrieve(url, known_hash=f"sha256:{sha256.lower()}", fname=dest.name,
                       path=dest.parent, downloader=downloader)
    except ValueError as e:  # pooch: the downloaded file's hash is not the known one
        if "hash" not in str(e).lower():
            raise TranspathError(f"{dest.name}: download failed for {url}: {e}") from None
        got = re.search(r"got ([0-9a-f]{64})", str(e))
        raise TranspathError(
            f"{dest.name}: checksum mismatch for {url}: expected sha256 {sha256.lower()}, "
            f"got {got.group(1) if got else 'another'}; the file was not saved") from None
    except requests.HTTPError as e:
        r = e.response
        raise TranspathError(f"{dest.name}: download failed: HTTP {r.status_code} {r.reason} "
                             f"for {url}") from None
    except (requests.exceptions.ChunkedEncodingError,
            requests.exceptions.ContentDecodingError) as e:
        raise TranspathError(f"{dest.name}: download from {url} was interrupted ({e}); nothing "
                             f"was saved, run the command again") from None
    except (requests.RequestException, OSError) as e:
        raise TranspathError(f"{dest.name}: download failed for {url}: {e}; nothing was "
                             f"saved") from None
    finally:
        for left in set(dest.parent.iterdir()) - before - {dest}:
            if left.name.startswith("tmp"):  # pooch's temporary file, if it survived
                with contextlib.suppress(OSError):
                    left.unlink()
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(dest, 0o666 & ~umask)  # pooch's temporary file was 0600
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
