"""Figures of 3D plans, drawn from plan objects (:class:`planner.paths.plan.BSplinePlan`, e.g.
``load_plan("plan.json")``): the 3D view, the top-down route over terrain contours with threats,
and convergence against evaluations.

matplotlib is imported inside the functions (Agg backend); each returns a Figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path

import numpy as np

__all__ = [
    "plot_plan_3d",
    "plot_plan_top",
    "plot_plan_convergence",
    "plot_routes_top",
    "plot_length_boxes",
    "save_plan_figures",
]


def _curve(plan, n: int = 400) -> np.ndarray:
    return plan.curve(np.linspace(0.0, 1.0, n))


def _label(plan) -> str:
    ok = "feasible" if plan.feasible else "INFEASIBLE"
    return (
        f"{plan.optimizer or '?'} seed {plan.seed}: {plan.length_m:.1f} m, "
        f"d_min {plan.min_clearance_m:.2f} m ({ok})"
    )


def _axes(ax):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=(6.4, 4.2))
    return fig, fig.add_subplot(111)


def plot_plan_3d(plan, ax=None):
    """The world in 3D with the planned curve and its control polygon."""
    from worlds.plotting import plot_world_3d

    fig = plot_world_3d(plan.world, ax=ax)
    ax = fig.axes[0] if ax is None else ax
    C = _curve(plan)
    P = plan.control_points
    ax.computed_zorder = False  # draw the path over the terrain, not hidden behind it
    for coll in ax.collections:
        coll.set_alpha(0.55)
    ax.plot(C[:, 0], C[:, 1], C[:, 2], color="b", lw=2, label="path", zorder=10)
    ax.plot(P[:, 0], P[:, 1], P[:, 2], "k--o", ms=3, lw=0.7, label="control polygon")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(_label(plan), fontsize=8)
    return fig


def plot_plan_top(plan, ax=None):
    """Top-down route over the terrain contours with threats, start and goal."""
    return plot_routes_top(plan.world, {_label(plan): _curve(plan)}, ax=ax, ctrl=plan.control_points)


def plot_routes_top(world, routes: Mapping[str, np.ndarray], ax=None, ctrl=None):
    """Several routes ``label -> points (m, 3)`` over one world's contour map."""
    from worlds.plotting import plot_world_top

    fig = plot_world_top(world, ax=ax)
    ax = fig.axes[0] if ax is None else ax
    for label, C in routes.items():
        C = np.asarray(C, float)
        ax.plot(C[:, 0], C[:, 1], lw=1.8, label=label)
    if ctrl is not None:
        ax.plot(ctrl[:, 0], ctrl[:, 1], "k--o", ms=3, lw=0.6, label="control polygon")
    ax.legend(loc="lower right", fontsize=6)
    return fig


def plot_plan_convergence(plan, ax=None):
    """Best cost (and population mean) against evaluations for one plan."""
    fig, ax = _axes(ax)
    if plan.history is None:
        raise ValueError("plot_plan_convergence: the plan has no history")
    h = plan.history
    n = np.asarray(h.n_evals, float)
    best = np.where(np.isfinite(h.best), h.best, np.nan)
    mean = np.where(np.isfinite(h.mean), h.mean, np.nan)
    ax.plot(n, best, lw=1.6, label="best cost")
    ax.plot(n, mean, lw=0.8, alpha=0.6, label="population mean")
    finite = best[np.isfinite(best)]
    if finite.size:
        top = np.nanpercentile(np.r_[finite, mean[np.isfinite(mean)]], 90)
        ax.set_ylim(finite.min() * 0.98, max(top, finite.min() * 1.2))
    ax.axhline(plan.length_m, color="k", lw=0.6, ls=":", label="final length")
    ax.set_xlabel("function evaluations")
    ax.set_ylabel("cost (m: length + penalty)")
    ax.set_title(_label(plan), fontsize=8)
    ax.legend(fontsize=7)
    return fig


def save_plan_figures(plan, out_dir) -> list[Path]:
    """Write ``path3d.png``, ``top.png`` and ``convergence.png`` into ``out_dir`` atomically."""
    from kernel.files import atomic_write

    out_dir = Path(out_dir)
    written = []
    draws = [("path3d.png", plot_plan_3d), ("top.png", plot_plan_top)]
    if plan.history is not None:
        draws.append(("convergence.png", plot_plan_convergence))
    for name, draw in draws:
        fig = draw(plan)
        # zlib level 1: a third of the encoding time of the default 6 for ~15 % larger files
        written.append(
            atomic_write(
                out_dir / name, partial(fig.savefig, format="png", dpi=110, pil_kwargs={"compress_level": 1})
            )
        )
    return written


def plot_length_boxes(finals: Mapping[str, Sequence[float]], title: str = "", ax=None):
    """Box plot of final path lengths per optimizer (linear axis)."""
    fig, ax = _axes(ax)
    labels = [k for k, v in finals.items() if len(v)]
    ax.boxplot([np.asarray(finals[k], float) for k in labels], tick_labels=labels)
    ax.set_ylabel("path length (m)")
    ax.set_title(title, fontsize=9)
    return fig
