"""Figures of missions, drawn from :class:`planner.missions.planfile.MissionPlan` objects (what
``plan_mission`` returns and :func:`planner.missions.planfile.load_mission_plan` reads): the
top-down map with every route, the 3D view, and an animation of a flown fleet (GIF, headless).

matplotlib is imported inside the functions (Agg backend); each returns a Figure (the animation
writes its file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_mission_top", "plot_mission_3d", "save_mission_figures", "animate_fleet"]

COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:cyan",
    "tab:olive",
)


def _world(plan):
    return plan.mission.world


def _curve(path, n: int = 1500) -> np.ndarray:
    return path.curve(np.linspace(0.0, 1.0, n))


def _targets(plan) -> np.ndarray:
    return np.array([t.position for t in plan.mission.targets], float)


def _title(plan) -> str:
    m, lengths = plan.mission, plan.lengths_m
    return (
        f"{m.name}: {plan.n_vehicles} vehicles, {m.n_targets} targets, {m.objective}: total "
        f"{sum(lengths):.0f} m, longest {max(lengths):.0f} m"
    )


def plot_mission_top(plan, ax=None):
    """Every vehicle's route over the terrain contours, with the depot and the targets."""
    from worlds.plotting import plot_world_top

    fig = plot_world_top(_world(plan), ax=ax)
    ax = fig.axes[0] if ax is None else ax
    for v, (curve, takeoff) in enumerate(zip(plan.curves, plan.takeoff_s)):
        C = _curve(curve)
        ax.plot(
            C[:, 0],
            C[:, 1],
            lw=1.6,
            color=COLORS[v % len(COLORS)],
            label=f"vehicle {v}: {curve.length_m:.0f} m, take-off {takeoff:.1f} s",
        )
    T = _targets(plan)
    ax.plot(T[:, 0], T[:, 1], "kx", ms=6, label="targets")
    for t in plan.mission.targets:
        ax.annotate(t.name, t.position[:2], fontsize=6, xytext=(3, 3), textcoords="offset points")
    d = plan.mission.depot
    ax.plot(d[0], d[1], "ks", ms=8, label="depot")
    handles = [
        h for h in ax.get_legend_handles_labels()[0] if not h.get_label().startswith(("start", "goal"))
    ]  # start = goal = the depot
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=6)
    fig.subplots_adjust(bottom=0.22)
    ax.set_title(_title(plan), fontsize=8)
    return fig


def plot_mission_3d(plan, ax=None):
    """The world in 3D with every route, the depot and the targets."""
    from worlds.plotting import plot_world_3d

    fig = plot_world_3d(_world(plan), ax=ax)
    ax = fig.axes[0] if ax is None else ax
    ax.computed_zorder = False
    for coll in ax.collections:
        coll.set_alpha(0.5)
    for v, curve in enumerate(plan.curves):
        C = _curve(curve)
        ax.plot(
            C[:, 0], C[:, 1], C[:, 2], lw=1.6, color=COLORS[v % len(COLORS)], label=f"vehicle {v}", zorder=10
        )
    T = _targets(plan)
    ax.scatter(T[:, 0], T[:, 1], T[:, 2], c="k", marker="x", s=18, zorder=11)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(_title(plan), fontsize=8)
    return fig


def save_mission_figures(plan, out_dir) -> list[Path]:
    """``top.png`` and ``view3d.png`` into ``out_dir`` (atomically)."""
    from kernel.files import atomic_write

    out = []
    for name, draw in (("top.png", plot_mission_top), ("view3d.png", plot_mission_3d)):
        fig = draw(plan)

        def save(p: Path, fig=fig) -> None:
            fig.savefig(p, format="png", dpi=110)

        out.append(atomic_write(Path(out_dir) / name, save))
    return out


def _fleet_frames(ax, t: np.ndarray, position: np.ndarray, idx: np.ndarray):
    """The frame function of :func:`animate_fleet`: frame ``f`` shows step ``idx[f]``, each
    vehicle a dot with a trail over the last 8 frames, and the clock."""
    M = position.shape[1]
    dots = [ax.plot([], [], "o", color=COLORS[v % len(COLORS)], ms=6, mec="k")[0] for v in range(M)]
    trails = [ax.plot([], [], "-", color=COLORS[v % len(COLORS)], lw=3, alpha=0.6)[0] for v in range(M)]
    clock = ax.text(
        0.02, 0.97, "", transform=ax.transAxes, fontsize=8, va="top", bbox=dict(fc="w", alpha=0.7)
    )

    def draw(f):
        k = idx[f]
        lo = idx[max(0, f - 8)]
        for v in range(M):
            p = position[k, v]
            dots[v].set_data([p[0]], [p[1]]) if np.isfinite(p[0]) else dots[v].set_data([], [])
            tr = position[lo : k + 1, v]
            tr = tr[np.isfinite(tr[:, 0])]
            trails[v].set_data(tr[:, 0], tr[:, 1])
        clock.set_text(f"t = {t[k]:6.1f} s")
        return dots + trails + [clock]

    return draw


def animate_fleet(
    plan,
    t: np.ndarray,
    position: np.ndarray,
    path,
    fps: int = 10,
    speedup: float = 10.0,
    max_frames: int = 400,
) -> Path:
    """A GIF of a flown fleet over the top-down map: each vehicle a dot with a fading trail.

    Parameters
    ----------
    t : ndarray, shape (K,)
    position : ndarray, shape (K, M, 3)
        NaN while a vehicle is not airborne.
    speedup : float
        Simulated seconds per real second (fewer frames when ``max_frames`` binds).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.animation import FuncAnimation, PillowWriter

    from kernel.files import atomic_write

    fig = plot_mission_top(plan)
    n_frames = int(min(max_frames, max(2, t[-1] * fps / speedup)))
    draw = _fleet_frames(fig.axes[0], t, position, np.linspace(0, len(t) - 1, n_frames).astype(int))
    anim = FuncAnimation(fig, draw, frames=n_frames, blit=False)

    def write(tmp: Path) -> None:  # Pillow picks the format from the suffix
        gif = tmp.with_name(tmp.name + ".gif")
        try:
            anim.save(gif, writer=PillowWriter(fps=fps), dpi=80)
            gif.replace(tmp)
        finally:
            gif.unlink(missing_ok=True)

    return atomic_write(Path(path), write)
