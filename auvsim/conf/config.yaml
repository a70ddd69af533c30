# Primary config of `python -m auvsim.run`. Compose with Hydra overrides, e.g.
#   python -m auvsim.run scenario=open_water planner=scp seed=7 hydra.run.dir=runs/mine
defaults:
  - app_schema
  - scenario: luxi
  - planner: fcp
  - _self_

seed: 0
env_seed: null
quiet: false

hydra:
  run:
    dir: runs/${scenario.name}/${planner.name}-seed${seed}-${now:%Y%m%d-%H%M%S}
  output_subdir: null
  job:
    chdir: false
