"""The interactive figures of a sweep's page, drawn with Bokeh and embedded with its JavaScript inline
(bokeh.resources.INLINE), so the page works offline:

- the empirical distribution (ECDF) of the RMSE after the transient per joint and controller, with
  the sweep's error_bound as a vertical line (Monte Carlo sweeps);
- one scatter plot of a metric against a varied input (an uncertainty of [random], or a [grid]
  key), both chosen from lists above it: every metric against every uncertainty.

Only numbers and names armcosim chose (metric names, the sweep's varied keys, which must name FMU
parameters) go into the figures; Bokeh serialises them into its own JSON script. The runs come as
columns per group, made by the caller (armcosim.sweeps): {"run": each run's index, input key: its
values, metric: its values}, so that this package knows nothing of how a sweep is made.
"""
from __future__ import annotations

import numpy as np

PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")


def _label(group: object) -> str:
    return f"controller {group}" if group != "all" else "all runs"


def _ecdf_plots(error_bound: float, groups: dict, ecdf_metrics: list[str]):
    from bokeh.models import Span
    from bokeh.plotting import figure

    plots = []
    for metric in ecdf_metrics:
        plot = figure(title=f"{metric} ECDF; dashed: bound {error_bound:g} rad", x_axis_type="log", width=560,
                      height=340,
                      x_axis_label="RMSE of the tracking error for t > 2 s (rad)", y_axis_label="share of runs <= x",
                      tools="pan,wheel_zoom,box_zoom,reset,hover,save", tooltips=[("rmse", "@x"), ("share", "@y")])
        for colour, (group, members) in zip(PALETTE * 4, groups.items()):
            values = np.asarray(members[metric], dtype=float)
            shown = np.sort(values[np.isfinite(values) & (values > 0)])
            if len(shown):
                plot.step(shown, np.arange(1, len(shown) + 1) / len(values), mode="after", color=colour,
                          legend_label=_label(group))
        plot.add_layout(Span(location=error_bound, dimension="height", line_dash="dashed", line_color="black"))
        if plot.legend:
            plot.legend.location = "bottom_right"
        plots.append(plot)
    return plots


def _scatter(inputs: list[str], groups: dict, metrics: list[str]):
    from bokeh.layouts import column, row
    from bokeh.models import ColumnDataSource, CustomJS, Select
    from bokeh.plotting import figure

    plot = figure(title="each metric against each varied input", width=720, height=420,
                  x_axis_label=inputs[0], y_axis_label=metrics[0],
                  tools="pan,wheel_zoom,box_zoom,reset,hover,save", tooltips=[("run", "@run"), ("x", "@x"), ("y", "@y")])
    sources = []
    for colour, (group, members) in zip(PALETTE * 4, groups.items()):
        data: dict[str, object] = {"run": np.asarray(members["run"])}
        for key in inputs:
            data[key] = np.asarray(members[key], dtype=float)
        for metric in metrics:
            values = np.asarray(members[metric], dtype=float)
            data[metric] = np.where(np.isfinite(values), values, np.nan)      # never settled: not drawn
        data["x"], data["y"] = data[inputs[0]], data[metrics[0]]
        source = ColumnDataSource(data)
        sources.append(source)
        plot.scatter("x", "y", source=source, size=4, alpha=0.6, color=colour, legend_label=_label(group))
    choose_x = Select(title="uncertainty (x)", value=inputs[0], options=inputs)
    choose_y = Select(title="metric (y)", value=metrics[0], options=metrics)
    swap = CustomJS(args={"sources": sources, "x": choose_x, "y": choose_y, "plot": plot}, code="""
        for (const source of sources) {
            const data = Object.assign({}, source.data);
            data.x = data[x.value]; data.y = data[y.value];
            source.data = data;
        }
        plot.below[0].axis_label = x.value; plot.left[0].axis_label = y.value;   // the axes of the plot
    """)
    choose_x.js_on_change("value", swap)
    choose_y.js_on_change("value", swap)
    return column(row(choose_x, choose_y), plot)


def interactive_figures(groups: dict[object, dict[str, np.ndarray]], inputs: list[str], metrics: list[str],
                        error_bound: float | None, ecdf_metrics: list[str]) -> dict[str, object] | None:
    """{"resources", "script", "div"}: Bokeh's inline JavaScript, the figures' script and their div, as
    Markup for the page; None when no run finished or Bokeh is not installed (the sweep extra has it).

    groups: the finished runs' columns per controller ("all": not varied): "run" (their indices), each
    of `inputs` and each of `metrics`; inputs: the varied inputs to plot against; ecdf_metrics: the metrics whose ECDF is drawn with error_bound (None: no ECDF)."""
    try:
        from bokeh.embed import components
        from bokeh.layouts import column, row
        from bokeh.resources import INLINE
    except ImportError:
        return None
    from markupsafe import Markup

    groups = {group: members for group, members in groups.items() if len(members["run"])}
    if not groups:
        return None
    shown = [metric for metric in metrics
             if any(not np.isnan(np.asarray(members[metric], dtype=float)).all() for members in groups.values())]
    parts = []
    if error_bound is not None:
        parts.append(row(*_ecdf_plots(error_bound, groups, ecdf_metrics)))
    if inputs:
        parts.append(_scatter(inputs, groups, shown or metrics))
    if not parts:
        return None
    script, div = components(column(*parts))
    return {"resources": Markup(INLINE.render_js()), "script": Markup(script), "div": Markup(div)}
