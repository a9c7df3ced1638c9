# @package _global_
# zsph's Z-correction methods (scheme.correction, sphflow/volume/zcorrection.py) at two
# exponents, 8 runs.  A method that does not converge ends that run with status
# "failed: Z correction ..."; the sweep goes on.
#   python -m sphflow +experiment=sod +sweep=corrections
# The mean/max correction_iterations of every run are in the collected store.
hydra:
  mode: MULTIRUN
  sweep:
    dir: runs/sweeps/corrections/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    params:
      scheme: zsph
      scheme.correction: plain,relaxed,anderson,newton
      scheme.alpha: 0.5,0.75
