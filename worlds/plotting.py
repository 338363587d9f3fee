"""Plots of worlds: top-down contour map, 3D surface view, 2D circle map.

matplotlib is imported inside the functions only (Agg backend); each function
draws onto ``ax`` when given and returns the Figure.
"""

from __future__ import annotations

import numpy as np

from worlds.model import Cylinder, World2D, World3D

__all__ = ["plot_world_top", "plot_world_3d", "plot_world_2d", "plot_world"]


def _figure(ax, projection=None):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=(6.4, 5.6))
    return fig, fig.add_subplot(111, projection=projection)


def _terrain_grid(world: World3D, n: int = 161):
    from worlds.geometry import terrain_height

    xs = np.linspace(world.bounds_min[0], world.bounds_max[0], n)
    ys = np.linspace(world.bounds_min[1], world.bounds_max[1], n)
    X, Y = np.meshgrid(xs, ys)
    Z = terrain_height(world, np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    return X, Y, Z


def plot_world_top(world: World3D, ax=None, levels: int = 12):
    """Top-down contour map of the terrain with threats (red), start (o) and goal (*)."""
    from matplotlib.patches import Circle as CirclePatch

    fig, ax = _figure(ax)
    X, Y, Z = _terrain_grid(world, n=101)  # 5 m in a 500 m box (161: 10 % more drawing time)
    cs = ax.contourf(X, Y, Z, levels=levels, cmap="terrain")
    ax.contour(X, Y, Z, levels=levels, colors="k", linewidths=0.3)
    fig.colorbar(cs, ax=ax, label="terrain height (m)")
    for i, t in enumerate(world.threats):
        style = (
            dict(fill=True, alpha=0.35, color="red")
            if isinstance(t, Cylinder)
            else dict(fill=False, color="red", linestyle="--", linewidth=1.5)
        )
        ax.add_patch(CirclePatch((t.x, t.y), t.r, **style))
        label = f"T{i}" + (f" z {t.z_min:.0f}-{t.z_max:.0f}" if isinstance(t, Cylinder) else f" z {t.z:.0f}")
        ax.text(t.x, t.y, label, ha="center", va="center", fontsize=7)
    for i, p in enumerate(world.peaks):  # plain text: an annotation's arrow machinery costs
        ax.text(p.x, p.y, f"P{i} {p.h:.0f}", fontsize=7, color="navy")
    ax.plot(*world.start[:2], "go", ms=8, label=f"start z={world.start[2]:.0f}")
    ax.plot(*world.goal[:2], "m*", ms=12, label=f"goal z={world.goal[2]:.0f}")
    ax.plot([world.start[0], world.goal[0]], [world.start[1], world.goal[1]], "k:", lw=1)
    ax.set_xlim(world.bounds_min[0], world.bounds_max[0])
    ax.set_ylim(world.bounds_min[1], world.bounds_max[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"{world.name}: {len(world.peaks)} peaks, {len(world.threats)} threats, "
        f"d_s = {world.safe_distance_m:g} m",
        fontsize=9,
    )
    ax.legend(loc="lower right", fontsize=7)
    return fig


def plot_world_3d(world: World3D, ax=None, facets: int = 32):
    """3D surface view of the terrain with threat volumes, start and goal.

    ``facets``: terrain quads per side (matplotlib builds and depth-sorts one path per quad, the
    largest part of this figure's drawing time: 32 x 32 is 40 % of the quads of its default
    50 x 50, and a 500 m box still shows every peak); threats get 24 around."""
    fig, ax = _figure(ax, projection="3d")
    X, Y, Z = _terrain_grid(world, n=facets + 1)
    ax.plot_surface(X, Y, Z, cmap="terrain", linewidth=0, antialiased=False, alpha=0.85)
    th = np.linspace(0, 2 * np.pi, 25)
    for t in world.threats:
        if isinstance(t, Cylinder):
            zz = np.array([t.z_min, t.z_max])
            TH, ZZ = np.meshgrid(th, zz)
            ax.plot_surface(t.x + t.r * np.cos(TH), t.y + t.r * np.sin(TH), ZZ, color="red", alpha=0.3)
        else:
            u, v = np.meshgrid(th, np.linspace(0, np.pi, 9))
            ax.plot_surface(
                t.x + t.r * np.cos(u) * np.sin(v),
                t.y + t.r * np.sin(u) * np.sin(v),
                t.z + t.r * np.cos(v),
                color="red",
                alpha=0.3,
            )
    ax.scatter(*world.start, color="g", s=40)
    ax.scatter(*world.goal, color="m", s=60, marker="*")
    ax.set_xlim(world.bounds_min[0], world.bounds_max[0])
    ax.set_ylim(world.bounds_min[1], world.bounds_max[1])
    ax.set_zlim(world.bounds_min[2], world.bounds_max[2])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(world.name, fontsize=9)
    return fig


def plot_world_2d(world: World2D, ax=None):
    """2D map: circles (grey, with the d_s band dashed), start, goal, the straight line."""
    from matplotlib.patches import Circle as CirclePatch

    fig, ax = _figure(ax)
    for o in world.obstacles:
        ax.add_patch(CirclePatch((o.x, o.y), o.r, color="0.6"))
        if world.safe_distance_m > 0:
            ax.add_patch(
                CirclePatch(
                    (o.x, o.y),
                    o.r + world.safe_distance_m,
                    fill=False,
                    linestyle="--",
                    color="0.4",
                    linewidth=0.6,
                )
            )
    ax.plot(*world.start, "go", ms=8, label="start")
    ax.plot(*world.goal, "m*", ms=12, label="goal")
    ax.plot([world.start[0], world.goal[0]], [world.start[1], world.goal[1]], "k:", lw=1)
    ax.set_xlim(world.bounds_min[0], world.bounds_max[0])
    ax.set_ylim(world.bounds_min[1], world.bounds_max[1])
    ax.set_aspect("equal")
    ax.set_title(f"{world.name}: {len(world.obstacles)} circles, d_s = {world.safe_distance_m:g}", fontsize=9)
    ax.legend(loc="lower right", fontsize=7)
    return fig


def plot_world(world, ax=None):
    """The natural view of any world: top-down map for 3D, the circle map for 2D."""
    return plot_world_2d(world, ax) if isinstance(world, World2D) else plot_world_top(world, ax)
