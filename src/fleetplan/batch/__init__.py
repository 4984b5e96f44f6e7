"""Batches of planning runs on Dask: benchmark suites, seed sweeps, setting sweeps.

Modules: :mod:`~fleetplan.batch.inputs` (paths, seeds, settings), :mod:`~fleetplan.batch.tasks`
(one task, run on a worker), :mod:`~fleetplan.batch.store` (the CSV of rows and its resume keys),
:mod:`~fleetplan.batch.runner` (the Dask driver, timeouts), :mod:`~fleetplan.batch.progress`
(the bar) and :mod:`~fleetplan.batch.summary` (tables and plots per set).

One *task* is one (instance, seed, setting): load the scenario (a CL-CBS instance is converted,
see :mod:`fleetplan.io.clcbs`), apply the setting's ``planner.*`` overrides, :func:`fleetplan.plan`
it with the seed and time limit, :func:`fleetplan.verify` the plan, and return one row::

    instance             absolute path of the scenario file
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

Rows are appended to a CSV as tasks finish (flushed row by row), so a killed batch loses at most
the tasks then running; running the same batch again skips every (instance, seed, setting)
already in the CSV, failed rows included, with a warning that says so (the key holds no time
limit or code version; delete a row to run it again).

Tasks run on a ``distributed.LocalCluster`` (one single-threaded worker process per core by
default) or on an existing scheduler. Dask is an optional dependency (``fleetplan[dask]``),
imported only when a batch actually runs. At most as many tasks are submitted as there are
worker threads, so a submitted task starts at once and its run time can be watched: a task still
running ``3 x time_limit + 30 s`` after submission is abandoned as ``timeout`` (and, on a cluster
this module started, its worker process is restarted so the runaway thread stops).

Result files, when a results folder is given, are written by the workers themselves, so the
folder must be visible to every worker (always true for the local cluster).
"""
