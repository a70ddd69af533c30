"""A path and its cost: the chromosome of Eq. 12 as a clamped B-spline (``spline``) and
Algorithm 1's travel time of many paths at once over the forecast maps (``evaluate``, compiled
in ``evaluate_kernel``)."""
