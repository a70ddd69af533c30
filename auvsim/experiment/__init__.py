"""Monte Carlo experiments over the mission runner (paper Section 5: Table 2, Fig. 10, 12, 15).

An *experiment* (``auvsim/conf/experiment/<name>.yaml``) names a scenario, the *arms* to compare
(a planner plus extra overrides each), the number of Monte Carlo worlds, an optional *grid* of
overrides and the paper's figures to print beside ours. A *sweep* flies every arm on the same
seeded worlds (a paired comparison: world ``i`` has ``seed = base_seed + i`` for every arm and
every grid cell) and stores one result per run.

Several executions per plan ("random variation of the environment", Section 5.3): when an
experiment has ``executions: k > 1``, world ``i`` is flown ``k`` times per arm with the same
planning seed and ``env_seed = 1000 * seed + j`` (j = 0..k-1), an override that the mission uses
to vary the truth environment's noise. Per-world figures are the mean over those executions
(the paper's "tested time cost is the average of 30 tests"), and intervals are taken over
worlds, since executions of one world are not independent. ``fixed_layout: true`` instead flies
every sample on the one layout of ``base_seed`` with only the noise varying (the paper's Fig. 8).

The package, one job per module:

- :mod:`~auvsim.experiment.spec`: experiment specs, grids, the plan of runs;
- :mod:`~auvsim.experiment.store`: per-run JSON records (atomic), damaged-record detection, the
  ``out_dir`` lock;
- :mod:`~auvsim.experiment.runfns`: which function flies a run (a registry; never chosen by a
  results directory);
- :mod:`~auvsim.experiment.backends`: the task function, process pool, Ray, worker watchdog;
- :mod:`~auvsim.experiment.sweep`: a sweep session (resume, outputs);
- :mod:`~auvsim.experiment.table`, :mod:`~auvsim.experiment.summary`,
  :mod:`~auvsim.experiment.figures`: results.csv, summary.md/json, PNG figures;
- :mod:`~auvsim.experiment.paper`: ``experiment=paper``, all four experiments and ``paper.md``;
- :mod:`~auvsim.experiment.cli`: the command line (``python -m auvsim.experiment``).
"""

from auvsim.experiment.backends import BACKENDS, check_ray_address, execute_task
from auvsim.experiment.cli import check_grid_config, main
from auvsim.experiment.figures import cell_geometry, crossing_geometry, draw_figures
from auvsim.experiment.runfns import (
    DEFAULT_RUN_FN,
    RUN_FUNCTIONS,
    resolve_run_fn,
    run_fn_for_resume,
    run_fn_name,
)
from auvsim.experiment.spec import (
    ENV_SEED_BLOCK,
    Arm,
    Comparison,
    ExperimentSpec,
    FigureSpec,
    GridAxis,
    RunTask,
    known_experiments,
    load_experiment,
    parse_grid,
    plan_runs,
)
from auvsim.experiment.store import ResultStore, SweepLock, default_out_dir, prepare_out_dir
from auvsim.experiment.summary import (
    MISSION_RUN_FN,
    comparison_significant,
    per_world,
    render_markdown,
    significant_cells,
    summarise,
)
from auvsim.experiment.sweep import SweepResult, finalize, run_sweep
from auvsim.experiment.table import (
    PLAN_COLUMNS,
    TASK_COLUMNS,
    TIMING_COLUMNS,
    flatten_record,
    write_results_csv,
)
from auvsim.mission.metrics import METRIC_KEYS

__all__ = [
    "BACKENDS",
    "DEFAULT_RUN_FN",
    "ENV_SEED_BLOCK",
    "METRIC_KEYS",
    "MISSION_RUN_FN",
    "PLAN_COLUMNS",
    "RUN_FUNCTIONS",
    "TASK_COLUMNS",
    "TIMING_COLUMNS",
    "Arm",
    "Comparison",
    "ExperimentSpec",
    "FigureSpec",
    "GridAxis",
    "ResultStore",
    "RunTask",
    "SweepLock",
    "SweepResult",
    "cell_geometry",
    "check_grid_config",
    "check_ray_address",
    "comparison_significant",
    "crossing_geometry",
    "default_out_dir",
    "draw_figures",
    "execute_task",
    "finalize",
    "flatten_record",
    "known_experiments",
    "load_experiment",
    "main",
    "parse_grid",
    "per_world",
    "plan_runs",
    "prepare_out_dir",
    "render_markdown",
    "resolve_run_fn",
    "run_fn_for_resume",
    "run_fn_name",
    "run_sweep",
    "significant_cells",
    "summarise",
    "write_results_csv",
]
