"""Batches of planning runs on Dask: benchmark suites, seed sweeps, setting sweeps.

Modules: :mod:`~fleetplan.batch.inputs` (paths, seeds, settings), :mod:`~fleetplan.batch.tasks`
(one task, run on a worker), :mod:`~fleetplan.batch.columns` (a row's columns, types and resume
key), :mod:`~fleetplan.batch.store` (where rows go: :mod:`~fleetplan.batch.csvfile` or
:mod:`~fleetplan.batch.database`, by suffix), :mod:`~fleetplan.batch.lock` (one batch per
output), :mod:`~fleetplan.batch.runner` (the Dask driver, timeouts),
:mod:`~fleetplan.batch.progress` (the bar) and :mod:`~fleetplan.batch.summary` (tables and plots
per set).

One *task* is one (instance, seed, setting): load the scenario (a CL-CBS instance is converted,
see :mod:`fleetplan.io.clcbs`), apply the setting's ``planner.*`` overrides, :func:`fleetplan.plan`
it with the seed and time limit, :func:`fleetplan.verify` the plan, and return one row::

    instance             the scenario file, relative to the batch's root folder (the folder
                         given on the command line; ``/``-separated), absolute without one
    set                  its folder relative to the common root of all instances
                         (e.g. map50by50/agents10/empty)
    seed                 planner seed
    setting              canonical override string, e.g. planner.particles=60, or "default"
    agents               number of vehicles
    feasible, verified   the planner's own verdict; the independent verifier's verdict
    makespan             s
    sum_of_finish_times  s
    plan_time_s          wall time of plan(), s
    closest_approach     least centre distance of any pair over the plan, m
    error                why the task failed ("" when it ran), e.g. "timeout"
    time_limit_s         the batch's time limit, s; empty when none was given (each scenario's
                         planner.time_limit, or the setting's, applied)
    fleetplan_version    fleetplan.__version__ of the code that made the row
    kernels_compiled     whether the worker ran the compiled (numba) kernels
    host                 the worker's host name (empty for a task lost or timed out)
    finished_at          when the row was made, UTC, ISO 8601

Rows are appended to a CSV (or, for an output named ``*.sqlite`` / ``*.db``, inserted into an
SQLite database) as tasks finish, flushed or committed row by row, so a killed batch loses at
most the tasks then running; running the same batch again skips every (instance, seed,
setting, time_limit_s) already stored, failed rows included (delete a row to run it again).
Files written before the last five columns existed still load and resume: those columns read as
unknown (None), and their rows count for any time limit. While a batch runs, a lock file beside
its output (``results.csv.lock``) keeps a second batch from writing to it.

Tasks run on Dask, locally or on a scheduler of one's own, and a runaway task is abandoned as
``timeout`` (see :mod:`~fleetplan.batch.runner`).

Result files, when a results folder is given, are written by the workers themselves, so the
folder must be visible to every worker (always true for the local cluster).
"""
