"""The native core's model file: the one Python writer of the layout ``lti_core.c`` reads.

The file's first line names the format and its version, ``LTI_FORMAT_NAME`` and
``LTI_FORMAT_VERSION`` of ``lti_core.h``; this module reads both from that header, so the
writer and the reader cannot disagree on them, and the core refuses a file of another
version with a logged error. The layout itself (documented at the top of ``lti_core.c``):
the counts, the input names, the balancing scale, the inputs' start values, the typed
constants, the switching function and its edges, then one affine system per region.

A linear system is one region (:func:`model_file` with one :class:`Region` and no
:class:`Switching`); a piecewise-linear one has ``R`` regions split by ``R - 1`` ascending
edges of one scalar switching function ``s = c x + d u``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from . import header_define

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "Region", "Switching", "model_file"]


#: The model file's format name and version, as ``lti_core.h`` defines them.
FORMAT_NAME: str = header_define("LTI_FORMAT_NAME")
FORMAT_VERSION: int = int(header_define("LTI_FORMAT_VERSION"))


@dataclass(frozen=True)
class Region:
    """One affine system: ``dx/dt = A x + B u + e``, ``y = C x + D u + y0``,
    ``q_i = kq_i (Cq_i x + Dq_i u + q0_i)^2 / 2``; omitted terms are zero (no quadratic outputs)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    e: np.ndarray | None = None
    y0: np.ndarray | None = None
    Cq: np.ndarray | None = None
    Dq: np.ndarray | None = None
    q0: np.ndarray | None = None
    kq: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """Every term, the omitted ones as zeros of their shape."""
        n, m, p = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        nq = 0 if self.kq is None else len(self.kq)
        given = {"e": self.e, "y0": self.y0, "Cq": self.Cq, "Dq": self.Dq, "q0": self.q0, "kq": self.kq}
        shapes = {"e": (n,), "y0": (p,), "Cq": (nq, n), "Dq": (nq, m), "q0": (nq,), "kq": (nq,)}
        out = {"A": self.A, "B": self.B, "C": self.C, "D": self.D}
        for key, shape in shapes.items():
            out[key] = np.zeros(shape) if given[key] is None else np.asarray(given[key], dtype=float).reshape(shape)
        return out


@dataclass(frozen=True)
class Switching:
    """The switching function ``s = row_x x + row_u u`` and its ascending ``edges``: region ``r``
    of :func:`model_file`'s ``regions`` holds ``edges[r - 1] < s < edges[r]``."""

    row_x: np.ndarray
    row_u: np.ndarray
    edges: tuple[float, ...] = ()


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def model_file(
    token: str,
    input_names: Sequence[str],
    regions: Sequence[Region],
    u_start: Sequence[float],
    constants: Sequence[float | bool],
    state_variables: int,
    warning: str | None,
    switching: Switching | None = None,
) -> str:
    """The text of a model file for the native core.

    Parameters
    ----------
    token : str
        The GUID (FMI 2.0) or instantiation token (FMI 3.0) the file belongs to.
    input_names : sequence of str
        Named in the core's messages.
    regions : sequence of Region
        One (a linear system, ``switching`` None), or ``len(switching.edges) + 1``.
    u_start : sequence of float
    constants : sequence of float or bool
        The constants' values in value-reference order; a ``bool`` is a Boolean.
    state_variables : int
        0, or the number of states (model exchange: the states and their derivatives
        have value references).
    warning : str or None
        Logged at initialisation.
    switching : Switching, optional

    Returns
    -------
    str
        The regions are stored balanced: the states scaled by powers of two, ``x = T x'``
        (LAPACK's balancing of the first region's ``A``, scipy's ``matrix_balance``), so that
        the core's scaling and squaring works on a matrix of its eigenvalues' size; the
        scaling is exact, the outputs the same.

    Raises
    ------
    ValueError
        If the number of regions does not match the edges, the edges do not ascend, or the
        regions' matrices differ in shape.
    """
    edges = () if switching is None else tuple(float(v) for v in switching.edges)
    if len(regions) != len(edges) + 1:
        raise ValueError(f"{len(regions)} regions need {len(regions) - 1} edges of the switching function, "
                         f"not {len(edges)}")
    if any(b <= a for a, b in zip(edges, edges[1:])):
        raise ValueError(f"the switching function's edges {edges} must ascend")
    terms = [r.arrays() for r in regions]
    shapes = [{key: np.shape(value) for key, value in a.items()} for a in terms]
    if any(shape != shapes[0] for shape in shapes):
        raise ValueError("the regions' matrices must have the same shapes")
    n, m, p, nq = terms[0]["A"].shape[0], terms[0]["B"].shape[1], terms[0]["C"].shape[0], terms[0]["kq"].size
    _, (t, _) = linalg.matrix_balance(terms[0]["A"], permute=False, separate=True)
    row_x = np.zeros(n) if switching is None else np.asarray(switching.row_x, dtype=float) * t
    row_u = np.zeros(m) if switching is None else np.asarray(switching.row_u, dtype=float)
    lines = [
        f"{FORMAT_NAME} {FORMAT_VERSION}", f"token {token}",
        f"states {n}", f"inputs {m}", f"outputs {p}", f"quadratic {nq}", f"constants {len(constants)}",
        f"state_variables {state_variables}", f"regions {len(regions)}",
        "input_names " + " ".join(input_names),
        "scale", _numbers(t), "u_start", _numbers(np.asarray(u_start, dtype=float)),
        "constant_values " + " ".join(f"B {int(v)}" if isinstance(v, bool) else f"R {float(v)!r}" for v in constants),
        "switch", _numbers(np.concatenate([row_x, row_u])), "edges", _numbers(np.array(edges)),
    ]
    for index, a in enumerate(terms):
        balanced = {"A": a["A"] * t[None, :] / t[:, None], "B": a["B"] / t[:, None], "e": a["e"] / t,
                    "C": a["C"] * t[None, :], "D": a["D"], "y0": a["y0"], "Cq": a["Cq"] * t[None, :],
                    "Dq": a["Dq"], "q0": a["q0"], "kq": a["kq"]}
        lines.append(f"region {index}")
        for key, values in balanced.items():
            lines += [key, _numbers(values)]
    lines.append(f"warning {warning or '-'}")
    return "\n".join(lines) + "\n"
