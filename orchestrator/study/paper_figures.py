"""PNG figures that mirror Section V's Figures 2 to 7, drawn from the recorded FMU outputs of each run."""
from __future__ import annotations

from pathlib import Path

from armcosim.study.figures import save_figure, two_joint_figure
from armcosim.study.metrics import JOINTS, tracking_error
from armcosim.master.result import Result

COLOURS = {1: "tab:red", 2: "tab:blue", 3: "tab:green", 4: "tab:purple"}
DESIRED_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.4, "zorder": 5}  # on top: dashes let the rest show


def _label(controller: int) -> str:
    return f"controller {controller}"


def _legend_above(figure, axis) -> None:
    """One legend for both joints, below the time axis, so that it hides no curve."""
    handles, labels = axis.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: (not labels[i].startswith(("desired", "true")), labels[i]))
    figure.legend([handles[i] for i in order], [labels[i] for i in order], loc="outside lower center",
                  ncol=len(labels), fontsize="small", frameon=False)


def _tracking_figure(results: dict[int, Result], controllers: tuple[int, ...], title: str):
    figure, axes = two_joint_figure(title, "angle q (rad)")
    reference = results[controllers[0]]
    for joint, axis in zip(JOINTS, axes):
        axis.plot(reference.times, reference.column(f"trajectory.q_ref[{joint}]"), label="desired q_d", **DESIRED_STYLE)
        for controller in reversed(controllers):       # controller 1 on top
            result = results[controller]
            axis.plot(result.times, result.column(f"plant.q[{joint}]"), color=COLOURS[controller], lw=1.3,
                      label=_label(controller))
    _legend_above(figure, axes[0])
    return figure


def _error_figure(results: dict[int, Result], controllers: tuple[int, ...], title: str):
    figure, axes = two_joint_figure(title, "error e = q_d - q (rad)")
    for joint, axis in zip(JOINTS, axes):
        for controller in reversed(controllers):       # controller 1 on top
            result = results[controller]
            axis.plot(result.times, tracking_error(result, joint), color=COLOURS[controller], lw=1.3,
                      label=_label(controller))
        axis.axhline(0.0, color="black", lw=0.6)
    _legend_above(figure, axes[0])
    return figure


def _torque_figure(result: Result, controller: int, zoom: tuple[float, float]):
    """Both torques over the run, and an inset over the `zoom` window where the sample-to-sample switching shows."""
    figure, axes = two_joint_figure(f"Fig. 4 - Control input of controller {controller}", "torque tau (N.m)")
    time = result.times
    window = (time >= zoom[0]) & (time <= zoom[1])
    for joint, axis in zip(JOINTS, axes):
        torque = result.column(f"controller.tau[{joint}]")
        axis.plot(time, torque, color=COLOURS[controller], lw=0.6, label=f"tau of {_label(controller)}")
        inset = axis.inset_axes([0.56, 0.5, 0.3, 0.42])
        inset.step(time[window], torque[window], where="pre", color=COLOURS[controller], lw=0.7)
        inset.set_title(f"zoom {zoom[0]:g}-{zoom[1]:g} s, held per sample", fontsize="x-small")
        inset.tick_params(labelsize="x-small")
        axis.indicate_inset_zoom(inset, edgecolor="gray")
    _legend_above(figure, axes[0])
    return figure


def _disturbance_figure(result: Result, controller: int):
    figure, axes = two_joint_figure(f"Fig. 7 - Lumped disturbance and its AFSMDO estimate ({_label(controller)})",
                                    "d (rad/s^2)")
    for joint, axis in zip(JOINTS, axes):
        axis.plot(result.times, result.column(f"plant.d[{joint}]"), color="black", lw=1.6,
                  label="true d = M0^-1 F_d (plant FMU)")
        axis.plot(result.times, result.column(f"controller.d_hat[{joint}]"), color=COLOURS[controller], lw=0.9,
                  linestyle="--", label="estimate d_hat (controller FMU)")
    _legend_above(figure, axes[0])
    return figure


#: file name -> what the figure shows, in the paper's numbering (for the report).
PAPER_FIGURES: dict[str, str] = {
    "fig2_tracking.png": "Fig. 2: trajectory tracking of both joints, desired and controllers 1 to 3",
    "fig3_position_error.png": "Fig. 3: position errors of controllers 1 to 3",
    "fig4_control_input.png": "Fig. 4: control input (joint torques) of controller 1",
    "fig5_tracking_c1_c4.png": "Fig. 5: trajectory tracking, controller 1 against controller 4",
    "fig6_position_error_c1_c4.png": "Fig. 6: position errors, controller 1 against controller 4",
    "fig7_disturbance_estimate.png": "Fig. 7: lumped disturbance and the observer's estimate, both joints",
}


def write_paper_figures(results: dict[int, Result], out_dir: Path | str) -> list[Path]:
    """Write Fig. 2 to 7 from the runs of controllers 1 to 4 (results by variant); return the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = iter(PAPER_FIGURES)
    middle = round(float(results[1].times[-1]) / 2, 1)    # Fig. 4's zoom: 50 ms in the middle of the run
    figures = [
        _tracking_figure(results, (1, 2, 3), "Fig. 2 - Trajectory tracking, controllers 1 to 3"),
        _error_figure(results, (1, 2, 3), "Fig. 3 - Position tracking error, controllers 1 to 3"),
        _torque_figure(results[1], 1, zoom=(middle, middle + 0.05)),
        _tracking_figure(results, (1, 4), "Fig. 5 - Trajectory tracking, controller 1 against controller 4"),
        _error_figure(results, (1, 4), "Fig. 6 - Position tracking error, controller 1 against controller 4"),
        _disturbance_figure(results[1], 1),
    ]
    return [save_figure(figure, out_dir / next(names)) for figure in figures]
