"""The figures: what each shows, drawn from given results (figures compute nothing new)."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu import figures
from gustfmu.cli import main


def _fig7(gust_seconds: float) -> "figures.plt.Figure":
    t = np.linspace(0.0, 75.0, 7501)
    cos_t = np.linspace(0.0, 2 * gust_seconds, 201)
    cos_gust = np.where(cos_t < gust_seconds, 1 - np.cos(2 * np.pi * cos_t / gust_seconds), 0.0)
    return figures.plot_gust_responses(t, np.exp(-(t - 60) ** 2), np.exp(-(t - 60) ** 2), np.sin(t), cos_t,
                                       cos_gust, np.sin(5 * cos_t), 60.0, "s", "h [m]", "consistent")


def test_fig7_zooms_in_on_a_short_gust_only():
    short, long = _fig7(0.17), _fig7(10.0)  # the consistent convention's 0.17 s in 75 s; a gust a seventh of it
    assert len(short.axes) == 4 and len(long.axes) == 2  # the zoom panel and its gust axis
    assert short.axes[0].get_title().endswith("consistent convention")
    lo, hi = short.axes[2].get_xlim()
    assert lo < 60.0 < hi and hi - lo == pytest.approx(8 * 0.17, rel=0.05)


def test_fig3b_names_its_modes_and_keeps_the_flutter_label_inside():
    from gustfmu_physics.flutter import find_flutter, modal_branches
    from gustfmu_physics.parameters import SectionParameters

    p = SectionParameters()
    result = find_flutter(p)
    fig = figures.plot_modal_branches(modal_branches(p, np.linspace(0.5, 45.0, 40)), result, "omega_beta = 60 rad/s")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert len(labels) == 3 and labels[0].startswith("mode 1 (")
    assert "omega_beta = 60 rad/s" in fig.axes[0].get_title()
    fig.canvas.draw()
    note = [t for t in fig.axes[1].texts if t.get_text().startswith("U_F")][0]
    inside = fig.axes[1].get_window_extent()
    box = note.get_window_extent()
    assert inside.x0 <= box.x0 and box.x1 <= inside.x1


def test_plot_refuses_a_missing_folder_and_says_what_it_wrote(tmp_path, capsys):
    assert main(["flutter", "--plot", str(tmp_path / "missing" / "f.png")]) == 2
    assert "the folder" in capsys.readouterr().err and not (tmp_path / "missing").exists()
    assert main(["frequency-response", "--points", "200", "--plot", str(tmp_path / "f4.png")]) == 0
    assert f"wrote {tmp_path / 'f4.png'}" in capsys.readouterr().err
