# Primary config of `python -m auvsim.run`. Compose with Hydra overrides, e.g.
#   python -m auvsim.run scenario=open_water planner=scp seed=7 hydra.run.dir=runs/mine
defaults:
  - app_schema
  - scenario: luxi
  - planner: fcp
  - _self_
  # Hydra writes no log file into the run directory (it holds only the run's own files).
  - override hydra/job_logging: none

seed: 0
env_seed: null
quiet: false

hydra:
  run:
    dir: runs/${scenario.name}/${planner.name}-seed${seed}-${now:%Y%m%d-%H%M%S}
  # python -m auvsim.run -m planner=ocip,fcp seed=0,1: one directory per job of the sweep.
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}-${scenario.name}-${planner.name}-seed${seed}
  help:
    app_name: auvsim.run  # `python -m auvsim.run --help` is written by auvsim/run.py (app_help)
  output_subdir: null
  job:
    chdir: false
