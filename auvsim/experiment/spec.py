"""Experiment specifications and the plan of a sweep (which runs, with which seeds and overrides).

An *experiment* (``auvsim/conf/experiment/<name>.yaml``) names a scenario, the *arms* to compare
(a planner plus extra overrides each), the number of Monte Carlo worlds, an optional *grid* of
overrides (every cell flies every arm on the same worlds) and the paper's figures to print
beside ours. :func:`plan_runs` turns a spec into the list of :class:`RunTask`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
EXPERIMENT_DIR = CONF_DIR / "experiment"
#: Executions per world are numbered inside a block of this size (env_seed = block * seed + j).
ENV_SEED_BLOCK = 1000
FIGURE_KINDS = ("box", "safety_rate", "saving_vs_displacement", "saving_heatmap", "paths")


def _as_float_or_none(v: Any, what: str) -> float | None:
    if v is None:
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number, got {v!r}") from None


@dataclass(frozen=True)
class Arm:
    """One arm of an experiment: a planner and the overrides that make this arm differ."""

    name: str
    planner: str
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Comparison:
    """A paired comparison ``reference - treatment`` of one metric (positive = treatment saves).

    ``paper_saving_pct`` / ``paper_ratio`` are the paper's figures for the same comparison.
    """

    treatment: str
    reference: str
    metric: str
    paper_saving_pct: float | None = None
    paper_ratio: float | None = None


@dataclass(frozen=True)
class FigureSpec:
    """A figure to draw: ``kind`` is ``box`` (Fig. 12 / Fig. 15), ``safety_rate`` (Fig. 10),
    ``saving_vs_displacement`` / ``saving_heatmap`` (grid sweeps) or ``paths`` (Figs. 8, 9,
    11, 13/14: the maps of ``arms`` side by side on one world; ``world`` is a world index or
    ``"median"``, the world of the median paired saving of the first comparison)."""

    kind: str
    file: str
    title: str = ""
    metrics: tuple[str, ...] = ()
    arms: tuple[str, ...] = ()
    world: int | str = "median"


@dataclass(frozen=True)
class GridAxis:
    """One axis of a grid sweep: a config key and the values it takes (Hydra override values).

    ``values`` are plain JSON values (numbers, strings, booleans or lists of them, e.g. a
    ``delta_range`` pair); :meth:`override` renders one as a Hydra override string.
    """

    key: str
    values: tuple[Any, ...]

    def override(self, value: Any) -> str:
        return f"{self.key}={format_override_value(value)}"


def format_override_value(v: Any) -> str:
    """A JSON value as Hydra override text: ``0.1``, ``true``, ``[40.0,80.0]``, ``paper``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(format_override_value(x) for x in v) + "]"
    if v is None:
        return "null"
    return repr(v) if isinstance(v, float) else str(v)


def _grid_value(key: str, v: Any) -> Any:
    """Check one grid value: a finite number, a string, a boolean or a flat list of those."""
    if isinstance(v, (list, tuple)):
        if not v:
            raise ValueError(f"grid key {key!r}: an empty list is not a value")
        return [_scalar(key, x) for x in v]
    return _scalar(key, v)


def _scalar(key: str, v: Any) -> Any:
    if isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            raise ValueError(f"grid key {key!r}: value {v!r} is not finite")
        return v
    raise ValueError(
        f"grid key {key!r}: value {v!r} must be a number, string, boolean or list of them"
    )


def parse_grid(grid: Any) -> tuple[GridAxis, ...]:
    """``{key: [v1, v2, ...], ...}`` (or ``[[key, [v1, ...]], ...]``) -> axes, in order (the
    first varies slowest).

    Raises:
        ValueError: one line naming the bad key or value (not a mapping, an empty list, a value
            that is not a number/string/boolean/list, a key that is not ``a.b.c`` text).
    """
    if grid is None:
        return ()
    if isinstance(grid, (list, tuple)) and all(
        isinstance(p, (list, tuple)) and len(p) == 2 for p in grid
    ):
        pairs = list(grid)  # [[key, values], ...]: how sweep.json keeps the axes' order
    elif isinstance(grid, Mapping):
        pairs = list(grid.items())
    else:
        raise ValueError(f"grid must be a mapping {{key: [values]}}, got {grid!r}")
    axes = []
    for key, values in pairs:
        key = str(key)
        parts = key.split(".")
        if not all(p.isidentifier() for p in parts):
            raise ValueError(f"grid key {key!r} must be a dotted config key like a.b.c")
        if key in ("seed", "env_seed", "scenario", "planner"):
            raise ValueError(
                f"grid key {key!r} is set by the experiment itself (seeds, scenario, arms' planner)"
            )
        if not isinstance(values, (list, tuple)):
            raise ValueError(f"grid key {key!r}: values must be a list, got {values!r}")
        if not values:
            raise ValueError(f"grid key {key!r}: the list of values is empty")
        vals = tuple(_grid_value(key, v) for v in values)
        if len({format_override_value(v) for v in vals}) != len(vals):
            raise ValueError(f"grid key {key!r}: repeated values in {list(values)!r}")
        axes.append(GridAxis(key, vals))
    return tuple(axes)


@dataclass(frozen=True)
class ExperimentSpec:
    """A Monte Carlo experiment (see the module docstring and ``conf/experiment/*.yaml``).

    ``runs`` is the number of Monte Carlo worlds; each is flown ``executions`` times per arm.
    ``paper_means[arm][metric]`` and ``paper_safety[arm][distance_m]`` (percent) are the paper's
    figures printed beside ours. ``reached_only`` restricts the metric means to runs that reached
    the goal (a failed run has no meaningful travel time); the safety curve uses every run.
    """

    name: str
    scenario: str
    arms: tuple[Arm, ...]
    runs: int
    title: str = ""
    executions: int = 1
    base_seed: int = 0
    overrides: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ("expected_time_s", "execution_time_s", "planning_cpu_s")
    comparisons: tuple[Comparison, ...] = ()
    paper_means: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    safety_distances_m: tuple[float, ...] = ()
    safety_table_m: tuple[float, ...] = ()
    paper_safety: Mapping[str, Mapping[float, float]] = field(default_factory=dict)
    figures: tuple[FigureSpec, ...] = ()
    reached_only: bool = True
    level: float = 0.95
    notes: str = ""
    grid: tuple[GridAxis, ...] = ()
    fixed_layout: bool = False

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("experiment needs a name")
        if not self.arms:
            raise ValueError(f"experiment {self.name!r} has no arms")
        names = [a.name for a in self.arms]
        if len(set(names)) != len(names):
            raise ValueError(f"experiment {self.name!r}: duplicate arm names {names!r}")
        if not (isinstance(self.runs, int) and self.runs >= 1):
            raise ValueError(
                f"experiment {self.name!r}: runs must be an integer >= 1, got {self.runs!r}"
            )
        if not (isinstance(self.executions, int) and 1 <= self.executions <= ENV_SEED_BLOCK):
            raise ValueError(
                f"experiment {self.name!r}: executions must be an integer in 1..{ENV_SEED_BLOCK},"
                f" got {self.executions!r}"
            )
        for c in self.comparisons:
            for a in (c.treatment, c.reference):
                if a not in names:
                    raise ValueError(
                        f"experiment {self.name!r}: comparison names unknown arm {a!r}"
                        f" (arms: {names})"
                    )
        for f in self.figures:
            if f.kind not in FIGURE_KINDS:
                raise ValueError(
                    f"experiment {self.name!r}: unknown figure kind {f.kind!r}"
                    f" (known: {', '.join(FIGURE_KINDS)})"
                )
            if f.kind in ("saving_vs_displacement", "saving_heatmap") and not self.grid:
                raise ValueError(f"experiment {self.name!r}: a {f.kind} figure needs a grid")
            unknown = [a for a in f.arms if a not in names]
            if unknown:
                raise ValueError(
                    f"experiment {self.name!r}: figure {f.file!r} names unknown arms {unknown}"
                    f" (arms: {names})"
                )
            if not (f.world == "median" or (isinstance(f.world, int) and f.world >= 0)):
                raise ValueError(
                    f"experiment {self.name!r}: figure {f.file!r} world must be 'median' or a"
                    f" world index >= 0; got {f.world!r}"
                )
        if self.fixed_layout and self.executions != 1:
            raise ValueError(
                f"experiment {self.name!r}: fixed_layout varies env_seed per sample already;"
                " executions must be 1"
            )
        if any(f.kind == "safety_rate" for f in self.figures) and not self.safety_distances_m:
            raise ValueError(
                f"experiment {self.name!r}: a safety_rate figure needs safety distances"
            )

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.arms)

    @property
    def cells(self) -> list[tuple[tuple[str, Any], ...]]:
        """The grid's cells, ``((key, value), ...)`` each, first axis slowest; ``[()]`` if none."""
        return [
            tuple(zip((a.key for a in self.grid), combo, strict=True))
            for combo in itertools.product(*(a.values for a in self.grid))
        ]

    def with_grid(self, grid: Any) -> ExperimentSpec:
        """A copy whose grid is ``grid`` (``{key: [values]}``; replaces the experiment's own)."""
        return ExperimentSpec.from_mapping({**self.to_mapping(), "grid": grid})

    def with_sizes(self, runs: int | None = None, executions: int | None = None) -> ExperimentSpec:
        """A copy with another number of worlds and/or executions per world."""
        d = self.to_mapping()
        if runs is not None:
            if isinstance(runs, bool) or not isinstance(runs, int):
                raise ValueError(f"runs must be a whole number >= 1, got {runs!r}")
            d["runs"] = runs
        if executions is not None:
            if isinstance(executions, bool) or not isinstance(executions, int):
                raise ValueError(f"executions must be a whole number >= 1, got {executions!r}")
            d["executions"] = executions
        return ExperimentSpec.from_mapping({str(k): v for k, v in d.items()})

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> ExperimentSpec:
        """Build and validate a spec from the YAML mapping (unknown keys are errors)."""
        d = dict(d)
        known = {
            "name", "title", "scenario", "arms", "runs", "executions", "base_seed", "overrides",
            "metrics", "comparisons", "paper", "safety", "figures", "reached_only", "level",
            "notes", "grid", "fixed_layout",
        }  # fmt: skip
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(
                f"experiment {d.get('name')!r}: unknown keys {unknown} (known: {sorted(known)})"
            )
        arms = []
        for a in d.get("arms") or ():
            a = dict(a)
            if "name" not in a and "planner" not in a:
                raise ValueError(f"an arm needs a name or a planner, got {a!r}")
            arms.append(
                Arm(
                    name=str(a.get("name", a.get("planner"))),
                    planner=str(a.get("planner", a.get("name"))),
                    overrides=tuple(str(o) for o in a.get("overrides") or ()),
                )
            )
        comparisons = tuple(
            Comparison(
                treatment=str(c["treatment"]),
                reference=str(c["reference"]),
                metric=str(c.get("metric", "execution_time_s")),
                paper_saving_pct=_as_float_or_none(c.get("paper_saving_pct"), "paper_saving_pct"),
                paper_ratio=_as_float_or_none(c.get("paper_ratio"), "paper_ratio"),
            )
            for c in d.get("comparisons") or ()
        )
        paper = dict(d.get("paper") or {})
        safety = dict(d.get("safety") or {})
        dist = safety.get("distances_m")
        if isinstance(dist, Mapping):  # {start, stop, step}: inclusive grid
            n = int(round((float(dist["stop"]) - float(dist["start"])) / float(dist["step"])))
            dist = [float(dist["start"]) + i * float(dist["step"]) for i in range(n + 1)]
        figures = tuple(
            FigureSpec(
                kind=str(f["kind"]),
                file=str(f.get("file", f"{f['kind']}.png")),
                title=str(f.get("title", "")),
                metrics=tuple(str(m) for m in f.get("metrics") or ()),
                arms=tuple(str(a) for a in f.get("arms") or ()),
                world=f.get("world", "median"),
            )
            for f in d.get("figures") or ()
        )
        return cls(
            name=str(d.get("name", "")),
            title=str(d.get("title", "")),
            scenario=str(d.get("scenario", "")),
            arms=tuple(arms),
            runs=d.get("runs", 1),
            executions=d.get("executions", 1),
            base_seed=int(d.get("base_seed", 0)),
            overrides=tuple(str(o) for o in d.get("overrides") or ()),
            metrics=tuple(str(m) for m in d.get("metrics") or cls.metrics),
            comparisons=comparisons,
            paper_means={
                str(a): {str(m): float(v) for m, v in (ms or {}).items()}
                for a, ms in (paper.get("means") or {}).items()
            },
            safety_distances_m=tuple(round(float(x), 9) for x in dist or ()),
            safety_table_m=tuple(float(x) for x in safety.get("table_m") or ()),
            paper_safety={
                str(a): {float(k): float(v) for k, v in (ps or {}).items()}
                for a, ps in (paper.get("safety_pct") or {}).items()
            },
            figures=figures,
            reached_only=bool(d.get("reached_only", True)),
            level=float(d.get("level", 0.95)),
            notes=str(d.get("notes", "")),
            grid=parse_grid(d.get("grid")),
            fixed_layout=bool(d.get("fixed_layout", False)),
        )

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping` (JSON-able; stored in ``sweep.json``)."""
        return {
            "name": self.name,
            "title": self.title,
            "scenario": self.scenario,
            "arms": [
                {"name": a.name, "planner": a.planner, "overrides": list(a.overrides)}
                for a in self.arms
            ],
            "runs": self.runs,
            "executions": self.executions,
            "base_seed": self.base_seed,
            "overrides": list(self.overrides),
            "metrics": list(self.metrics),
            "comparisons": [
                {
                    "treatment": c.treatment,
                    "reference": c.reference,
                    "metric": c.metric,
                    "paper_saving_pct": c.paper_saving_pct,
                    "paper_ratio": c.paper_ratio,
                }
                for c in self.comparisons
            ],
            "paper": {
                "means": {a: dict(m) for a, m in self.paper_means.items()},
                "safety_pct": {a: dict(m) for a, m in self.paper_safety.items()},
            },
            "safety": {
                "distances_m": list(self.safety_distances_m),
                "table_m": list(self.safety_table_m),
            },
            "figures": [
                {"kind": f.kind, "file": f.file, "title": f.title, "metrics": list(f.metrics)}
                | ({"arms": list(f.arms), "world": f.world} if f.kind == "paths" else {})
                for f in self.figures
            ],
            "reached_only": self.reached_only,
            "level": self.level,
            "notes": self.notes,
            # Pairs, not a mapping: sweep.json is written with sorted keys, the axes keep order.
            "grid": [[a.key, list(a.values)] for a in self.grid],
            "fixed_layout": self.fixed_layout,
        }


def known_experiments() -> list[str]:
    """Names of the experiments (and suites, such as ``paper``) in ``auvsim/conf/experiment/``."""
    return sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml"))


def load_experiment(name: str) -> ExperimentSpec:
    """Load ``conf/experiment/<name>.yaml`` (without Hydra; used by scripts and tests)."""
    from omegaconf import OmegaConf

    names = known_experiments()
    if name not in names:
        raise ValueError(f"unknown experiment {name!r}; known experiments: {', '.join(names)}")
    cfg = OmegaConf.load(EXPERIMENT_DIR / f"{name}.yaml")
    d = OmegaConf.to_container(cfg, resolve=True)
    if not isinstance(d, dict):
        raise ValueError(f"experiment {name!r}: the YAML file must hold a mapping")
    if "suite" in d:
        raise ValueError(
            f"experiment {name!r} is a suite of experiments; run it with "
            f"python -m auvsim.experiment experiment={name}"
        )
    return ExperimentSpec.from_mapping(cast(dict[str, Any], d))  # a YAML file's keys: str


# --------------------------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunTask:
    """One mission of a sweep: grid cell ``cell``, world ``world`` (seed ``seed``), execution
    ``execution``, arm ``arm``. ``grid`` holds the cell's ``(key, value)`` pairs."""

    run_id: str
    arm: str
    planner: str
    scenario: str
    world: int
    execution: int
    seed: int
    env_seed: int | None
    overrides: tuple[str, ...]
    cell: int = 0
    grid: tuple[tuple[str, Any], ...] = ()


def _seeds(spec: ExperimentSpec, world: int, execution: int) -> tuple[int, int | None]:
    """``(seed, env_seed)`` of world ``world``, execution ``execution``.

    Normally world ``i`` is its own layout (``seed = base_seed + i``) and executions vary only
    the truth noise (``env_seed = 1000 seed + j``). With ``fixed_layout`` every sample flies the
    layout of ``base_seed`` and sample ``i`` varies only the noise (``env_seed = 1000 base + i``):
    the paper's 30 Monte Carlo runs on the one vortex layout of its Fig. 8.
    """
    if spec.fixed_layout:
        return spec.base_seed, ENV_SEED_BLOCK * spec.base_seed + world
    seed = spec.base_seed + world
    return seed, (ENV_SEED_BLOCK * seed + execution if spec.executions > 1 else None)


def plan_runs(spec: ExperimentSpec, extra_overrides: Sequence[str] = ()) -> list[RunTask]:
    """Every run of a sweep: cell-major, then world-major, so an interrupted sweep holds
    complete pairs and complete cells first.

    Every arm of every cell gets the same ``seed`` (and ``env_seed``) for world ``i``: the paired
    design. Override order: scenario, planner, seed, [env_seed], experiment-wide, arm, grid
    cell, ``extra`` (later wins, so a grid key can override what an arm sets). Without a grid the
    run ids are ``w<world>-e<execution>-<arm>``; with one they start with ``c<cell>-``.
    """
    tasks = []
    for c, cell in enumerate(spec.cells):
        prefix = f"c{c:03d}-" if spec.grid else ""
        cell_ov = [GridAxis(k, ()).override(v) for k, v in cell]
        for w in range(spec.runs):
            for j in range(spec.executions):
                seed, env_seed = _seeds(spec, w, j)
                for arm in spec.arms:
                    ov = [f"scenario={spec.scenario}", f"planner={arm.planner}", f"seed={seed}"]
                    if env_seed is not None:
                        ov.append(f"env_seed={env_seed}")
                    ov += [*spec.overrides, *arm.overrides, *cell_ov, *extra_overrides]
                    tasks.append(
                        RunTask(
                            run_id=f"{prefix}w{w:04d}-e{j:02d}-{arm.name}",
                            arm=arm.name,
                            planner=arm.planner,
                            scenario=spec.scenario,
                            world=w,
                            execution=j,
                            seed=seed,
                            env_seed=env_seed,
                            overrides=tuple(ov),
                            cell=c,
                            grid=cell,
                        )
                    )
    return tasks
