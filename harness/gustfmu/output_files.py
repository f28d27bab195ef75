"""Writing output files without destroying anything: every command's files go through here.

* A symlink at the output path is written through: its target is replaced, the link stays.
* A directory, a FIFO or a device at the output path is refused (nothing is opened).
* The new content is staged in the target's own folder and renamed into place, so that a
  reader never sees half a file and the temp folder may be on another filesystem.
* A file that existed keeps its mode; a new file gets the mode the umask allows
  (``0o666 & ~umask``), not ``mkstemp``'s 0600.
* Every failure (an output under a regular file, a read-only filesystem, no permission)
  is an :class:`OutputError` of one line that names the path; the command line turns it
  into exit status 2.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["OutputError", "umask", "output_target", "staged_output", "write_output", "ensure_folder"]


class OutputError(ValueError):
    """An output that cannot or must not be written; the message names the path."""


def umask() -> int:
    """The process's umask, read without setting it where the kernel says it (Linux), else set back at once."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    current = os.umask(0)
    os.umask(current)
    return current


def output_target(path: str | Path) -> Path:
    """The regular file that writing ``path`` replaces: a symlink's target (followed), else ``path``.

    Raises
    ------
    OutputError
        If it is a directory, a FIFO, a device or a socket, or its folder is not a folder.
    """
    given = Path(path)
    real = Path(os.path.realpath(given))
    try:
        mode = os.stat(real).st_mode
    except (FileNotFoundError, NotADirectoryError):  # new, or under a file: the folder check says which
        mode = None
    except OSError as exc:
        raise OutputError(f"{given}: cannot be written ({exc.strerror})") from None
    if mode is not None:
        if stat.S_ISDIR(mode):
            raise OutputError(f"{given}: is a directory; give a file name")
        if not stat.S_ISREG(mode):
            raise OutputError(f"{given}: is not a regular file (a FIFO, a device or a socket); it is not written")
    for folder in real.parents:
        if folder.exists():
            if not folder.is_dir():
                raise OutputError(f"{given}: {folder} is not a folder")
            break
    return real


def ensure_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and its parents); one-line :class:`OutputError` if it cannot be."""
    folder = Path(folder)
    for existing in (folder, *folder.parents):
        if existing.exists():
            if not existing.is_dir():
                raise OutputError(f"{folder}: {existing} is not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create the folder ({exc.strerror or exc})") from None
    if not folder.is_dir():
        raise OutputError(f"{folder}: is not a folder")
    return folder


@contextmanager
def staged_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``'s target; on success it replaces the target.

    The caller writes the whole new file to the yielded path. On an exception the
    temporary file is removed and the target is left as it was.
    """
    target = output_target(path)
    ensure_folder(target.parent)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write in {target.parent} ({exc.strerror})") from None
    os.close(fd)
    staged = Path(name)
    try:
        yield staged
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~umask()
        os.chmod(staged, mode)
        os.replace(staged, target)
    except OSError as exc:
        staged.unlink(missing_ok=True)
        raise OutputError(f"{path}: cannot be written ({exc.strerror or exc})") from None
    except BaseException:
        staged.unlink(missing_ok=True)
        raise


def write_output(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically (module notes); returns ``path``."""
    with staged_output(path) as staged:
        if isinstance(data, str):
            staged.write_text(data)
        else:
            staged.write_bytes(data)
    return Path(path)
