r"""Two readings of the paper's gust model: ``paper`` and ``consistent``.

The paper's published numbers (the MFT peak 0.0167, the tuned gradient distance
n = 1.1, ...) reproduce only under one reading of three equations:

* eq (37) taken literally: the prefilter ``G(s)`` of eq (36) is evaluated at
  ``s = b p / U``, with ``p`` the Laplace variable of ``tau = U t / b``. Since ``p`` is
  dimensionless and ``s`` must be the Laplace variable of physical time,
  ``s = U p / b`` is the consistent substitution; the printed one is off by the
  factor ``(U/b)^2`` = 626 at U = 28.6 m/s. Physically it gives the prefilter the
  time constants (the spectral shape) of a von Karman gust of scale
  ``L (b/U)^2`` = 1.2 m instead of 762 m, while its gain keeps L = 762 m: a spectrum
  whose corner frequency lies near the plunge mode instead of far below it.
* energies and standard deviations integrated over ``tau`` (eq 45), not over ``t``;
  with the printed gain of eq (36), ``sigma_g sqrt(L/(pi U))``, left as it is.
* eq (30) with its printed sign (see :mod:`gustfmu_physics.model`).

:data:`PAPER` is that reading. :data:`CONSISTENT` (the default everywhere) takes
``s`` as the Laplace variable of physical time, integrates over physical time, uses
the consistent sign of eq (30), and scales the prefilter for white noise of unit
intensity, so that matched filter theory's ``sigma_hy`` is the RMS response to
continuous von Karman turbulence of RMS ``sigma_g`` (see
:mod:`gustfmu_physics.vonkarman` for the factor ``sqrt(pi)`` of the gain).

A convention fixes a *working time*: reduced time ``tau`` for ``paper``, seconds for
``consistent``. Matched-filter waveforms, gusts and responses are functions of it,
and their energies are integrals over it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .frequency import transfer_function
from .lti import StateSpace
from .model import build_model
from .parameters import GustMomentSign, GustParameters, ModelOptions, SectionParameters
from .vonkarman import PrefilterGain, von_karman_prefilter

__all__ = ["Convention", "PAPER", "CONSISTENT", "CONVENTIONS", "get_convention"]


@dataclass(frozen=True)
class Convention:
    """A reading of eqs (30), (36), (37) and (45).

    Attributes
    ----------
    name : str
    gust_moment_sign : {"consistent", "printed"}
        Eq (30).
    prefilter_gain : {"unit_intensity", "printed"}
        Gain of eq (36).
    reduced_time : bool
        True: the working time is ``tau = U t / b`` and eq (37) is read as
        ``s = b p / U``. False: seconds, ``s`` the Laplace variable of physical time.
    """

    name: str
    gust_moment_sign: GustMomentSign
    prefilter_gain: PrefilterGain
    reduced_time: bool

    @property
    def time_unit(self) -> str:
        """Name of the working time's unit: ``"tau"`` or ``"s"``."""
        return "tau" if self.reduced_time else "s"

    def seconds_per_unit(self, params: SectionParameters) -> float:
        """Seconds in one unit of working time (``b / U`` for reduced time)."""
        return params.b / params.U if self.reduced_time else 1.0

    def model_options(self, dof: Literal[2, 3] = 3, hinge_gust_moment: bool = True) -> ModelOptions:
        """:class:`ModelOptions` with this convention's sign of eq (30)."""
        return ModelOptions(dof=dof, hinge_gust_moment=hinge_gust_moment, gust_moment_sign=self.gust_moment_sign)

    def section(self, params: SectionParameters, options: ModelOptions) -> StateSpace:
        """The section's response to the gust ``w_G`` in working time (``options``' eq 30 sign is kept).

        The control input ``beta_c`` is held at zero: the gust analyses are of the open section.
        """
        model = build_model(params, options).select(inputs="w_G")
        return model.scaled_time(params.U / params.b) if self.reduced_time else model

    def prefilter(self, gust: GustParameters, params: SectionParameters) -> StateSpace:
        """The von Karman prefilter of eq (36) in working time.

        For ``paper``: ``G(s)`` at ``s = b p / U`` (eq 37 as printed), so its time
        constant in ``tau`` is ``(L/U)(b/U)``. For ``consistent``: ``G(s)`` in seconds.
        """
        U = params.U
        if self.reduced_time:
            T = gust.L / U * params.b / U
            return von_karman_prefilter(gust, U, gain=self.prefilter_gain, time_constant=T)
        return von_karman_prefilter(gust, U, gain=self.prefilter_gain)

    def frequency_responses(
        self, params: SectionParameters, gust: GustParameters, omega: np.ndarray, options: ModelOptions
    ) -> tuple[np.ndarray, np.ndarray]:
        """``H`` (eq 41) and ``H_y = G H`` (eq 42) at the circular frequencies ``omega`` [rad/s].

        Returns two arrays of shape ``(len(omega), dof)``; ``G`` is this convention's prefilter.
        """
        omega = np.asarray(omega, dtype=float)
        H = transfer_function(1j * omega * params.b / params.U, params, options)
        G = self.prefilter(gust, params).transfer(1j * omega * self.seconds_per_unit(params))
        return H, G[:, :1] * H


#: The reading under which the paper's published numbers reproduce.
PAPER = Convention("paper", gust_moment_sign="printed", prefilter_gain="printed", reduced_time=True)
#: The physically consistent reading (default).
CONSISTENT = Convention("consistent", gust_moment_sign="consistent", prefilter_gain="unit_intensity", reduced_time=False)
#: Both, by name: the names of :data:`~gustfmu_physics.parameters.CONVENTION_NAMES`, in its order (tested).
CONVENTIONS: dict[str, Convention] = {c.name: c for c in (CONSISTENT, PAPER)}


def get_convention(name: str | Convention) -> Convention:
    """The convention called ``name`` ("consistent" or "paper")."""
    if isinstance(name, Convention):
        return name
    try:
        return CONVENTIONS[name]
    except KeyError:
        raise ValueError(f"`convention` = {name!r} is not known: it must be one of {', '.join(CONVENTIONS)}") from None
