defaults:
  - base_offset
  - _self_
name: offset
mode: blend         # blend | rhs (solve A V = Gamma) | coupled (the blend as rows of the solve)
table: continuum    # continuum | lattice
blend_depth: 1.0    # chi falls from 1 to 0 over this many supports
delta_min: 0.02     # |delta| / h below this counts as interior
calibrate: false    # scale Gamma so the first step's surface V is the interior's (an experiment)
