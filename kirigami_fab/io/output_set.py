"""Output folders written all-or-nothing: stage the whole set, then swap folders.

:class:`OutputSet` is opened *before* the work (so an unwritable, locked or input-overwriting
``--out`` is refused before a long solve) and

1. refuses an empty path, a path that is a file, a folder holding the inputs (or the working
   folder), and a non-empty folder that kirigami-fab did not write;
2. takes an exclusive lock (``.NAME.lock`` beside the folder, ``flock``: released by the kernel
   even when the process is killed), so a second writer is refused in one line;
3. removes staging folders that killed runs left behind (``.NAME.staging-*``);
4. hands out a staging folder ``.NAME.staging-XXXX`` beside the output, whose files follow the
   umask like any other tool's.

:meth:`OutputSet.commit` copies the files the user added to the old folder (anything not part of
the old set) into the stage, then swaps the two folders in one ``renameat2(RENAME_EXCHANGE)``
(Linux); elsewhere the old folder is renamed aside first and put back by the next run if a
kill fell between the two renames. A reader therefore sees the complete old set or the
complete new one, never a mix.
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import glob
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from ..errors import ExportError
from .atomic import current_umask

STAGING = "staging"
LEGACY_STAGING = "export"        # the staging folders of earlier versions' export
ASIDE = "old"


def apply_umask(path, mode: int) -> None:
    """Set the mode of ``path`` to ``mode`` less the umask (mkstemp/mkdtemp create 0600/0700)."""
    os.chmod(path, mode & ~current_umask())


@dataclass(frozen=True)
class SetKind:
    """What an output folder of one command holds.

    ``marker``: the file whose presence shows kirigami-fab wrote the folder; ``files(folder)``:
    the names of the set found in ``folder`` (the rest are the user's and are kept).
    """

    marker: str
    files: Callable[[Path], set]


class OutputSet:
    """One output folder written as a whole; see the module docstring.

    ``inputs``: files the command reads (refused as part of the output folder).
    Use as a context manager: ``with OutputSet(out, kind) as staged: write into staged.path;
    staged.commit()``; leaving the block without commit discards the stage.
    """

    def __init__(self, out, kind: SetKind, *, inputs: Iterable = ()):
        text = os.fspath(out)
        if not text.strip():
            raise ExportError("output folder: the path is empty; give a folder name")
        self.out = Path(os.path.realpath(text)) if Path(text).is_symlink() else Path(text)   # swap the target
        self.kind = kind
        self.inputs = tuple(Path(os.fspath(p)) for p in inputs if p)
        self.path: Path | None = None
        self._lock_fd: int | None = None
        self._lock_path: Path | None = None
        self.committed = False

    # ---- opening -----------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self.path is not None

    @property
    def parent(self) -> Path:
        return self.out.parent if str(self.out.parent) else Path(".")

    def _prefix(self, what: str) -> str:
        return f".{self.out.name}.{what}-"

    def _leftovers(self, what: str) -> list:
        return sorted(self.parent.glob(glob.escape(self._prefix(what)) + "*"))

    def check(self) -> None:
        """Refuse an output folder that cannot or must not be replaced (ExportError, one line)."""
        out, parent = self.out, self.parent
        if not parent.is_dir():
            raise ExportError(f"{out}: parent folder {parent} does not exist")
        if out.exists() and not out.is_dir():
            raise ExportError(f"{out}: exists and is not a folder")
        resolved = out.resolve()
        if resolved == Path(resolved.anchor) or resolved == Path.home().resolve():
            raise ExportError(f"{out}: refusing to replace {resolved}; give a new folder")
        try:
            cwd = Path.cwd().resolve()
        except OSError:
            cwd = None
        if cwd is not None and (resolved == cwd or resolved in cwd.parents):
            raise ExportError(f"{out}: is (or holds) the working folder; give a new folder")
        for path in self.inputs:
            source = path.resolve()
            if source == resolved or resolved in source.parents:
                raise ExportError(f"{out}: would overwrite the input {path}; choose another output folder")
        if out.is_dir() and not (out / self.kind.marker).is_file():
            try:
                foreign = any(out.iterdir())
            except OSError as exc:
                raise ExportError(f"{out}: cannot read the folder ({exc.strerror})") from None
            if foreign:
                raise ExportError(f"{out}: holds files kirigami-fab did not write (no {self.kind.marker}); "
                                      "give a new or empty folder")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ExportError(f"{out}: cannot write in {parent} (permission denied)")

    def _lock(self) -> None:
        self._lock_path = self.parent / f".{self.out.name}.lock"
        for _ in range(10):
            if self._lock_once():
                return
        raise ExportError(f"{self.out}: cannot lock (the lock file keeps changing)")

    def _lock_once(self) -> bool:
        """True once locked; False when the lock file was replaced meanwhile (try again)."""
        try:
            fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise ExportError(f"{self.out}: cannot write in {self.parent} ({exc.strerror})") from None
        try:
            import fcntl
        except ImportError:          # no flock (Windows): single writer assumed
            self._lock_fd = fd
            return True
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise ExportError(f"{self.out}: another kirigami-fab is writing this folder; wait for it to "
                                  "finish or choose another output folder") from None
            raise ExportError(f"{self.out}: cannot lock ({exc.strerror})") from None
        try:                         # the holder before us unlinks the file when done: lock the live one
            same = os.stat(self._lock_path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:
            os.close(fd)
            return False
        self._lock_fd = fd
        return True

    def _clean_stale(self) -> None:
        """Under the lock: remove stages of killed runs, put back a folder left aside."""
        for prefix in (STAGING, LEGACY_STAGING):
            for leftover in self._leftovers(prefix):
                shutil.rmtree(leftover, ignore_errors=True)
        for aside in self._leftovers(ASIDE):
            if not self.out.exists():
                os.rename(aside, self.out)
            else:
                shutil.rmtree(aside, ignore_errors=True)

    def open(self) -> "OutputSet":
        if self.is_open:
            return self
        self.check()
        self._lock()
        try:
            self._clean_stale()
            self.path = Path(tempfile.mkdtemp(prefix=self._prefix(STAGING), dir=self.parent))
            apply_umask(self.path, 0o777)
        except OSError as exc:
            self.close()
            raise ExportError(f"{self.out}: cannot write in {self.parent} ({exc.strerror or exc})") from None
        return self

    # ---- committing --------------------------------------------------------------------------
    def _carry_over(self) -> None:
        """Copy what the user added to the old folder (not part of its set) into the stage."""
        if not self.out.is_dir():
            return
        old_set = self.kind.files(self.out) | {self.kind.marker}
        new = {p.name for p in self.path.iterdir()}
        for entry in self.out.iterdir():
            if entry.name in old_set or entry.name in new:
                continue
            target = self.path / entry.name
            if entry.is_dir() and not entry.is_symlink():
                shutil.copytree(entry, target, symlinks=True)
            else:
                try:
                    os.link(entry, target, follow_symlinks=False)
                except OSError:
                    shutil.copy2(entry, target, follow_symlinks=False)

    def commit(self) -> None:
        """Swap the staged set in (see the module docstring). Raises ExportError on a write fault."""
        if not self.is_open:
            raise ExportError(f"{self.out}: output set is not open")
        try:
            self._carry_over()
            _fault_pause()
            if not self.out.exists():
                os.rename(self.path, self.out)
                self.path = None
            elif _exchange(self.path, self.out):
                _fault_pause()
                shutil.rmtree(self.path, ignore_errors=True)      # now the old set
                self.path = None
            else:
                aside = Path(tempfile.mkdtemp(prefix=self._prefix(ASIDE), dir=self.parent))
                os.rmdir(aside)
                os.rename(self.out, aside)
                os.rename(self.path, self.out)
                self.path = None
                shutil.rmtree(aside, ignore_errors=True)
        except OSError as exc:
            name = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            raise ExportError(f"{self.out}: cannot write{name} ({exc.strerror or exc})") from None
        self.committed = True

    # ---- closing -----------------------------------------------------------------------------
    def close(self) -> None:
        if self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self.path = None
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._lock_path)        # while still holding it: the next writer makes a new one
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> "OutputSet":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()


#: seconds to sleep just before and just after the swap, so fault tests can kill a run there
FAULT_PAUSE_VARIABLE = "KIRIGAMI_FAB_FAULT_PAUSE"


def _fault_pause() -> None:
    text = os.environ.get(FAULT_PAUSE_VARIABLE)
    if text:
        time.sleep(min(float(text), 10.0))


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2); False where that is not available."""
    if not hasattr(os, "uname") or os.uname().sysname != "Linux":
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    renameat2.restype = ctypes.c_int
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), os.fspath(b))
