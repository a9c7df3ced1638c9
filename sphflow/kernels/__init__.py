"""Kernel plug-ins: the registry entry names a kernel id of sphflow.engine.kernels."""

from dataclasses import dataclass
from typing import Optional

from ..options import at_least, choices, number, positive

HFrom = choices("HFrom", "volume number_density mass_density")  # engine.gather_terms.H_FROM


@dataclass
class KernelConfig:
    """Smoothing kernel and smoothing length (support 2h, eta = h / dx); each kernel's
    subclass sets its name and its eta."""

    name: str = ""
    eta: float = positive(1.2)
    adaptive_h: bool = True  # h_i from the h condition of h_from; false keeps every h at its initial value
    # what h follows (engine.gather_terms.H_FROM): volume h = eta V^(1/d) | number_density h = eta n^(-1/d),
    # n = sum_j W_ij | mass_density h = eta (m / rho)^(1/d); None: the scheme's (Scheme.h_from)
    h_from: Optional[HFrom] = None
    h_tol: float = number(1e-6, 0.0, 1.0, lo_open=True, hi_open=True)  # relative tolerance of the h iteration
    h_max_iter: int = at_least(50, 1)  # Newton iterations of h per particle and gather
    h_slack: float = at_least(1.25, 1.0)  # room for h to grow in the iteration before a grid rebuild


class Kernel:
    kernel_id: int
    positive_definite_dims: tuple  # dimensions in which A_ij = W_ij is positive definite

    def __init__(self, cfg):
        self.cfg = cfg
