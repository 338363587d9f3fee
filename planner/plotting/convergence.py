"""Convergence curves and box plots of final bests, drawn from saved result tables.

The inputs are plain arrays read back from result files (history columns
``n_evals`` and ``best`` of each run, final bests), never live optimizers.
matplotlib is imported inside the plotting functions (Agg backend).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["best_on_grid", "curve_band", "plot_convergence", "plot_final_boxes", "LOG_FLOOR"]

#: values at or below this are drawn at it on log axes (exact zeros do occur, e.g. f6)
LOG_FLOOR = 1e-30


def best_on_grid(n_evals: np.ndarray, best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Best-so-far of one run at the evaluation counts ``grid`` (a step function).

    Parameters
    ----------
    n_evals : ndarray of int, shape (n_rows,)
        Evaluations at each history row (increasing).
    best : ndarray, shape (n_rows,)
        Best-so-far at each row.
    grid : ndarray, shape (n_grid,)

    Returns
    -------
    ndarray, shape (n_grid,)
        The best known after ``grid[g]`` evaluations; ``inf`` before the first
        row and ``best[-1]`` after the run ended.
    """
    n_evals = np.asarray(n_evals, dtype=float)
    best = np.asarray(best, dtype=float)
    idx = np.searchsorted(n_evals, np.asarray(grid, dtype=float), side="right") - 1
    out = np.where(idx >= 0, best[np.clip(idx, 0, None)], np.inf)
    return out


def curve_band(runs: Sequence[tuple[np.ndarray, np.ndarray]], n_points: int = 200):
    """Median and inter-quartile band of best-so-far over runs.

    Parameters
    ----------
    runs : sequence of (n_evals, best) pairs
        One history per run.
    n_points : int
        Grid points, log-spaced from the first row to the largest final count.

    Returns
    -------
    grid : ndarray, shape (n_points,)
    median, q25, q75 : ndarray, shape (n_points,)
    """
    if not runs:
        raise ValueError("curve_band: no runs")
    first = min(float(np.asarray(e)[0]) for e, _ in runs)
    last = max(float(np.asarray(e)[-1]) for e, _ in runs)
    grid = np.unique(np.geomspace(max(first, 1.0), max(last, first, 1.0), n_points))
    M = np.array([best_on_grid(e, b, grid) for e, b in runs])
    with np.errstate(invalid="ignore"):
        q25, median, q75 = np.percentile(M, [25, 50, 75], axis=0)
    return grid, median, q25, q75


def _figure(ax):
    """(Figure, Axes): ``ax``'s figure, or a new Agg figure."""
    if ax is not None:
        return ax.figure, ax
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(6.4, 4.2))


def plot_convergence(
    curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]],
    title: str = "",
    ax=None,
    log_x: bool = False,
):
    """Median best-so-far against evaluations with an IQR band, one line per optimizer.

    Parameters
    ----------
    curves : mapping label -> sequence of (n_evals, best)
    title : str
    ax : matplotlib Axes, optional
        Draw here; otherwise a new Figure.
    log_x : bool
        Logarithmic evaluation axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax)
    import matplotlib.pyplot as plt

    colors = plt.get_cmap("tab20")(np.arange(20))  # 20 distinct colours; styles cycle on top
    styles = ("-", "--", "-.", ":")
    for i, (label, runs) in enumerate(curves.items()):
        if not runs:
            continue
        grid, med, q25, q75 = curve_band(runs)
        (line,) = ax.plot(
            grid,
            np.maximum(med, LOG_FLOOR),
            label=label,
            lw=1.4,
            color=colors[(2 * i) % 20 + (i // 10) % 2],
            ls=styles[i % len(styles)],
        )
        ax.fill_between(
            grid,
            np.maximum(q25, LOG_FLOOR),
            np.maximum(q75, LOG_FLOOR),
            color=line.get_color(),
            alpha=0.18,
            lw=0,
        )
    ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel("function evaluations")
    ax.set_ylabel("best so far (median, IQR band)")
    ax.set_title(title)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def plot_final_boxes(finals: Mapping[str, Sequence[float]], title: str = "", ax=None):
    """Box plots of the final best of every run, one box per optimizer, log y.

    Parameters
    ----------
    finals : mapping label -> sequence of final bests
    title : str
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax)
    labels = [k for k, v in finals.items() if len(v)]
    data = [np.maximum(np.asarray(finals[k], dtype=float), LOG_FLOOR) for k in labels]
    ax.boxplot(data, tick_labels=labels, showfliers=True)
    ax.set_yscale("log")
    ax.set_ylabel("final best")
    ax.set_title(title)
    ax.tick_params(axis="x", labelrotation=45, labelsize=7)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig
