"""`armcosim reproduce`: Section V of the paper through the FMUs, Table 1 and Figures 2 to 7 side by side.

Runs controllers 1 to 4 (controller FMU parameter `variant`) on the scenario, each as its own
co-simulation through armcosim.master.cosimulation.Master, and writes into the output folder:
controllerN_result.csv (every recorded FMU output of run N) and controllerN_run.json (its
run record: parameters the FMUs reported, software versions), table1.csv and table1.md, the figures
fig2..fig7 and the added ones, studies.csv (the extra runs of armcosim.study.paper_studies: numerical
noise, the paper's unknowns, the observer's initial error) and report.md. Every number is computed
from the recorded FMU outputs.
"""
from __future__ import annotations

import sys
from pathlib import Path

from armcosim.application.overrides import override
from armcosim.application.process_exit import EXIT_BAD_INPUT, EXIT_RUN_FAILED
from armcosim.master.scenario import Scenario, ScenarioError
from armcosim.notes import note

CONTROLLER_VARIANTS = (1, 2, 3, 4)
TRANSIENT = 2.0            # s; RMSE after the transient and chattering use t > TRANSIENT (Table 1 settles by 1.5 s)
OBSERVER_TRANSIENT = 1.0   # s; the observer error RMS uses t > 1 s (the report measures when it converges)


def check_reproducible(scenario: Scenario) -> None:
    """Refuse a scenario too short for the after-transient metrics, before anything runs."""
    if scenario.stop_time <= TRANSIENT:
        raise ScenarioError(f"simulation.stop_time = {scenario.stop_time!r}: reproduce measures the RMSE and the "
                            f"chattering for t > {TRANSIENT:g} s, so the stop time must be > {TRANSIENT:g} s")


def _run_studies(scenario: Scenario, results: dict, reported: dict, show_progress: bool | None, step_label):
    """The extra runs (armcosim.study.paper_studies), reusing a main run where it has the same values."""
    from armcosim.master.cosimulation import Master
    from armcosim.application.progress import run_with_progress
    from armcosim.study.paper_studies import already_run, reference_start, study_runs

    first = min(results)
    substeps = int(reported[first]["plant"]["substeps"])
    runs = study_runs(substeps, reference_start(results[first]), tuple(sorted(results)))
    studied = {}
    for run in runs:
        if already_run(run, reported[run.controller]):
            studied[run] = results[run.controller]
            continue
        overrides = [override("controller.variant", run.controller), *run.overrides]
        master = Master(scenario.with_parameters(overrides))     # the values checked, not the scenario again
        studied[run] = run_with_progress(master, show_progress, run.name)
        step_label(run.name, master.scenario)
    return studied


def reproduce(scenario: Scenario, out_dir: Path, band: float, command: str,
              show_progress: bool | None = None, controllers: tuple[int, ...] = CONTROLLER_VARIANTS) -> int:
    """Run the controllers (variants, default 1-4) and the studies on the scenario, write every file into
    out_dir; return the exit code. The report states only the claims the controllers run can test."""
    from armcosim.application.output_folder import OutputFolder
    from armcosim.application.recorded_run import record_run, stream_run
    from armcosim.master.cosimulation import Master, RunInterrupted
    from armcosim.master.interrupt import exit_code
    from armcosim.master.result import ResultWriter, csv_size

    check_reproducible(scenario)
    scenario = scenario.check()              # the command's CheckedScenario as it is: each run checks its values alone
    runs = {variant: scenario.with_parameters([override("controller.variant", variant)]) for variant in controllers}
    masters = {variant: Master(run) for variant, run in runs.items()}   # every check before the first run
    memory = {variant: master.memory_result() for variant, master in masters.items()}   # refused if too big
    expected = sum(csv_size(run.step_count + 1, len(masters[v].record_names)) for v, run in runs.items())
    files = [f"controller{v}_{kind}" for v in controllers for kind in ("result.csv", "run.json")]
    # The figures' names depend on the runs: each is claimed (refused if a file of someone else's is
    # there) before it is drawn.
    with OutputFolder(out_dir, expected, [*files, "studies.csv", "table1.csv", "table1.md", "report.md",
                                          "index.html"]) as folder:
        if folder.left_alone:
            print(folder.left_alone_notice(), file=sys.stderr)
        if folder.removed:
            note(f"replacing the previous reproduction in {out_dir} ({len(folder.removed)} files)")
        results, result_files = {}, {}
        for variant, run in runs.items():
            # Each run streams its CSV (whole rows kept on a failure or a signal) beside its rows in memory.
            writer = ResultWriter(folder.claim(f"controller{variant}_result.csv"), masters[variant].record_names,
                                  masters[variant].text_names)
            record = folder.claim(f"controller{variant}_run.json")
            ended = stream_run(masters[variant], writer, [memory[variant]], show_progress, f"controller {variant}")
            if ended.error is not None:
                error, kept = ended.error, ended.kept
                _, said = record_run(record, run, masters[variant].parameters_used(), error.result, error,
                                     writer.path.name)
                rows = f"{error.result.rows} rows in {kept}" if kept else "no results recorded"
                if isinstance(error, RunInterrupted):
                    print(f"controller {variant}: {error}; {rows}; {said}", file=sys.stderr)
                    return exit_code(error.signal)
                print(f"error: controller {variant}: {error}\n{'partial results: ' if kept else ''}{rows}; {said}",
                      file=sys.stderr)
                return EXIT_BAD_INPUT if error.stage == "initialisation" else EXIT_RUN_FAILED
            results[variant], result_files[variant] = memory[variant], writer.close()
            written, said = record_run(record, run, masters[variant].parameters_used(), memory[variant], None,
                                       writer.path.name)
            if not written:                  # a full disk, say: the results are whole, their record is not
                print(f"error: controller {variant}: {said} (results complete in {result_files[variant]})",
                      file=sys.stderr)
                return EXIT_RUN_FAILED
            note(f"controller {variant}: {run.step_count} steps of {run.step_size:g} s, {run.algorithm}; "
                 f"results in {writer.path}")
        return _study(scenario, out_dir, band, command, show_progress, results, result_files, masters, folder)


def _study(scenario: Scenario, out_dir: Path, band: float, command: str, show_progress: bool | None,
           results: dict, result_files: dict, masters: dict, folder) -> int:
    """The study runs, Table 1, the figures and the report from the four runs."""
    from armcosim.master.cosimulation import CoSimulationError, RunInterrupted
    from armcosim.master.interrupt import exit_code, requested, signal_name
    from armcosim.pages.reproduce_page import write_reproduce_page
    from armcosim.study.paper_figures import paper_figures, write_paper_figures
    from armcosim.study.paper_report import write_report
    from armcosim.study.paper_studies import Studies
    from armcosim.study.paper_table import build_table1

    reported = {variant: master.parameters_used() for variant, master in masters.items()}

    def done(name: str, run: Scenario) -> None:
        note(f"{name}: {run.step_count} steps of {run.step_size:g} s (study run, metrics in studies.csv)")

    try:
        studied = _run_studies(scenario, results, reported, show_progress, done)
    except RunInterrupted as error:
        print(f"study run: {error}; the controllers' results are in {out_dir}; table, figures and report "
              "not written", file=sys.stderr)
        return exit_code(error.signal)
    except CoSimulationError as error:
        print(f"error: study run: {error}; the controllers' results are in {out_dir}", file=sys.stderr)
        return EXIT_RUN_FAILED
    if requested() is not None:
        print(f"interrupted by {signal_name(requested())} after the runs: table, figures and report not written",
              file=sys.stderr)
        return exit_code(requested())
    studies = Studies(studied, scenario.step_size, scenario.stop_time, band, TRANSIENT, OBSERVER_TRANSIENT)
    studies.write_csv(folder.claim("studies.csv"))
    table = build_table1(results, band=band, stop_time=scenario.stop_time, transient=TRANSIENT,
                         observer_transient=OBSERVER_TRANSIENT)
    table.write_csv(folder.claim("table1.csv"))
    folder.claim("table1.md").write_text(table.to_markdown() + "\n")
    for name, _, _ in paper_figures(results, studies):     # listed as ours before they are written
        folder.claim(name)
        folder.claim(str(Path(name).with_suffix(".pdf")))
    figures = write_paper_figures(results, studies, out_dir)
    report = write_report(folder.claim("report.md"), scenario, table, results, reported, figures, command,
                          result_files, studies)
    page = write_reproduce_page(folder, scenario, table, report, figures, command)
    print(f"wrote {out_dir / 'table1.csv'}, {out_dir / 'table1.md'}, {report}, {page} and {len(figures)} figures "
          f"({', '.join(figure.name for figure, _ in figures)}) in {out_dir}")
    print(table.to_text())
    return 0
