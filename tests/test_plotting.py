"""Figures show data: each problem's figure has points in every panel."""

import numpy as np
import pytest

from jaxspmhd import build_setup, write_snapshot
from jaxspmhd.plotting.figures import load_for_plot
from jaxspmhd.plotting.problems import FIGURES


@pytest.mark.parametrize(
    "problem, options",
    [("orszag-tang", {"n": 8, "nz": 6}), ("orszag-tang", {"n": 8, "nz": 0})],
)
def test_problem_figure_has_points_in_every_panel(problem, options, tmp_path):
    setup = build_setup(problem, **options)
    path = write_snapshot(
        tmp_path / "snap.hdf5",
        setup.state,
        setup.config,
        scheme=setup.scheme.name,
        pressure=np.ones(setup.state.n_particles),
        parameters={"problem": problem, "scheme": setup.scheme.name},
    )
    figure = FIGURES[problem](load_for_plot(path))
    panels = [ax for ax in figure.axes if ax.get_xlabel() == "x"]
    assert len(panels) == 3
    for ax in panels:
        shown = len(ax.collections[0].get_offsets())
        assert shown >= setup.state.n_particles // 10, f"{problem}: {shown} points"
