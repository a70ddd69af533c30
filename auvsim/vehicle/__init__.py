"""The vehicle: the TH-B050R hull in MuJoCo (``hull``), its Fossen 3-DOF hydrodynamics as numba
kernels (``hydro_kernels``), the current as the kernels see it (``current_adapter``), the
path follower (``guidance``, ``guidance_kernels``), the simulator loop (``simulator``) and the
flown rows (``trajectory``).

``auvsim.vehicle.fly_path`` (documented entry point) is ``auvsim.vehicle.simulator.fly_path``,
imported on first use so that the kernels' modules load without MuJoCo's simulator.
"""

from __future__ import annotations

from typing import Any


def __getattr__(name: str) -> Any:
    if name in ("fly_path", "VehicleSimulator", "SimulationDiverged"):
        from auvsim.vehicle import simulator

        return getattr(simulator, name)
    raise AttributeError(f"module 'auvsim.vehicle' has no attribute {name!r}")
