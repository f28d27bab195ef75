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

Folders of results (``paper``, ``loads``, ``gla``, ``worst-case``, ``cross-check``:
:func:`result_folder`; ``sweep``: :func:`claimed_folder`) follow one rule: the command
replaces only the files it wrote there before, the new set or the old one, never a mix,
and nothing else in the folder is touched.

* The folder's manifest, ``.gustfmu-manifest.json``, lists every file a gustfmu command
  wrote there and which command wrote it. A file that it does not list is the user's: it
  is never replaced, moved or removed. A command whose result would land on one is
  refused in one line (before any work where the name is known then, else before any
  file is replaced).
* The new result set is written into a staging folder inside the folder itself (so that
  every rename stays on one filesystem, a mount point included), then renamed into place
  file by file, each keeping the mode of the file it replaces; the command's earlier
  files that the new set does not hold are removed. SIGINT and SIGTERM wait while the
  renames run (milliseconds), and a rename that fails puts every earlier file back. A
  run that fails or is interrupted before that leaves the folder as it was.
* One command at a time: the folder is locked (``.gustfmu.lock``, ``flock``) while a
  command stages or writes in it; a second one is refused in one line. A lock file or a
  manifest that is not a regular file (a FIFO, a folder, a symlink) is refused in one line,
  before any work, and never opened for reading or written through.
* A run that fails or is interrupted takes back what its claim made: the lock file and the
  manifest it created (while it still holds the lock; the next command checks that the
  file it locked is still the one at the path), and the folders it created, if empty.
* The top of a version-controlled checkout (a folder holding ``.git``, ``.hg`` or
  ``.svn``), the home folder and the filesystem's root are refused: results go into a
  folder of their own.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .interrupts import signals_deferred

__all__ = ["OutputError", "umask", "output_target", "file_in_existing_folder", "staged_output", "write_output", "ensure_folder",
           "MANIFEST", "result_folder", "claimed_folder"]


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


def file_in_existing_folder(path: str | Path, option: str) -> Path:
    """:func:`output_target` of the file that ``option`` names, checked before any work: its folder
    must exist (a file option never creates folders); one-line :class:`OutputError` naming ``option``."""
    target = output_target(path)
    if not target.parent.is_dir():
        raise OutputError(f"{option} {path}: the folder {Path(path).parent} does not exist; create it first")
    return target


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


#: The folder manifest's name: ``{"format": 1, "files": {relative path: command}}``.
MANIFEST = ".gustfmu-manifest.json"
_LOCK = ".gustfmu.lock"
_STAGING = ".gustfmu-staging-"
_CHECKOUT_MARKERS = (".git", ".hg", ".svn")


class _Claim:
    """A folder claimed by one command: locked, its manifest read, the folders refused that must be.

    Parameters
    ----------
    folder : path
        Created if missing; a symlink to a folder is followed.
    command : str
        The command that writes there (``"paper"``, ``"loads"``, ...), recorded in the manifest.
    expected : iterable of str
        Relative paths the command will write, known before the work: one held by a file
        that the manifest does not list is refused now.
    """

    def __init__(self, folder: str | Path, command: str, expected: Iterable[str]) -> None:
        self.given = Path(folder)
        self.command = command
        real = Path(os.path.realpath(self.given))
        if real.exists() and not real.is_dir():
            raise OutputError(f"{folder}: is not a folder")
        if real == Path(real.anchor) or real == Path(os.path.realpath(Path.home())):
            raise OutputError(f"{folder}: is {'the filesystem root' if real == Path(real.anchor) else 'the home folder'}; "
                              f"give the results a folder of their own, e.g. {self.given / (command + '-results')}")
        for marker in _CHECKOUT_MARKERS:
            if os.path.lexists(real / marker):
                raise OutputError(f"{folder}: is the top of a checkout ({marker}); give the results a folder of their "
                                  f"own, e.g. {self.given / (command + '-results')}")
        self.created = [f for f in (real, *real.parents) if not f.exists()]  # the folders this claim makes
        self.folder = ensure_folder(real)
        self.made_lock = not os.path.lexists(self.folder / _LOCK)
        self.made_manifest = not os.path.lexists(self.folder / MANIFEST)
        self._lock = -1
        try:
            self._lock = self._acquire()
            self.files = self._read_manifest()
            for name in expected:
                self.refuse_foreign(name)
        except BaseException:
            self.release(undo=True)
            raise

    def _acquire(self) -> int:
        """Lock the folder: a regular lock file, locked, and still the one at its path (a run that
        failed removes the lock file it made while holding it: one who opened it before then
        holds a file that is no longer there, and locks the new one)."""
        path = self.folder / _LOCK
        while True:
            try:  # non-blocking: a FIFO at the path must not block the open
                fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666 & ~umask())
            except OSError as exc:
                raise OutputError(f"{self.given}: cannot be written ({path.name}: {exc.strerror})") from None
            try:
                if not stat.S_ISREG(os.fstat(fd).st_mode):
                    raise OutputError(f"{path}: is not a regular file, so not gustfmu's lock of the folder; remove it "
                                      "or give another folder")
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as exc:
                    holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "another command"
                    if exc.errno in (errno.EAGAIN, errno.EACCES):
                        raise OutputError(f"{self.given}: {holder} is writing there; wait for it to finish or give "
                                          "another folder") from None
                    raise OutputError(f"{self.given}: cannot be locked ({exc.strerror})") from None
                if _same_file(fd, path):
                    os.ftruncate(fd, 0)
                    os.pwrite(fd, f"gustfmu {self.command} (pid {os.getpid()})\n".encode(), 0)
                    return fd
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)  # removed under us by a run that failed: lock the file at the path now

    def release(self, undo: bool = False) -> None:
        """Unlock the folder; with ``undo`` (the run failed) first remove what the claim made (module notes).

        After a run that wrote there the lock file stays, a record of who wrote last.
        """
        if self._lock < 0:
            return
        if undo:
            if self.made_manifest and not any(os.path.lexists(self.folder / r) for r in self.files):
                (self.folder / MANIFEST).unlink(missing_ok=True)
            if self.made_lock:
                (self.folder / _LOCK).unlink(missing_ok=True)
        os.close(self._lock)
        self._lock = -1
        if undo:
            for folder in self.created:
                try:
                    folder.rmdir()  # only an empty one
                except OSError:
                    break

    def _read_manifest(self) -> dict[str, str]:
        path = self.folder / MANIFEST
        if not os.path.lexists(path):
            return {}
        if path.is_symlink() or not path.is_file():  # never read a FIFO, never write through a link
            raise OutputError(f"{self.given / MANIFEST}: is not a regular file, so not gustfmu's manifest of the "
                              "folder; remove it or give another folder")
        try:
            files = json.loads(path.read_text())["files"]
            if isinstance(files, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
                return files
        except (ValueError, KeyError, TypeError, OSError):
            pass
        raise OutputError(f"{self.given / MANIFEST}: is not gustfmu's manifest of the folder; remove it or give "
                          "another folder")

    def refuse_foreign(self, relative: str) -> None:
        """Refuse if ``relative`` holds anything the manifest does not list (the user's file)."""
        target = self.folder / relative
        if relative not in self.files and os.path.lexists(target):
            raise OutputError(f"{self.given / relative}: exists and was not written by gustfmu there; it is kept: "
                              "move it away or give another folder")
        if os.path.lexists(target) and not (target.is_file() and not target.is_symlink()):
            raise OutputError(f"{self.given / relative}: is not a regular file; it is not replaced")

    def write_manifest(self) -> None:
        write_output(self.folder / MANIFEST, json.dumps({"format": 1, "files": dict(sorted(self.files.items()))},
                                                        indent=1) + "\n")


def _same_file(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is the file at ``path`` (not one removed since it was opened)."""
    try:
        there = os.lstat(path)
    except FileNotFoundError:
        return False
    here = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _files_under(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() or p.is_symlink())


def _commit(claim: _Claim, staging: Path) -> None:
    """Rename the staged files into place and retire the command's earlier ones (module notes)."""
    new = _files_under(staging)
    for relative in new:
        claim.refuse_foreign(relative)
    old = [r for r, c in claim.files.items() if c == claim.command and r not in new]
    retired = staging.with_name(staging.name + "-old")
    done: list[tuple[str, bool]] = []  # (relative, whether an earlier file was retired)
    with signals_deferred():
        try:
            for relative in new:
                target = claim.folder / relative
                had = os.path.lexists(target)
                if had:
                    os.chmod(staging / relative, stat.S_IMODE(os.stat(target).st_mode))  # an earlier file's mode kept
                    (retired / relative).parent.mkdir(parents=True, exist_ok=True)
                    os.rename(target, retired / relative)
                done.append((relative, had))
                target.parent.mkdir(parents=True, exist_ok=True)
                os.rename(staging / relative, target)
            for relative in old:
                if os.path.lexists(claim.folder / relative):
                    (retired / relative).parent.mkdir(parents=True, exist_ok=True)
                    os.rename(claim.folder / relative, retired / relative)
                    done.append((relative, True))
            claim.files = {**{r: c for r, c in claim.files.items() if r not in old}, **dict.fromkeys(new, claim.command)}
            claim.write_manifest()
        except (OSError, OutputError) as exc:
            for relative, had in reversed(done):  # every earlier file back where it was
                target = claim.folder / relative
                if relative in new and os.path.lexists(target):
                    os.replace(target, staging / relative)
                if had:
                    os.replace(retired / relative, target)
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
            raise OutputError(f"{claim.given}: the results could not be put in place ({reason}); "
                              "the earlier ones are kept") from None
    for relative in old:  # folders that held only the retired files
        parent = (claim.folder / relative).parent
        while parent != claim.folder and parent.is_dir() and not any(parent.iterdir()):
            parent.rmdir()
            parent = parent.parent
    shutil.rmtree(retired, ignore_errors=True)


@contextmanager
def result_folder(folder: str | Path, command: str, expected: Iterable[str] = (),
                  carry: Iterable[str] = ()) -> Iterator[Path]:
    """Yield a staging folder whose files replace ``command``'s earlier results in ``folder`` (module notes).

    Parameters
    ----------
    folder : path
        The results' folder (created; a symlink to a folder is followed).
    command : str
        The command writing it.
    expected : iterable of str
        Files the command writes, refused at once if the user's file holds the name.
    carry : iterable of str
        The command's earlier files (or folders of them) to start from, such as a cache of
        built FMUs: hard-linked (copied where links cannot be made) into the staging folder.

    Raises
    ------
    OutputError
        A refused folder or name, a folder another command writes, or results that cannot
        be put in place (the earlier ones kept).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with result_folder(d, "doc") as staging:
    ...         _ = write_output(staging / "a.txt", "1")
    ...     sorted(p.name for p in Path(d).iterdir())
    ['.gustfmu-manifest.json', '.gustfmu.lock', 'a.txt']
    """
    claim = _Claim(folder, command, expected)
    try:
        for stale in claim.folder.glob(_STAGING + "*"):  # a killed run's, under the lock nobody else stages
            shutil.rmtree(stale, ignore_errors=True)
        try:
            staging = Path(tempfile.mkdtemp(prefix=_STAGING, dir=claim.folder))
        except OSError as exc:
            raise OutputError(f"{folder}: cannot write there ({exc.strerror})") from None
        try:
            for name in carry:
                _carry(claim, name, staging)
            yield staging
            _commit(claim, staging)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    except BaseException:
        claim.release(undo=True)
        raise
    claim.release()


def _carry(claim: _Claim, name: str, staging: Path) -> None:
    """Link the command's earlier file(s) at ``name`` into ``staging`` (only those the manifest lists)."""
    for relative, command in claim.files.items():
        if command == claim.command and (relative == name or relative.startswith(name.rstrip("/") + "/")):
            source = claim.folder / relative
            if source.is_file() and not source.is_symlink():
                (staging / relative).parent.mkdir(parents=True, exist_ok=True)
                try:
                    os.link(source, staging / relative)
                except OSError:
                    shutil.copy2(source, staging / relative)


@contextmanager
def claimed_folder(folder: str | Path, command: str, names: Iterable[str]) -> Iterator[Path]:
    """Yield ``folder`` locked for ``command``, which writes ``names`` there in place, file by file.

    For outputs that grow while the command runs (a sweep's ``results.csv``): each file is
    written whole and atomically (:func:`write_output`), the user's files are refused as in
    :func:`result_folder`, and the manifest lists ``names`` as the command's.
    """
    names = list(names)
    claim = _Claim(folder, command, names)
    try:
        claim.files.update(dict.fromkeys(names, command))
        claim.write_manifest()
        yield claim.folder
    except BaseException:
        claim.release(undo=True)
        raise
    claim.release()
