"""Current fields behind one protocol (``fields``: ``CurrentField.velocity(xy, t)``, Lamb-Oseen
vortices of Eq. 10-11, uniform, linear, tidal, sums, grids) and ocean-model forecasts read from
CF netCDF files (``gridded``)."""
