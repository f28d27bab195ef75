"""The state of a section FMU, moved from one instance into another (the section at another airspeed).

A section FMU's parameters are fixed once it is initialised, and the native FMU freezes ``U``
and ``beta_freeplay`` into its model file; so the motion at one airspeed continues at the next in
another instance: of the same pythonfmu FMU with the new ``U`` set, or of the native FMU of the new
airspeed. FMI has no call that sets a co-simulation FMU's states, but each section back-end
documents its serialised FMU state, and the physical state is the same in both:

* :class:`SectionState` is back-end neutral (1): ``x`` in the order of
  ``gustfmu_physics.model.build_model(params).state_names`` (the structural displacements and
  velocities, then the aerodynamic lag states, velocities in m/s, meaningful at any airspeed),
  and the freeplay regime of :class:`gustfmu_physics.freeplay.FreeplayStepper` (-1, 0, +1: below
  the band, in it, above it);
* the pythonfmu ``GustSection`` (2) serialises JSON (:mod:`gustfmu_slave.section_slave`):
  ``_point`` is ``[x; u; y]``, ``_regime`` the regime;
* the native ``GustSectionNative`` (3) serialises the core's layout
  (:mod:`gustfmu_native.saved_state`): ``x`` unbalanced, and the region, which is the regime's
  index in :data:`gustfmu.native_export.FREEPLAY_REGIMES`.

:func:`save` reads an instance's :class:`SectionState`; :func:`load` writes one into another
instance: it serialises the target's own state (its parameters, inputs, time and mode), puts ``x``
and the regime in, and restores that. The regime carried decides only on an edge of the band:
both back-ends classify the state before every step and output.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from fmpy.fmi1 import FMICallException

from gustfmu_native.saved_state import SavedState

from .fmu_build import MODEL_IDENTIFIER as PYTHONFMU_IDENTIFIER
from .fmu_run import FmuSession, FmuSimulationError
from .native_export import FREEPLAY_REGIMES, MODEL_IDENTIFIER as NATIVE_IDENTIFIER

__all__ = ["SectionState", "save", "load"]


@dataclass(frozen=True)
class SectionState:
    """The state of the section, whichever back-end holds it (module notes, 1).

    Attributes
    ----------
    x : ndarray, shape (n,)
        The model's states, in the order of its ``state_names`` [SI].
    regime : int
        -1, 0 or +1 (0 for the section without freeplay).
    """

    x: np.ndarray
    regime: int = 0


# ---------------------------------------------------------------------------- pythonfmu: JSON (2)
def _read_json(blob: bytes, n: int) -> SectionState:
    document = json.loads(blob.decode("utf-8"))
    return SectionState(np.array(document["_point"][:n], dtype=float), int(document["_regime"]))


def _write_json(template: bytes, state: SectionState) -> bytes:
    document = json.loads(template.decode("utf-8"))
    document["_point"][:state.x.size] = [float(v) for v in state.x]
    document["_regime"] = int(state.regime)
    return json.dumps(document).encode("utf-8")


# ---------------------------------------------------------------------------- native: the core's layout (3)
def _regimes(saved: SavedState) -> tuple[int, ...]:
    """The regimes of the native FMU's regions, in the regions' order."""
    if saved.regions == 1:
        return (0,)
    if saved.regions == len(FREEPLAY_REGIMES):
        return FREEPLAY_REGIMES
    raise ValueError(f"a native section state has {saved.regions} regions; the section has 1 or "
                     f"{len(FREEPLAY_REGIMES)} (with freeplay)")


def _read_native(blob: bytes, n: int) -> SectionState:
    saved = SavedState.from_bytes(blob)
    if saved.x.size != n:
        raise ValueError(f"the native FMU's state has {saved.x.size} values; the section has {n}")
    return SectionState(saved.x, _regimes(saved)[saved.region])


def _write_native(template: bytes, state: SectionState) -> bytes:
    saved = SavedState.from_bytes(template)
    return saved.with_states(state.x, _regimes(saved).index(state.regime)).to_bytes()


#: How a back-end's serialised state is read (bytes, n) and written (template, state).
_Codec = tuple[Callable[[bytes, int], SectionState], Callable[[bytes, SectionState], bytes]]
#: The codec of each section FMU, by model identifier.
_CODECS: dict[str, _Codec] = {
    PYTHONFMU_IDENTIFIER: (_read_json, _write_json),
    NATIVE_IDENTIFIER: (_read_native, _write_native),
}


def _codec(session: FmuSession) -> _Codec:
    identifier = session.model_description.coSimulation.modelIdentifier
    if identifier not in _CODECS:
        raise ValueError(f"{session.path.name} is the FMU {identifier!r}: a section state moves only between the "
                         f"section FMUs {', '.join(_CODECS)}")
    return _CODECS[identifier]


def _serialized(session: FmuSession) -> bytes:
    saved = session.get_state()
    try:
        return session.serialize_state(saved)
    finally:
        session.free_state(saved)


def save(session: FmuSession, n: int) -> SectionState:
    """The current state of the section FMU ``session`` (initialised) with ``n`` states.

    Raises
    ------
    ValueError
        If the FMU is not a section FMU, or its state has not ``n`` values.
    """
    read, _ = _codec(session)
    return read(_serialized(session), n)


def load(session: FmuSession, state: SectionState) -> None:
    """Put ``state`` into the initialised section FMU ``session`` (its own parameters, inputs and time kept).

    Raises
    ------
    ValueError
        If the FMU is not a section FMU, or ``state`` does not fit it.
    FmuSimulationError
        If the FMU refuses the state.
    """
    _, write = _codec(session)
    blob = write(_serialized(session), state)
    try:
        restored = session.deserialize_state(blob)
        try:
            session.set_state(restored)
        finally:
            session.free_state(restored)
    except FMICallException as exc:
        raise FmuSimulationError(f"{session.path.name} did not take the state ({exc})", list(session.messages)) from None
    if any(m.status in ("error", "fatal") for m in session.messages):
        raise FmuSimulationError(f"{session.path.name} did not take the state", list(session.messages))
