"""The native core's serialised FMU state: the one Python reader and writer of its layout.

``fmi2SerializeFMUstate`` / ``fmi3SerializeFMUState`` of a native FMU give the bytes of
``lti_serialize`` (``lti_core.h``, layout version ``LTI_STATE_VERSION``), in the host's byte
order (the bytes are for a host on the same machine, as FMI's serialised states are):

1. five unsigned ints: ``LTI_STATE_MAGIC``, ``LTI_STATE_VERSION``, and the layout ``n`` (states),
   ``m`` (inputs), ``R`` (regions of the switching function);
2. ``3 + n + m`` doubles: the time [s], the FMI mode (the lifecycle's bit flags,
   ``fmi_instance.h``), the region ``0 .. R - 1`` (in the order of the switching function's
   intervals), the states ``x`` as the model defines them (not the model file's balanced
   coordinates), and the inputs ``u`` in force.

Because ``x`` is the model's own, a state serialised by one native FMU deserialises into any
native FMU of the same layout ``(n, m, R)``, built at other constants: this is how a limit cycle
moves from the section at one airspeed to the section at the next (:mod:`gustfmu.lco`), the
airspeed being frozen into each native FMU. The core refuses a state of another version or
layout (an error naming both sizes). The magic number and the version are read from
``lti_core.h`` here, so the C and the Python cannot disagree on them.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, replace

import numpy as np

from . import header_define

__all__ = ["STATE_MAGIC", "STATE_VERSION", "SavedState"]

#: The first two words of a serialised state, as ``lti_core.h`` defines them.
STATE_MAGIC: int = int(header_define("LTI_STATE_MAGIC").rstrip("uU"), 0)
STATE_VERSION: int = int(header_define("LTI_STATE_VERSION"))

_HEAD = struct.Struct("=5I")


@dataclass(frozen=True)
class SavedState:
    """One serialised state of the native core (module notes).

    Attributes
    ----------
    regions : int
        ``R``, the regions of the model's switching function (1: a linear system).
    time : float
        [s].
    mode : int
        The instance's FMI mode (bit flags of ``fmi_instance.h``).
    region : int
        Of the current point, ``0 .. R - 1``.
    x : ndarray, shape (n,)
        The states, unbalanced.
    u : ndarray, shape (m,)
        The inputs in force.
    """

    regions: int
    time: float
    mode: int
    region: int
    x: np.ndarray
    u: np.ndarray

    @classmethod
    def from_bytes(cls, blob: bytes) -> SavedState:
        """Read the bytes of a native FMU's serialised state.

        Raises
        ------
        ValueError
            For bytes that are not a state of this layout version (the magic number, the version
            or the size differs).
        """
        if len(blob) < _HEAD.size:
            raise ValueError(f"a serialised native state of {len(blob)} bytes is shorter than its {_HEAD.size}-byte head")
        magic, version, n, m, regions = _HEAD.unpack_from(blob)
        if (magic, version) != (STATE_MAGIC, STATE_VERSION):
            raise ValueError(f"the serialised state has magic {magic:#x}, version {version}; the native core's "
                             f"layout is magic {STATE_MAGIC:#x}, version {STATE_VERSION} (lti_core.h)")
        size = _HEAD.size + 8 * (3 + n + m)
        if len(blob) != size:
            raise ValueError(f"the serialised state has {len(blob)} bytes; its head (n {n}, m {m}) needs {size}")
        values = np.frombuffer(blob, dtype="=f8", offset=_HEAD.size)
        return cls(regions=regions, time=float(values[0]), mode=int(values[1]), region=int(values[2]),
                   x=values[3:3 + n].copy(), u=values[3 + n:].copy())

    def to_bytes(self) -> bytes:
        """The bytes a native FMU of this layout deserialises."""
        x, u = np.asarray(self.x, dtype=float), np.asarray(self.u, dtype=float)
        head = _HEAD.pack(STATE_MAGIC, STATE_VERSION, x.size, u.size, self.regions)
        return head + np.concatenate([[self.time, float(self.mode), float(self.region)], x, u]).astype("=f8").tobytes()

    def with_states(self, x: np.ndarray, region: int) -> SavedState:
        """This state with the states ``x`` and the region ``region`` (the rest kept).

        Raises
        ------
        ValueError
            If ``x`` has not ``n`` values or ``region`` is not in ``0 .. R - 1``.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != self.x.shape:
            raise ValueError(f"`x` has shape {x.shape}; this model has {self.x.size} states")
        if not 0 <= region < self.regions:
            raise ValueError(f"`region` = {region!r} must be in 0 .. {self.regions - 1}")
        return replace(self, x=x.copy(), region=int(region))
