"""Plots of a verification flight, drawn from a :class:`sim.judge.FlightReport` with its log.

matplotlib is imported inside the functions (Agg backend); each returns a Figure.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_clearance", "plot_tracking"]


def _figure(ax):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.6), constrained_layout=True)
    else:
        fig = ax.figure
    return fig, ax


def _need_log(report):
    if report.log is None:
        raise ValueError("report: no flight log (verify(..., keep_log=True) keeps it)")
    return report.log


def plot_clearance(report, ax=None):
    """Measured and analytic centre clearance over time, with d_s and the pass threshold."""
    lg = _need_log(report)
    fig, ax = _figure(ax)
    sim_c = np.where(np.isfinite(lg.clearance_sim), lg.clearance_sim, np.nan)
    analytic = report.analytic_at_samples
    ax.plot(lg.sample_t, analytic, color="0.55", lw=2.2, label="analytic (same positions)")
    ax.plot(
        lg.sample_t,
        sim_c,
        color="tab:blue",
        lw=1.0,
        label=f"PyBullet (probe range {report.probe_range_m:g} m)",
    )
    ax.axhline(report.safe_distance_m, color="tab:green", ls="--", lw=1, label="d_s")
    ax.plot(
        lg.sample_t,
        report.required_at_samples,
        color="tab:red",
        ls=":",
        lw=1.2,
        label="pass threshold d_s - r - local mesh bound",
    )
    if report.first_violation is not None:
        ax.axvline(report.first_violation["t"], color="tab:red", lw=0.8)
    finite = analytic[np.isfinite(analytic)]
    low = min(0.0, float(finite.min()) if finite.size else 0.0)
    # the interesting band: up to a few d_s (the whole curve when it stays lower)
    top = max(4 * report.safe_distance_m, 2 * report.min_clearance_sim_m, report.required_clearance_m + 5.0)
    if finite.size:
        top = min(top, 1.05 * float(finite.max()) + 0.5)
    ax.set_ylim(low - 0.5, top)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("clearance (m)")
    verdict = "PASS" if report.passed else "FAIL"
    ax.set_title(f"{report.world}, {report.follower} at {report.speed_mps:g} m/s: {verdict}")
    ax.legend(fontsize=7, loc="upper right")
    return fig


def plot_tracking(report, ax=None):
    """Distance of the vehicle from its reference over time."""
    lg = _need_log(report)
    fig, ax = _figure(ax)
    big = float(np.max(lg.tracking_error, initial=0.0)) > 1.0
    scale, unit = (1.0, "m") if big else (100.0, "cm")
    ax.plot(lg.t, lg.tracking_error * scale, color="tab:purple", lw=0.9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"tracking error ({unit})")
    ax.set_title(
        f"{report.follower}: RMS {report.tracking_rms_m * scale:.2f} {unit}, "
        f"max {report.tracking_max_m * scale:.2f} {unit}"
    )
    ax.grid(alpha=0.3)
    return fig
