"""A one-instruction fix of pythonfmu 0.7.0's linux64 binary: no heap corruption at exit.

Root cause (pythonfmu-export, ``PySlaveInstance.cpp``): the library keeps its Python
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
"""

from __future__ import annotations

import hashlib

__all__ = ["UNPATCHED_SHA256", "PATCHED_SHA256", "patch_exit_destructor"]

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
