"""The run's configuration: the Hydra/OmegaConf schema (``schema``), the accepted intervals of
every numeric key (``validation``), the planner's settings read from a config
(``planner_settings``) and composing a run before anything is written (``prepare``).
The YAML groups live in ``auvsim/conf/``."""
