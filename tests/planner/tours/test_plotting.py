"""The tour plot draws every route and works for explicit instances without coordinates."""
from __future__ import annotations

import numpy as np

from planner.plotting.tours import layout, plot_routes
from planner.tours.tsplib import read_tsp


def test_layout_of_a_matrix_without_coordinates_keeps_its_distances(data_dir):
    inst = read_tsp(data_dir / "tsplib" / "m4_upper_row.tsp")
    assert inst.coords is None
    xy = layout(inst)
    assert xy.shape == (4, 2) and np.isfinite(xy).all()
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    # classical MDS: the nearest pair in the matrix is among the nearest pairs drawn
    assert d[0, 1] <= np.sort(d[np.triu_indices(4, 1)])[2] + 1e-9


def test_plot_routes_draws_one_line_per_route(data_dir):
    import matplotlib.pyplot as plt

    inst = read_tsp(data_dir / "tsplib" / "euc5.tsp")
    fig = plot_routes(inst, [[1, 2], [3, 4]], 0, title="two routes")
    ax = fig.axes[0]
    route_lines = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
    assert len(route_lines) == 2
    x, y = route_lines[0].get_data()
    np.testing.assert_array_equal(np.c_[x, y], inst.coords[[0, 1, 2, 0]])
    plt.close(fig)
