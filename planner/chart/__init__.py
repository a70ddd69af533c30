"""The chart: the 0-1 water grid and its tests (``grid``: ``Chart``), its raster geometry
(``raster``), chart files (``files``), WGS84 lon/lat to local metres (``lonlat``) and the
shortest water route used to seed the search (``geodesic``)."""
