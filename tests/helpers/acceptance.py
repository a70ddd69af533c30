"""How many seeded worlds the acceptance sweeps of the suite fly (not a test).

Several tests hold a claim over many seeded worlds: the env's plan-steered episode equals
``auvsim.run`` to the tick on seeds 0-4 of every scenario, the dm_control suite equals it on
seeds 0-2 of every task, FCP's expected time is within 3 % of the flown time on tidal_vortices
seeds 0-9, and so on. Each world costs a whole mission (5-40 s), so the default suite flies the
first few worlds of each (enough for a change that moves a result to be seen, and the suite
stays within its 15 minutes on 2 cores), and ``AUVSIM_ACCEPTANCE=full pytest`` flies them all:

    AUVSIM_ACCEPTANCE=full pytest -m slow      # every world of every acceptance sweep
"""

from __future__ import annotations

import os

#: True when the acceptance sweeps fly every world (``AUVSIM_ACCEPTANCE=full``).
FULL = os.environ.get("AUVSIM_ACCEPTANCE", "").strip().lower() == "full"


def worlds(full: int, default: int) -> range:
    """Seeds ``0 .. full-1`` with ``AUVSIM_ACCEPTANCE=full``, else ``0 .. default-1``."""
    if not 1 <= default <= full:
        raise ValueError(f"need 1 <= default <= full, got default={default}, full={full}")
    return range(full if FULL else default)
