"""The two readings of the paper's gust model (gustfmu_physics.conventions): the working time, the
prefilter of eq (37) as printed against the consistent one, the sign of eq (30), and the gain.
(get_convention by name: test_frequency.py; the parser's names are these: test_cli.py.)"""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.conventions import CONSISTENT, CONVENTIONS, PAPER
from gustfmu_physics.parameters import GustParameters, SectionParameters


def test_each_convention_has_its_working_time_and_sign_of_eq_30():
    params = SectionParameters()
    assert CONVENTIONS == {"consistent": CONSISTENT, "paper": PAPER}
    assert (PAPER.time_unit, CONSISTENT.time_unit) == ("tau", "s")
    assert CONSISTENT.seconds_per_unit(params) == 1.0  # the paper's b / U: test_frequency.py
    assert PAPER.model_options().gust_moment_sign == "printed"
    assert CONSISTENT.model_options(dof=2).gust_moment_sign == "consistent" and CONSISTENT.model_options(dof=2).dof == 2


def test_the_section_in_reduced_time_is_the_same_section():
    """The same options in both working times: the modes in tau are those in seconds times b / U."""
    params = SectionParameters()
    options = PAPER.model_options()
    in_tau, in_seconds = PAPER.section(params, options), CONSISTENT.section(params, options)
    assert in_tau.input_names == in_seconds.input_names == ("w_G",)
    np.testing.assert_allclose(np.sort_complex(in_tau.eigenvalues),
                               np.sort_complex(in_seconds.eigenvalues * params.b / params.U), rtol=1e-10)


def test_the_printed_eq_37_shortens_the_prefilter_by_U_over_b():
    """G(s) at s = b p / U: the printed prefilter's poles in 1/tau are the consistent ones' in 1/s
    times U / b, where a mere change of unit would give b / U (the factor (U / b)^2 = 626 of the
    module notes); the printed gain is the unit-intensity one over sqrt(pi)."""
    params, gust = SectionParameters(), GustParameters()
    printed, consistent = PAPER.prefilter(gust, params), CONSISTENT.prefilter(gust, params)
    np.testing.assert_allclose(np.sort(printed.eigenvalues.real),
                               np.sort(consistent.eigenvalues.real) * params.U / params.b, rtol=1e-12)
    assert (params.U / params.b) ** 2 == pytest.approx(626, abs=0.5)
    ratio = printed.transfer(0j)[0, 0] / consistent.transfer(0j)[0, 0]
    assert ratio.real == pytest.approx(1 / np.sqrt(np.pi), rel=1e-12) and ratio.imag == 0.0
