"""pythonfmu 0.7.0's linux64 binary, made safe: a one-instruction fix and a guard in front.

**The exit-time fix.** Root cause (pythonfmu-export, ``PySlaveInstance.cpp``): the library keeps its Python
state in a namespace-scope ``std::shared_ptr<PyState> pyState`` and ALSO releases it
from ``__attribute__((destructor)) onLibraryUnload()``, which runs
``finalizePythonInterpreter()``: ``pyState = nullptr``. When a process exits without
unloading the library first, ``exit()`` runs the static destructor of ``pyState``
(registered with ``__cxa_atexit``) and only afterwards the ``.fini_array`` entry
``onLibraryUnload``, which assigns to the already destroyed ``shared_ptr`` and releases
its control block a second time: a write to freed memory, seen as ``corrupted
double-linked list`` and exit status 134 in some runs and as silent heap damage in
the others. (When the library is unloaded with ``dlclose`` the order is the other way
round and nothing goes wrong.)
Fix: make ``onLibraryUnload`` return at once (``endbr64; ret``). The static destructor
alone then releases ``pyState`` exactly once, at ``dlclose`` or at exit, and still
finalises an interpreter the library started itself (a host without Python).

**The guard.** pythonfmu's ``fmi2Instantiate`` aborts or segfaults on a NULL instance name and
on a NULL, empty, nonexistent or non-``file:`` resource location, and accepts any GUID;
``fmi2FreeFMUstate`` segfaults on a NULL state; a second ``fmi2FreeInstance`` frees twice.
None of these reach Python code, so the slave cannot catch them. The FMU's
``binaries/linux64/<model>.so`` is therefore a small C library (``pythonfmu_guard.c``,
compiled at build time with the FMU's GUID) that refuses those calls with a message and
forwards every other call to the patched pythonfmu library beside it,
``binaries/linux64/libpythonfmu-export.so``. The win64 binary stays pythonfmu's own.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import tempfile
from pathlib import Path

import gustfmu_native

from .native_export import _FMI_C_CODE

__all__ = ["UNPATCHED_SHA256", "PATCHED_SHA256", "INNER_LIBRARY", "GUARD_SOURCES", "patch_exit_destructor",
           "guarded_linux_binaries"]

#: SHA-256 of ``pythonfmu/resources/binaries/linux64/libpythonfmu-export.so`` in the
#: pythonfmu 0.7.0 wheel, and of the patched file.
UNPATCHED_SHA256 = "4be156a552c16f30eb4395805c59855d8d4086056d0f165442565f6c5fbac0c9"
PATCHED_SHA256 = "57fab5e19adfa2c4654715e06ca5fec5aaca338c727a1a164ed693764dbb6b84"

#: File offset of ``(anonymous namespace)::onLibraryUnload()`` (``nm -C``; it equals
#: its address), its original bytes ``endbr64; jmp finalizePythonInterpreter@plt``, and
#: the replacement ``endbr64; ret; nop x4``.
_OFFSET = 0x16F30
_ORIGINAL = bytes.fromhex("f30f1efa" "e937dcffff")
_PATCHED = bytes.fromhex("f30f1efa" "c390909090")


def patch_exit_destructor(binary: bytes) -> bytes:
    """Return the patched binary (idempotent).

    Raises
    ------
    ValueError
        If ``binary`` is neither pythonfmu 0.7.0's linux64 library nor its patched form.
    """
    digest = hashlib.sha256(binary).hexdigest()
    if digest == PATCHED_SHA256:
        return binary
    if digest != UNPATCHED_SHA256 or binary[_OFFSET : _OFFSET + len(_ORIGINAL)] != _ORIGINAL:
        raise ValueError(
            f"the linux64 binary (sha256 {digest}) is not pythonfmu 0.7.0's: the exit-time fix "
            "in gustfmu.pythonfmu_patch is made for that binary only"
        )
    patched = binary[:_OFFSET] + _PATCHED + binary[_OFFSET + len(_PATCHED) :]
    if hashlib.sha256(patched).hexdigest() != PATCHED_SHA256:
        raise ValueError("patching the pythonfmu binary gave an unexpected result")
    return patched


#: The file name of pythonfmu's library in ``binaries/linux64/``, beside the guard.
INNER_LIBRARY = "libpythonfmu-export.so"
_GUARD = Path(__file__).with_name("pythonfmu_guard.c")
_LIVE = Path(gustfmu_native.__file__).with_name("live_instances.c")
_STRINGS = Path(gustfmu_native.__file__).with_name("fmi2_strings.c")
#: What the guard is compiled from (its headers: the FMI 2.0 ones, ``live_instances.h``, ``fmi2_strings.h``).
GUARD_SOURCES = (_GUARD, _LIVE, _LIVE.with_suffix(".h"), _STRINGS, _STRINGS.with_suffix(".h"))


def _compile_guard(guid: str) -> bytes:
    """The guard library for an FMU of GUID ``guid``.

    Raises
    ------
    RuntimeError
        If the C compiler ``cc`` is missing or fails.
    ValueError
        If ``guid`` holds characters that do not belong in a GUID (it becomes a C string literal).
    """
    if shutil.which("cc") is None:
        raise RuntimeError("the pythonfmu FMU's linux64 guard needs the C compiler cc (Debian package gcc); "
                           "it is not on PATH")
    if not all(c.isalnum() or c in "{}-" for c in guid):
        raise ValueError(f"GUID {guid!r} holds characters other than letters, digits, braces and hyphens")
    with tempfile.TemporaryDirectory(prefix="gustfmu_guard_") as tmp:
        target = Path(tmp) / "guard.so"
        command = ["cc", "-std=c99", "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                   f"-I{_FMI_C_CODE}", f"-I{_LIVE.parent}", f'-DGUARD_GUID="{guid}"', str(_GUARD), str(_LIVE), str(_STRINGS),
                   "-o", str(target), "-ldl"]
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"building the pythonfmu guard failed ({' '.join(command)}):\n{proc.stdout}{proc.stderr}")
        return target.read_bytes()


def guarded_linux_binaries(binary: bytes, guid: str, model_identifier: str) -> dict[str, bytes]:
    """The files of ``binaries/linux64/`` in place of pythonfmu's ``binary``, by name: the guard,
    compiled for ``guid``, as ``<model_identifier>.so``, and the patched library as
    :data:`INNER_LIBRARY`.

    Raises
    ------
    ValueError
        If ``binary`` is not pythonfmu 0.7.0's linux64 library (:func:`patch_exit_destructor`), or
        ``guid`` is not a GUID.
    RuntimeError
        If the guard cannot be compiled.
    """
    return {f"{model_identifier}.so": _compile_guard(guid), INNER_LIBRARY: patch_exit_destructor(binary)}
