"""Forecast maps M_1..M_N (``maps``: ``ForecastMaps``, the contract with Algorithm 1) and the
providers that make them (``providers``: FCP's Kalman forecast with the no-fly radius of Eq. 8,
SCP's departure snapshot, the oracle; the re-plan trigger of Eq. 35)."""
