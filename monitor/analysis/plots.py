"""The paper's figures from a log: trajectories with each part's initial positions in grey and the
leader's path dashed (Figs. 4 and 5: the first quarter of the run, then the other three), and
the links over time with λ2 below (Fig. 6). matplotlib (the `plots` extra), Agg backend."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tether.errors import TetherError
from tether.monitor.analysis.inspect import Series

FIG4, FIG5, FIG6 = "fig4-trajectories.png", "fig5-trajectories.png", "fig6-links.png"
PARTS = 4


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise TetherError("plots need matplotlib: pip install 'tether[plots]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _bounds(series: Series) -> list[tuple[int, int]]:
    """Frame index ranges of the parts: the first quarter of the ticks, then three more."""
    ticks = np.asarray(series.frame_ticks)
    edges = [int(np.searchsorted(ticks, ticks[-1] * k / PARTS)) for k in range(PARTS)] + [len(ticks) - 1]
    return [(a, max(b, a + 1)) for a, b in zip(edges, edges[1:])]


def _part(ax, series: Series, frames: np.ndarray, lo: int, hi: int, title: str) -> None:
    from matplotlib.collections import LineCollection

    part = frames[lo : hi + 1]
    ticks = series.frame_ticks[lo], series.frame_ticks[hi]
    paths = np.swapaxes(part[:, :, :2], 0, 1)
    ax.add_collection(LineCollection(list(paths), colors="tab:blue", linewidths=0.4, alpha=0.45))
    ax.scatter(*part[0, :, :2].T, s=14, c="0.65", edgecolors="0.45", linewidths=0.4, zorder=3, label="initial")
    ax.scatter(*part[-1, :, :2].T, s=14, c="tab:blue", edgecolors="k", linewidths=0.4, zorder=4, label="final")
    if series.leader >= 0 and series.leader_path:
        path = np.asarray(series.leader_path)[ticks[0] : ticks[1] + 1]
        ax.plot(path[:, 0], path[:, 1], "k--", linewidth=1.1, label="leader", zorder=5)
        ax.plot(*path[-1, :2], marker="*", color="tab:orange", markersize=11, markeredgecolor="k", zorder=6)
    ax.set_title(f"{title}: iterations {ticks[0]}–{ticks[1]}", fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x (units)")
    ax.set_ylabel("y (units)")
    ax.grid(True, linewidth=0.3, alpha=0.5)


def stacked(frames: list) -> np.ndarray:
    """(T, N, dim) positions of frames of a growing group (§VII): NaN where a robot was not in it."""
    robots = max(len(f) for f in frames)
    return np.stack([np.vstack([f, np.full((robots - len(f), f.shape[1]), np.nan)]) for f in frames])


def trajectories(series: Series, out: Path, name: str) -> list[Path]:
    plt = _pyplot()
    frames = stacked(series.frames)
    parts = _bounds(series)
    robots = frames.shape[1]
    note = " (x–y projection)" if series.dim == 3 else ""
    fig, ax = plt.subplots(figsize=(7, 6), dpi=130)
    _part(ax, series, frames, *parts[0], "Fig. 4")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{name}: navigation of {robots} robots{note} (grey: initial positions)", fontsize=11)
    fig.tight_layout()
    first = out / FIG4
    fig.savefig(first)
    plt.close(fig)
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.6), dpi=130)
    for ax, (lo, hi), label in zip(axes, parts[1:], "abc"):
        _part(ax, series, frames, lo, hi, f"Fig. 5({label})")
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{name}: navigation of {robots} robots, continued{note}", fontsize=11)
    fig.tight_layout()
    rest = out / FIG5
    fig.savefig(rest)
    plt.close(fig)
    return [first, rest]


def links(series: Series, out: Path, name: str, robots: int) -> Path:
    """Fig. 6: links over time; below, λ2 and the links broken at each tick."""
    plt = _pyplot()
    fig, (top, middle, bottom) = plt.subplots(
        3, 1, figsize=(8, 7), dpi=130, sharex=True, gridspec_kw={"height_ratios": [3, 1.3, 1]}
    )
    ticks = np.asarray(series.ticks)
    top.plot(ticks, series.links, color="tab:blue", linewidth=1.0, label="links")
    if robots > 1:
        top.axhline(
            robots * (robots - 1) / 2,
            color="0.5",
            linestyle=":",
            linewidth=1,
            label=f"maximum N(N−1)/2 = {robots * (robots - 1) // 2}",
        )
    split = np.asarray(series.components) > 1
    for ax in (top, middle, bottom):
        if split.any():
            ax.fill_between(
                ticks, 0, 1, where=split, color="tab:red", alpha=0.15, linewidth=0, transform=ax.get_xaxis_transform()
            )
        ax.grid(True, linewidth=0.3, alpha=0.5)
    top.set_ylabel("links")
    top.set_title(
        f"{name}: connectivity of the group of {robots} robots (Fig. 6)"
        + (" — shaded: disconnected" if split.any() else ""),
        fontsize=11,
    )
    top.legend(loc="lower right", fontsize=8)
    if len(set(series.members)) > 1:  # an open group (§VII): the robots beside the links
        count = top.twinx()
        count.step(series.member_ticks, series.members, color="tab:orange", where="post", linewidth=1.0)
        count.set_ylabel("robots in the group", color="tab:orange")
    middle.plot(series.lambda2_ticks, series.lambda2, color="tab:green", linewidth=0.8)
    middle.set_ylabel("λ2")
    breaks = np.asarray(series.breaks)
    bottom.vlines(ticks[breaks > 0], 0, breaks[breaks > 0], color="tab:red", linewidth=0.6)
    bottom.set_ylim(bottom=0)
    bottom.set_ylabel("breaks")
    bottom.set_xlabel("iteration")
    fig.tight_layout()
    path = out / FIG6
    fig.savefig(path)
    plt.close(fig)
    return path


def figures(series: Series, summary: dict, out: str | Path) -> list[Path]:
    """Write the figures into `out`; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if not series.frames or not series.ticks:
        raise TetherError(f"{summary['file']} holds no states to plot")
    name = summary.get("scenario") or summary.get("run") or "run"
    robots = max(series.members, default=0) or int(summary.get("robots") or 0)  # an open group's most (§VII)
    return [*trajectories(series, out, name), links(series, out, name, robots)]


FIG6_COMPARE = "fig6-compare.png"


def compare(runs: list[tuple[str, Series]], out: str | Path, title: str = "links over time") -> Path:
    """Fig. 6 of several runs on one axis (e.g. one per bound mode); labels name each run. Below,
    the links broken so far and the leader's distance to the group's centroid (how well the
    group keeps up with it)."""
    plt = _pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig, (top, middle, bottom) = plt.subplots(
        3, 1, figsize=(8, 7.5), dpi=130, sharex=True, gridspec_kw={"height_ratios": [3, 1.2, 1.2]}
    )
    for label, series in runs:
        ticks = np.asarray(series.ticks)
        top.plot(ticks, series.links, linewidth=1.0, label=label)
        middle.plot(ticks, np.cumsum(series.breaks), linewidth=1.0, label=label)
        if series.leader >= 0 and series.frames:
            frames = stacked(series.frames)
            lag = np.linalg.norm(frames[:, series.leader] - np.nanmean(frames, axis=1), axis=1)
            bottom.plot(series.frame_ticks, lag, linewidth=1.0, label=label)
    top.set_ylabel("links")
    top.set_title(title, fontsize=11)
    top.legend(loc="lower right", fontsize=8)
    middle.set_ylabel("links broken\n(cumulative)")
    bottom.set_ylabel("leader to\ncentroid (units)")
    bottom.set_ylim(bottom=0)
    bottom.set_xlabel("iteration")
    for ax in (top, middle, bottom):
        ax.grid(True, linewidth=0.3, alpha=0.5)
    fig.tight_layout()
    path = out / FIG6_COMPARE
    fig.savefig(path)
    plt.close(fig)
    return path
