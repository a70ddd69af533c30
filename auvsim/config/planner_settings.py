"""The planner's settings from the ``planner`` section of the configuration.

One mapping from the schema (:class:`auvsim.config.schema.PlannerConfig`) to the planner package's
settings (:class:`planner.settings.PlannerSettings`), used by the mission, the optimality
command and anything else that plans, so that every caller honours every key (optimizer,
DE strategy, budgets, time mode).
"""

from __future__ import annotations

from dataclasses import replace

from planner.search.de import DESettings
from planner.settings import EvaluatorSettings, PlannerSettings, TestbedSettings

__all__ = ["planner_settings"]


def planner_settings(pl, speed_mps: float, time_mode: str | None = None) -> PlannerSettings:
    """:class:`PlannerSettings` from ``cfg.planner`` (``pl``) and the vehicle speed [m/s].

    ``time_mode`` overrides ``pl.time_mode`` (the optimality command plans on the truth in
    continuous time).
    """
    base = TestbedSettings()
    testbed = replace(
        base,
        lattice_spacing_m=float(pl.lattice_spacing_m),
        de=replace(
            base.de,
            population=int(pl.testbed_population),
            iterations=int(pl.testbed_iterations),
        ),
        polish=replace(base.polish, iterations=int(pl.polish_iterations)),
    )
    return PlannerSettings(
        optimizer=str(pl.optimizer),
        de=DESettings(
            population=int(pl.population),
            iterations=int(pl.iterations),
            scale_f=float(pl.scale_f),
            crossover=float(pl.crossover),
            control_points=int(pl.control_points),
            reuse_rate=float(pl.reuse_rate),
            strategy=str(pl.strategy),
            donor_gene=bool(pl.paper_donor_gene),
            bounds=str(pl.paper_bounds),
            exclude_parent=bool(pl.paper_exclude_parent),
        ),
        testbed=testbed,
        paper_init=str(pl.paper_init),
        paper_infeasible=str(pl.paper_infeasible),
        evaluator=EvaluatorSettings(
            speed_mps=float(speed_mps),
            time_mode=str(time_mode if time_mode is not None else pl.time_mode),
        ),
    )
