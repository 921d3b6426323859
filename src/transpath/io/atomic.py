"""Atomic file writes: write to a temporary file next to the target, then rename.

A reader never sees a half-written file, and a failed write leaves nothing
behind (the temporary file is removed, an existing target is left untouched).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


def _target_mode(target: Path) -> int:
    """Permission bits for the new file: the old file's, else 0o666 minus the umask."""
    try:
        return target.stat().st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def check_writable_folder(folder: str | os.PathLike[str], label: str, *,
                          missing_ok: bool = False) -> Path:
    """Raise :class:`~transpath.errors.TranspathError` (starting with ``label``, e.g.
    ``"--out report"``) unless a new file can be created in ``folder``; with
    ``missing_ok``, a folder still to be created is checked at its nearest existing
    parent. Returns the folder checked.

    Tried for real (a temporary file is created and removed): permission bits say
    nothing to root, nor about read-only file systems such as ``/proc``.
    """
    from transpath.errors import TranspathError

    d = Path(folder)
    if missing_ok:
        while not d.exists() and d != d.parent:
            d = d.parent
    if d.exists() and not d.is_dir():
        raise TranspathError(f"{label}: {d} is a file, not a folder")
    if not d.is_dir():
        raise TranspathError(f"{label}: folder {d} does not exist")
    try:
        fd, name = tempfile.mkstemp(prefix=".transpath-probe-", dir=d)
    except OSError as e:
        raise TranspathError(f"{label}: cannot write in {d} ({e.strerror})") from None
    os.close(fd)
    os.unlink(name)
    return d


def check_writable_file(path: str | os.PathLike[str], label: str | None = None) -> Path:
    """Raise :class:`~transpath.errors.TranspathError` unless :func:`atomic_path` can
    write ``path``: not a folder, in an existing folder where files can be created.
    ``label`` starts the message (default: the path). Call it before long work."""
    from transpath.errors import TranspathError

    target = Path(path)
    label = str(target) if label is None else label
    if target.is_dir():
        raise TranspathError(f"{label}: is a folder, not a file name")
    check_writable_folder(target.parent if str(target.parent) else Path("."), label)
    return target


@contextlib.contextmanager
def made_folder(folder: str | os.PathLike[str], label: str | None = None) -> Iterator[Path]:
    """Create ``folder`` (and its missing parents) for the ``with`` body; if the body
    raises, remove again the folders this created that are still empty, so a failed
    download leaves no empty destination behind. ``label`` starts the message of a
    folder that cannot be created (default: the path)."""
    from transpath.errors import TranspathError

    d = Path(folder)
    created = []
    p = d
    while not p.exists() and p != p.parent:
        created.append(p)  # innermost first
        p = p.parent
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise TranspathError(f"{label or d}: cannot create the folder ({e.strerror})") from None
    try:
        yield d
    except BaseException:
        for c in created:
            try:
                c.rmdir()  # only if empty
            except OSError:
                break
        raise


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; on success rename it to ``path``.

    The temporary name keeps the target's suffix, so tools that pick a format
    from the extension (e.g. ``matplotlib.savefig``) behave as for ``path``.
    If the ``with`` body raises, the temporary file is deleted and ``path`` is
    not touched.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"{target}: folder {folder} does not exist")
    if target.is_dir():
        raise IsADirectoryError(f"{target}: is a folder, not a file name")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.",
                                        suffix=f".tmp{target.suffix}", dir=folder)
    except OSError as e:  # name the file asked for, not the temporary one
        raise type(e)(e.errno, f"{target}: cannot write in {folder} ({e.strerror})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _target_mode(target))
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, LF line endings as given) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))
