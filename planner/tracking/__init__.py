"""Estimation from scans: the CV motion model (Eq. 6-7, 25, 32-33; ``motion_model``), Kalman
tracks and their management (``tracks``), PMHT association (``pmht``), the background
mean-flow filter (``background``) and the H-ADCP beam fit of vortex parameters
(``beam_estimator``)."""
