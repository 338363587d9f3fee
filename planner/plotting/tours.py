"""PNG of a TSP tour or MTSP routes (matplotlib imported inside the functions, Agg backend)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_routes", "layout"]


def layout(inst) -> np.ndarray:
    """City positions for drawing: the instance's coordinates, else classical MDS of its matrix.

    Returns
    -------
    ndarray, shape (n, 2)
    """
    if inst.coords is not None:
        return np.asarray(inst.coords, dtype=float)
    W = inst.weights.astype(float)
    n = len(W)
    J = np.eye(n) - 1.0 / n
    B = -0.5 * J @ (W**2) @ J
    vals, vecs = np.linalg.eigh(B)
    top = np.argsort(vals)[::-1][:2]
    return vecs[:, top] * np.sqrt(np.maximum(vals[top], 0.0))


def plot_routes(inst, routes, depot: int = 0, ax=None, title: str | None = None):
    """Draw 0-based ``routes`` (depot excluded) of ``inst``; one colour per salesman.

    Parameters
    ----------
    inst : planner.tours.tsplib.Instance
    routes : list of list of int
    depot : int
    ax : matplotlib Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xy = layout(inst)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6))
    else:
        fig = ax.figure
    colours = plt.get_cmap("tab10")
    for k, r in enumerate(routes):
        seq = np.r_[depot, np.asarray(r, dtype=int), depot]
        ax.plot(
            xy[seq, 0],
            xy[seq, 1],
            "-",
            lw=1.2,
            color=colours(k % 10),
            label=f"route {k + 1}" if len(routes) > 1 else None,
        )
    ax.plot(xy[:, 0], xy[:, 1], "o", ms=3, color="black")
    ax.plot(xy[depot, 0], xy[depot, 1], "s", ms=8, color="red", label="depot")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title, fontsize=9)
    if len(routes) > 1:
        ax.legend(fontsize=7, loc="best")
    if inst.coords is None:
        ax.set_xlabel("(layout from the distance matrix, MDS)")
    return fig
