"""Plots of 2D plans, drawn from plan objects (:class:`planner.paths.plan.WaypointPlan`, e.g.
``load_plan("plan.json")``; matplotlib imported inside, Agg).

* :func:`plot_plan2d` - the map: obstacles and their d_s margins, the perpendicular lines of the
  SE-line model, the planned path, the exact optimum and the encoding optimum;
* :func:`plot_convergence2d` - best cost against evaluations, with the two references;
* :func:`save_plan_figures` - both as PNG files, written atomically.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_plan2d", "plot_convergence2d", "save_plan_figures"]


def _figure(ax, size):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=size)
    return ax.figure, ax


def plot_plan2d(plan, ax=None, show_lines: bool = True, show_plan: bool = True):
    """The map of a 2D plan.

    Parameters
    ----------
    plan : WaypointPlan
        Its ``info`` may hold the references (``optimum_path``, ``encoding_optimum_waypoints``,
        ``gap_percent``, ``model``) that ``ibso plan path2d`` writes.
    ax : matplotlib Axes, optional
        Draw onto it; otherwise a new figure.
    show_lines : bool
        Draw the perpendicular lines l_i (the part inside the world rectangle).
    show_plan : bool
        Draw the plan's own path (off to overlay several paths on one map).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle as CirclePatch

    from planner.paths.path2d import SELineProblem

    fig, ax = _figure(ax, (7, 7))
    world = plan.world
    info = plan.info
    ds = float(world.safe_distance_m)
    for o in world.obstacles:
        ax.add_patch(CirclePatch((o.x, o.y), o.r, facecolor="0.55", edgecolor="0.3", lw=0.8))
        if ds > 0:
            ax.add_patch(CirclePatch((o.x, o.y), o.r + ds, fill=False, edgecolor="0.45", lw=0.6, ls="--"))
    model = info.get("model") or {}
    W = plan.waypoints
    if show_lines:
        prob = SELineProblem(world, int(model.get("n_lines", len(W) - 2)))
        lo = prob.decode(prob.lb)[1:-1]
        hi = prob.decode(prob.ub)[1:-1]
        for a, b in zip(lo, hi):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="tab:blue", lw=0.4, alpha=0.35)
    opt = info.get("optimum_path")
    if opt and opt.get("polyline"):
        P = np.asarray(opt["polyline"])
        ax.plot(
            P[:, 0],
            P[:, 1],
            color="tab:green",
            lw=2.2,
            alpha=0.8,
            label=f"exact optimum {opt['length_m']:.2f} m",
        )
    enc = info.get("encoding_optimum_waypoints")
    if enc:
        P = np.asarray(enc)
        ax.plot(
            P[:, 0],
            P[:, 1],
            color="tab:purple",
            lw=1.0,
            ls=":",
            label=f"encoding optimum {info['encoding_optimum_m']:.2f} m",
        )
    gap = info.get("gap_percent")
    label = f"{plan.optimizer or 'plan'} {plan.length_m:.2f} m"
    if gap is not None:
        label += f" (+{gap:.2f} %)"
    if not plan.feasible:
        label += ", COLLIDES"
    if show_plan:
        ax.plot(W[:, 0], W[:, 1], "-o", color="tab:red", lw=1.4, ms=2.5, label=label)
    ax.plot(*world.start, "k^", ms=8)
    ax.plot(*world.goal, "k*", ms=11)
    ax.set_xlim(world.bounds_min[0], world.bounds_max[0])
    ax.set_ylim(world.bounds_min[1], world.bounds_max[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{world.name}: SE-line model, D = {model.get('n_lines', len(W) - 2)}")
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_convergence2d(plan, ax=None):
    """Best optimizer cost against evaluations, with the exact and encoding optima.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax, (7, 4))
    if plan.history is None:
        raise ValueError("plot_convergence2d: the plan has no history")
    info = plan.info
    n = np.asarray(plan.history.n_evals, dtype=float)
    best = np.where(np.isfinite(plan.history.best), plan.history.best, np.nan)
    ax.plot(n, best, color="tab:red", label=f"{plan.optimizer or ''} best cost")
    if info.get("optimum_length_m") is not None:
        ax.axhline(info["optimum_length_m"], color="tab:green", ls="--", label="exact optimum")
    if info.get("encoding_optimum_m") is not None:
        ax.axhline(info["encoding_optimum_m"], color="tab:purple", ls=":", label="encoding optimum")
    finite = best[np.isfinite(best)]
    if finite.size:
        ref = info.get("optimum_length_m") or finite[-1]
        ax.set_ylim(0.98 * min(ref, finite.min()), min(finite.max(), 1.6 * ref))
    ax.set_xlabel("evaluations")
    ax.set_ylabel("cost (m)")
    ax.set_title("convergence")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def save_plan_figures(plan, out_dir) -> list[Path]:
    """Write ``path2d.png`` and ``convergence.png`` into ``out_dir``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from kernel.files import atomic_write

    out = Path(out_dir)
    paths = []
    draws: list[tuple[str, Callable[..., Any]]] = [("path2d.png", plot_plan2d)]
    if plan.history is not None:
        draws.append(("convergence.png", plot_convergence2d))
    for name, draw in draws:
        fig = draw(plan)
        try:
            paths.append(atomic_write(out / name, partial(fig.savefig, format="png", dpi=120)))
        finally:
            plt.close(fig)
    return paths
