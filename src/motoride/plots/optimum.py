"""Figures of an optimisation: the Pareto front, and the objective around the optimum."""

from __future__ import annotations

import numpy as np

from motoride.errors import optional_import

__all__ = ["front_figure", "landscape_figure"]


def front_figure(result):
    """The Pareto front of two objectives, the default design marked."""
    Figure = optional_import("matplotlib.figure", "plotting").Figure
    first, second = result.problem.objectives
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.add_subplot()
    xs = [p[first] for p in result.front]
    ys = [p[second] for p in result.front]
    ax.plot(xs, ys, "o-", ms=4, lw=1.0, label="Pareto front (exact gradients)")
    reference = result.reference["metrics"]
    combine = np.mean if result.problem.combine == "mean" else np.max
    ax.plot(
        combine(reference[first]),
        combine(reference[second]),
        "s",
        color="C3",
        label="default design",
    )
    ax.set_xlabel(first)
    ax.set_ylabel(second)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title(result.problem.study.title, fontsize=9)
    return fig


def landscape_figure(result, points: int = 25):
    """The objective over the two free parameters it is most sensitive to at the optimum
    (the others held there), the optimum and the default design marked."""
    from motoride.design.optimum import most_sensitive
    from motoride.design.problem import values_on

    Figure = optional_import("matplotlib.figure", "plotting").Figure
    prob = result.problem
    objective = prob.objectives[0]
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    ranked = most_sensitive(result)
    bounds = {n: (lo, hi) for n, lo, hi in prob.free}
    if len(ranked) == 1:
        name = ranked[0]
        grid = np.linspace(*bounds[name], 4 * points)
        values = dict(result.parameters)
        values[name] = grid
        f = values_on(prob, values)[objective]
        ax.plot(grid, f, lw=1.0)
        ax.plot(result.parameters[name], result.objective, "*", ms=12, color="C3", label="optimum")
        ax.set_xlabel(name)
        ax.set_ylabel(objective)
        ax.legend(fontsize=8)
        return fig
    x_name, y_name = ranked[0], ranked[1]
    xs = np.linspace(*bounds[x_name], points)
    ys = np.linspace(*bounds[y_name], points)
    X, Y = np.meshgrid(xs, ys)
    values = {n: np.full(X.shape, v) for n, v in result.parameters.items()}
    values[x_name], values[y_name] = X, Y
    f = values_on(prob, values)[objective]
    filled = ax.contourf(X, Y, f, levels=16)
    ax.contour(X, Y, f, levels=16, colors="k", linewidths=0.3)
    fig.colorbar(filled, ax=ax, label=objective)
    ax.plot(
        result.parameters[x_name],
        result.parameters[y_name],
        "*",
        ms=16,
        clip_on=False,
        zorder=5,
        color="w",
        markeredgecolor="k",
        label="optimum",
    )
    ref = result.reference["parameters"]
    ax.plot(
        ref[x_name], ref[y_name], "s", color="C3", label="default design", clip_on=False, zorder=5
    )
    ax.set_xlabel(f"{x_name}, {_unit(prob, x_name)}")
    ax.set_ylabel(f"{y_name}, {_unit(prob, y_name)}")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{objective}: the two most sensitive free parameters", fontsize=9)
    return fig


def _unit(prob, name: str) -> str:
    from motoride.study.definition import study_model

    return study_model(prob.study).parameter_specs[name].unit
