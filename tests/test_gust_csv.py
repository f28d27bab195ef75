"""Gust CSV files as tabulated gust shapes (``gustfmu.gust_csv.read_gust_shape``)."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu.gust_csv import GustFileError, read_gust_shape
from gustfmu_physics.discrete_gust import OneMinusCosineGust


def test_a_tabulated_one_minus_cosine_from_a_file(tmp_path):
    """A 1-cos gust written at 401 samples reads back as a shape whose held values are the analytic
    gust's to the interpolation's error (h^2 w'' / 12: 4e-5 of the peak here)."""
    exact = OneMinusCosineGust(0.4, 1.5)
    t = np.linspace(0.0, 0.4, 401)
    path = tmp_path / "gust.csv"
    path.write_text("time,w_G\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, exact.value(t))))
    shape = read_gust_shape(path)
    assert shape.duration == 0.4
    np.testing.assert_allclose(shape.step_averages(60, 0.01), exact.step_averages(60, 0.01), rtol=0, atol=1.2e-4)


def test_a_gust_file_that_starts_late_is_refused(tmp_path):
    path = tmp_path / "late.csv"
    path.write_text("time,w_G\n0.5,0\n1.0,1\n")
    with pytest.raises(GustFileError, match="starts at time 0, this one at 0.5 s"):
        read_gust_shape(path)
