"""Pictures of a scalability study or sweep (paper §V): makespan against robots with the quadratic
fit, each robot's time per behaviour, stacked, for every run (the paper's behaviour figure), and
the speed-up against the ideal, one panel per feed configuration (issue 13)."""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence

import numpy as np

from .sim import BEHAVIOUR_COLOURS, stack_behaviours

_HOUR = 3600.0


def _feeds(study) -> str:
    return getattr(study, "feeds", "corner")


def _label(study, with_feeds: bool = False) -> str:
    """``structure (N blocks)``, and the feed configuration when asked or not the default corner."""
    return f"{study.structure} ({study.blocks} blocks)" + (
        f", feeds {_feeds(study)}" if with_feeds or _feeds(study) != "corner" else "")


def plot_scalability(studies, *, reference: Mapping[int, float] | None = None,
                     reference_label: str = "SMAC authors' simulator, pyramid (ticks)", title: str | None = None):
    """Makespan (h) against robot count for one `StudyResult` or several (one colour each): every
    completed run as a dot, failed runs as red crosses at the time they stopped, the mean per
    count, and the least-squares quadratic. ``reference`` (robots -> steps) is drawn on a second
    axis, e.g. `SMAC_PYRAMID_STEPS`. Returns the Figure."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    studies = [studies] if not isinstance(studies, Sequence) else list(studies)
    several_feeds = len({_feeds(st) for st in studies}) > 1
    fig, ax = plt.subplots(figsize=(7, 4.5))
    failed_label = "did not complete"
    for k, study in enumerate(studies):
        colour = f"C{k}"
        done = [r for r in study.runs if r.success]
        ax.plot([r.robots for r in done], [r.makespan_s / _HOUR for r in done], "o", color=colour, alpha=0.5,
                label=_label(study, several_feeds) + ("" if done else ": no run completed"))
        counts = [n for n in study.robot_counts if study.makespan_s(n).size]
        ax.plot(counts, [study.makespan_s(n).mean() / _HOUR for n in counts], "s", color=colour, mfc="none")
        fit = study.fit
        if fit is not None and counts:
            x = np.linspace(min(counts), max(counts), 200)
            ax.plot(x, fit(x) / _HOUR, "-", color=colour, lw=1.2, label=f"fit: {fit.formula(_HOUR)} h")
        for r in (r for r in study.runs if not r.success and np.isfinite(r.makespan_s)):  # refused: no time
            ax.plot(r.robots, r.makespan_s / _HOUR, "x", color="red", ms=9, label=failed_label)
            failed_label = None
    ax.set_xlabel("robots")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("makespan (simulated h)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if reference:
        twin = ax.twinx()
        xs = sorted(reference)
        handles += twin.plot(xs, [reference[n] for n in xs], "D--", color="0.35", ms=5, lw=0.8)
        labels.append(reference_label)
        twin.set_ylabel("SMAC authors' simulator steps (ticks)")
        twin.set_ylim(bottom=0)
    ax.legend(handles, labels, fontsize=8, loc="best")
    ax.set_title(title or "makespan against robots, quadratic least-squares fit (paper §V)")
    fig.tight_layout()
    return fig


def plot_behaviours(study, *, seeds: Sequence[int] | None = None, title: str | None = None):
    """Stacked simulated hours per behaviour for every robot of every run (of ``seeds``, default all),
    runs side by side with a gap, like the paper's behaviour-time figure. Several studies (a
    sequence): one panel each, one above the other. Returns the Figure."""
    import matplotlib.pyplot as plt

    studies = list(study) if isinstance(study, Sequence) else [study]
    picked = [[r for r in st.runs if seeds is None or r.seed in seeds] for st in studies]
    width = max(6.0, max(0.28 * sum(len(r.per_robot) + 1 for r in runs) for runs in picked))
    fig, axes = plt.subplots(len(studies), 1, figsize=(min(width, 22.0), 4.5 * len(studies)), squeeze=False)
    several_feeds = len({_feeds(st) for st in studies}) > 1
    for ax, st, runs in zip(axes[:, 0], studies, picked):
        _behaviour_panel(ax, st, runs)
        with_feeds = several_feeds or _feeds(st) != "corner"
        ax.set_title(title if title and len(studies) == 1 else
                     f"{st.structure}{', feeds ' + _feeds(st) if with_feeds else ''}: time per behaviour per robot")
    if title and len(studies) > 1:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _behaviour_panel(ax, study, runs) -> None:
    x, ticks, groups, top = 0.0, [], [], 0.0
    refused = [r for r in runs if not r.per_robot]  # refused at plan time: no robot ever moved
    if refused and len(refused) == len(runs):
        reason = textwrap.fill(f"no run was planned: {refused[0].failure or 'refused'}", 80, max_lines=4)
        ax.text(0.5, 0.5, reason, transform=ax.transAxes, ha="center", va="center", fontsize=8, color="red")
        ax.set_xticks([])
    for run in (r for r in runs if r.per_robot):
        xs = x + np.arange(len(run.per_robot))
        bottom = stack_behaviours(ax, xs, run.per_robot, width=0.85, legend=not ticks)  # label the first bars
        top = max(top, float(bottom.max(initial=0.0)))
        ticks += [(xi, f"R{r.id}") for xi, r in zip(xs, run.per_robot)]
        mark = "" if run.success else " (failed)"
        groups.append((xs.mean(), f"{run.robots} robot{'s' * (run.robots > 1)}"
                       + (f", seed {run.seed}" if len({r.seed for r in runs}) > 1 else "") + mark))
        x = xs[-1] + 2.0
    ax.set_xticks([t for t, _ in ticks], [label for _, label in ticks],
                  fontsize=7 if len(ticks) < 20 else 5, rotation=0 if len(ticks) < 20 else 90)
    for centre, label in groups:
        ax.annotate(label, (centre, 0), xytext=(0, -24), textcoords="offset points", xycoords=("data", "axes fraction"),
                    ha="center", va="top", fontsize=8)
    ax.set_ylabel("time (simulated h)")
    ax.set_ylim(0, 1.15 * top or 1.0)  # headroom for the legend
    if groups and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, ncols=len(BEHAVIOUR_COLOURS), loc="upper right")


def plot_speedup(studies, *, baseline: int | None = None, title: str | None = None):
    """Speed-up against the ideal, one panel per feed configuration: for each structure, the mean
    makespan of the completed runs with ``baseline`` robots (default: the fewest that completed)
    over the mean with n robots, and the ideal n / baseline (dashed). Counts without a completed run
    are left out. ``studies``: one `StudyResult` or several (e.g. `SweepResult.studies`). Returns
    the Figure."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    studies = [studies] if not isinstance(studies, Sequence) else list(studies)
    feeds = list(dict.fromkeys(_feeds(st) for st in studies))
    structures = list(dict.fromkeys(st.structure for st in studies))
    fig, axes = plt.subplots(1, max(1, len(feeds)), figsize=(4.8 * max(1, len(feeds)) + 0.6, 4.3),
                             squeeze=False, sharey=True)
    for ax, feed in zip(axes[0], feeds):
        top = 1.0
        for st in (st for st in studies if _feeds(st) == feed):
            counts = [n for n in st.robot_counts if st.makespan_s(n).size]
            if not counts:
                continue
            base = baseline if baseline in counts else counts[0]
            t0 = st.makespan_s(base).mean()
            xs = np.array(counts, dtype=float)
            ys = np.array([t0 / st.makespan_s(n).mean() for n in counts])
            colour = f"C{structures.index(st.structure)}"
            ax.plot(xs, ys, "o-", color=colour, label=f"{st.structure} ({st.blocks} blocks), over {base}")
            for x, y in zip(xs, ys):
                ax.annotate(f"{y:.2f}", (x, y), xytext=(3, 4), textcoords="offset points", fontsize=7, color=colour)
            ax.plot(xs, xs / base, "--", color=colour, lw=0.9, alpha=0.7)
            top = max(top, float(ys.max()), float(xs.max() / base))
        ax.plot([], [], "--", color="0.4", lw=0.9, label="ideal: n / baseline robots")
        ax.set_title(f"feeds {feed}", fontsize=10)
        ax.set_xlabel("robots")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(0, 1.08 * top)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0][0].set_ylabel("speed-up (makespan over baseline's)")
    fig.suptitle(title or "speed-up against ideal, per feed configuration")
    fig.tight_layout()
    return fig
