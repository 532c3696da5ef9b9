"""Atomic file output: write to a temporary file beside the target, then rename."""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import ExportError


def _target(path) -> tuple[Path, Path]:
    """``path`` and its folder, or ExportError when no file could be written there."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not str(path).strip():
        raise ExportError("output file: the path is empty; give a file name")
    if not folder.is_dir():
        raise ExportError(f"{path}: folder {folder} does not exist")
    if path.is_dir():
        raise ExportError(f"{path}: is a folder; give a file name")
    return path, folder


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path in the target's folder; on success rename it onto ``path``.

    On any exception the temporary file is removed, so no partial output is left.
    """
    path, folder = _target(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix, dir=folder)
    except OSError as exc:
        raise ExportError(f"{path}: cannot write ({exc.strerror})") from None
    os.close(fd)
    done = False
    try:
        yield Path(tmp)
        try:
            os.chmod(tmp, 0o666 & ~current_umask())       # mkstemp makes 0600: follow the umask
            os.replace(tmp, path)
        except OSError as exc:
            raise ExportError(f"{path}: cannot write ({exc.strerror})") from None
        done = True
    finally:
        if not done:                 # any failure, Ctrl-C included: no partial file is left
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def check_writable(path) -> None:
    """ExportError now (before any work) if ``path`` could not be written atomically later."""
    path, folder = _target(path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ExportError(f"{path}: cannot write in {folder} (permission denied)")


def current_umask() -> int:
    """The process umask (os.umask can only be read by setting it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")


def write_bytes(path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
