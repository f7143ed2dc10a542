"""Output folders: checked before any work, one writer at a time, atomic files.

- :func:`check_output_dir` — before a command runs anything: ``--out`` must be a folder
  (or creatable as one) that this process can write; otherwise an
  :class:`OutputPathError` naming the path (exit 2, nothing written).
- :class:`FolderLock` — one writer per output folder: an exclusive, non-blocking
  ``fcntl.flock`` on ``<folder>/.vhip_wbc.lock``. The OS drops the lock when its holder
  exits, however it exits (a kill included), so there is never a stale lock to remove.
  A second writer gets :class:`OutputBusyError` (exit 2) before it writes anything.
- :func:`temp_path` — a unique temporary name in the destination's folder
  (``tempfile.mkstemp``), renamed over the destination when complete, removed on any
  error; :func:`remove_stale_temps` removes the ones a killed writer left behind (only
  called while holding the folder's lock, so never another live writer's).
"""

from __future__ import annotations

import errno
import fcntl
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from vhip_wbc.exceptions import InputError

LOCK_NAME = ".vhip_wbc.lock"
#: every temporary file written here is named ``.<name>.<random>.vhiptmp``
TEMP_SUFFIX = ".vhiptmp"


class OutputPathError(InputError):
    """An output path that is not a writable folder (or a file in one)."""


class OutputBusyError(InputError):
    """Another vhip-wbc process holds the output folder's lock."""


def _first_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_dir(path: Path, *, option: str = "--out") -> None:
    """``path`` is (or can be created as) a folder this process may write into."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputPathError(f"{option} must be a folder; this is an existing file",
                              source=str(p))
    base = _first_existing(p.absolute())
    if not base.is_dir():
        raise OutputPathError(f"{option} cannot be created: {base} is a file", source=str(p))
    if not _writable(base):
        what = "is not writable" if base == p.absolute() else f"cannot be created ({base} is " \
               "not writable)"
        raise OutputPathError(f"{option} {what}", source=str(p))


def _writable(folder: Path) -> bool:
    """``os.access`` and, since root passes it everywhere, a probe file (removed at once)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        return False
    try:
        fd, name = tempfile.mkstemp(prefix=".vhip_probe.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def check_output_file(path: Path, *, option: str) -> None:
    """``path`` is a file that can be (re)written: not a folder, its folder writable."""
    p = Path(path)
    if p.is_dir():
        raise OutputPathError(f"{option} must be a file; this is a folder", source=str(p))
    parent = p.absolute().parent
    if not parent.is_dir():
        raise OutputPathError(f"{option}: its folder does not exist", source=str(p))
    if not _writable(parent) or (p.exists() and not os.access(p, os.W_OK)):
        raise OutputPathError(f"{option} is not writable", source=str(p))


class FolderLock:
    """Exclusive lock of an output folder for the lifetime of a command (see module doc)."""

    def __init__(self, folder: Path, *, what: str = "output folder"):
        self.folder = Path(folder)
        self.what = what
        self._fd: int | None = None
        self._created: list[Path] = []  # folders acquire() made, deepest last

    @property
    def path(self) -> Path:
        return self.folder / LOCK_NAME

    def acquire(self) -> FolderLock:
        missing = []
        p = self.folder.absolute()
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._created = missing[::-1]
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputPathError(f"cannot write here ({exc.strerror})",
                                  source=str(self.folder)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputBusyError(
                    f"another vhip-wbc process is writing into this {self.what} (it holds "
                    f"{LOCK_NAME}); wait for it to finish or choose another --out",
                    source=str(self.folder)) from None
            raise
        self._fd = fd
        return self

    def release(self, *, undo: bool = False) -> None:
        """Drop the lock; ``undo``: also remove the lock file and the folders acquire()
        created, if nothing else was written into them (bad input found under the lock)."""
        if self._fd is not None:
            if undo and self._created:
                self.path.unlink(missing_ok=True)
                for p in reversed(self._created):
                    try:
                        p.rmdir()
                    except OSError:
                        break
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        # bad input found under the lock (InputError): leave no folder behind
        self.release(undo=exc_type is not None and issubclass(exc_type, InputError))


def is_locked(folder: Path) -> bool:
    """True if a live process holds ``folder``'s lock (for stale-folder cleanup)."""
    path = Path(folder) / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


@contextmanager
def temp_path(path: Path) -> Iterator[Path]:
    """A unique temporary file beside ``path``; renamed to ``path`` if the block succeeds.

    The block writes the temporary file by name (and should fsync it); on any exception,
    KeyboardInterrupt included, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path.parent)
    os.close(fd)
    mask = os.umask(0o022)
    os.umask(mask)
    os.chmod(name, 0o666 & ~mask)  # mkstemp makes it 0600: give the result the usual mode
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` via a unique temporary file, fsync and rename."""
    with temp_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())


def remove_stale_temps(folder: Path, *, recursive: bool = True) -> list[Path]:
    """Remove the temporary files a killed writer left under ``folder`` (recursively).

    Only names made by :func:`temp_path` (and the older fixed ``*.mcap.tmp`` /
    ``.*.tmp.png`` names) are removed; call it only while holding ``folder``'s lock.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    removed = []
    for pattern in (f".*{TEMP_SUFFIX}", "*.mcap.tmp", ".*.tmp.png"):
        for p in folder.glob(("**/" if recursive else "") + pattern):
            if p.is_file():
                p.unlink(missing_ok=True)
                removed.append(p)
    return removed


def remove_empty_dirs(folder: Path, *, keep_root: bool = False) -> None:
    """Remove ``folder``'s empty sub-folders, bottom up (and ``folder`` itself if empty)."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    for dirpath, _dirnames, _files in sorted(os.walk(folder), key=lambda t: -len(t[0])):
        p = Path(dirpath)
        if keep_root and p == folder:
            continue
        try:
            p.rmdir()
        except OSError:
            pass
