# Primary config of `python -m auvsim.experiment` (composed with Hydra's compose API).
# Example: python -m auvsim.experiment experiment=table2 runs=30 workers=2 backend=process
defaults:
  - experiment: table2
  - _self_

runs: null          # Monte Carlo worlds; null = the experiment's own number
executions: null    # executions per world (env_seed variations); null = the experiment's own
workers: 2          # processes (backend=process) or CPUs of a local Ray instance (backend=ray)
backend: process    # process | ray | serial
ray_address: null   # an existing Ray cluster ("auto", "ray://head:10001"); null = local Ray
out_dir: null       # null = runs/experiments/<name>/<timestamp>; an existing dir is resumed
resume: null        # a previous sweep directory: finish its missing runs with its own settings
run_fn: null        # "mission" or "module:function"; null = the mission (auvsim.mission)
grid: null          # {key: [values]}: every cell flies every arm on the same worlds (replaces
                    # the experiment's own grid), e.g.
                    # 'grid={scenario.current.random.drift_speed_mps:[0.05,0.1,0.2]}'
extra: []           # overrides appended to every run, e.g. 'extra=["mission.replan.S=5"]'
save_runs: false    # keep each mission's run directory (metrics.json, recording.rrd, ...)
retry_errors: false # on resume, also redo runs whose function raised
progress: true
figures: true
