defaults:
  - base_jacobi
  - _self_
name: jacobi
max_iter: 2000
tol: 1.0e-08
omega: auto     # or a number in (0, 2); auto: 1.7 / an upper bound of lambda_max(D^-1 A)
