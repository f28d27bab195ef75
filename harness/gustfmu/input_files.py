"""Input files opened one way: only regular files, so that a FIFO, a device or a folder given
where a file is expected is one line at once and never a read that blocks forever.

The file is opened without blocking (a FIFO with no writer would block ``open`` itself), its
type is checked on the open descriptor (no window between a check and the open), and only
then is it read as usual.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

__all__ = ["InputFileError", "open_input"]


class InputFileError(ValueError):
    """An input path that cannot be read as a regular file; the message names it."""


def open_input(path: str | Path, what: str) -> BinaryIO:
    """``path`` opened for binary reading, if it is a regular file (a symlink to one is followed).

    Parameters
    ----------
    path : path
    what : str
        What the file is, for the message (for example ``"the gust file"`` or ``"--fmu"``).

    Raises
    ------
    InputFileError
        If it cannot be opened, or it is a FIFO, a device, a socket or a folder.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read {what} ({exc.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
            raise InputFileError(f"{path}: {what} must be a regular file; this is {kind}")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
