"""The minimum-time reference: Zermelo closed forms and a level-set solver.

Any planner's travel time is bounded below by the time-optimal (Zermelo) solution for the
same vehicle speed F in the same current ``v(x, t)``. This module is where that bound is
imported from; it is computed

* in closed form for a uniform current (straight line), for a linear shear ``u = s y``
  (Zermelo's navigation law, ``tan θ(t) = tan θ0 - s t``) and around one disk in still water,
  in :mod:`planner.optimal.zermelo`;
* for an arbitrary known current with static land and moving no-fly disks, by the level-set
  method of Lolla et al. (Ocean Dynamics 64, 2014), in :mod:`planner.optimal.level_set`, with the
  current fields written in JAX by :mod:`planner.optimal.jax_currents`.

The level-set solver uses ``hj_reachability`` (JAX), an optional extra: ``pip install -e
".[oracle]"``. JAX is imported only inside :func:`minimum_time_level_set`, so importing this
module (and the closed forms) never needs it.
"""

from __future__ import annotations

from planner.optimal.level_set import LevelSetResult, minimum_time_level_set
from planner.optimal.zermelo import (
    ZermeloShearSolution,
    tangent_arc_tangent_length,
    zermelo_linear_shear,
    zermelo_uniform_heading,
    zermelo_uniform_time,
)

__all__ = [
    "LevelSetResult",
    "ZermeloShearSolution",
    "minimum_time_level_set",
    "tangent_arc_tangent_length",
    "zermelo_linear_shear",
    "zermelo_uniform_heading",
    "zermelo_uniform_time",
]
