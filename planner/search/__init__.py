"""The optimisers over the chromosome: the paper's DE (Eq. 13-15, Table 1) and its warm start
(Eq. 34) in ``de``; the testbed optimiser's stages: the fastest lattice route (``lattice``),
adaptive DE (``jade``), quasi-Newton polish (``polish``), chained in ``testbed``."""
