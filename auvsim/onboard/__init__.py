"""What the vehicle carries: the sonar, H-ADCP and navigation models (``sensors``), the H-ADCP's
scan model and the onboard mean-flow estimate (``current_sensing``), the re-sensing rule for
unexplored water (``resense``), the sensor and tracker protocols (``interfaces``) and
``build_onboard`` (``builder``), which wires them to the ``planner`` package's trackers,
forecast providers and planners."""
