"""The force loop every scheme shares (FORMULATION.md, "one pattern"), and its per-particle factors.

Two per-particle factors P, Q make one loop serve both force forms:

    m_i dv_i/dt = -sum_j (P_i Q_j + P_j Q_i) gradW_ij,   dU_i/dt = sum_j P_i Q_j v_ij . gradW_ij

  FORM_PAIR      P = p V,      Q = V  ->  V_i V_j (p_i + p_j)      eqs. (20)/(22), (37)/(38)
  FORM_STANDARD  P = p V / y,  Q = Z  ->  Z_i Z_j (p_i/y_i^2 + p_j/y_j^2), with the grad-h
                 terms of the h condition (engine.gather.volume_sums): 1/omega in P for h from
                 the volume, the pair term P_i (Q_j - a_j F_i) for another one
                 (Z = m: the usual m_i m_j (P_i/rho_i^2 + P_j/rho_j^2) of standard SPH; for
                  disph with an ideal gas the same expression as the pair form).

Both are antisymmetric in i, j: momentum is conserved to round-off and sum(U + m v^2/2)
exactly in the time-continuous limit.  gradW_ij is the mean (W(h_i) + W(h_j))/2.
Artificial viscosity (Monaghan 1997, signal velocity) written with V_i:
    Pi_ij = -alpha (f_i + f_j)/2 * v_sig w_ij / 2 for w_ij = v_ij . x_ij / r < 0,
    v_sig = c_i + c_j - beta w_ij, pair weight m_i m_j / rho_arith: V_i V_j rho_h (rho_h the
    harmonic mean of rho = m / V) where h is from the volume, else with the h condition's density
    rho_visc = m n / a (force_sums); f the Balsara (1995) switch, 1 in 1D.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from . import jit
from .box import separation_d
from .kernels import SIGMA, shape

FORM_PAIR = 0
FORM_STANDARD = 1


class FactorParams(NamedTuple):
    """form: FORM_PAIR or FORM_STANDARD; balsara: apply the switch (2D/3D); kid, dim: the kernel."""

    form: int
    balsara: bool
    kid: int
    dim: int


class ForceParams(NamedTuple):
    """The artificial viscosity's coefficients (module docstring; av_alpha is alpha_max when
    the coefficient evolves, engine.viscosity), the conduction coefficient alpha_u (0: off), and
    which terms the h condition needs: offset, the grad-h offset P_i (Q_j - a_j F_i) of an h
    not from the volume (weights parts.hw, factors parts.g_off); visc_mass, the viscosity's pair
    weight m_i m_j / mean(parts.rho_visc) instead of V_i V_j rho_h.  Read at run time, not
    compiled in: each branch goes the same way for every pair, and every combination compiled
    would be a loop more to compile (docs/engine.md)."""

    av_alpha: float
    av_beta: float
    cond_alpha: float
    offset: bool = False
    visc_mass: bool = False


@njit(parallel=True, cache=True)
def _force_factors(parts, prm):
    form = prm.form
    use_balsara = prm.balsara
    kid = prm.kid
    dim = prm.dim
    p = parts.p
    vol = parts.vol
    y = parts.y
    z = parts.z
    omega = parts.omega
    gradh = parts.gradh
    cs = parts.cs
    h = parts.h
    div = parts.div
    curl = parts.curl
    rho = parts.rho
    # written arrays unpacked before the prange (engine.jit)
    p_fac = parts.p_fac
    q_w = parts.q_w
    g_off = parts.g_off
    balsara = parts.balsara
    hinv = parts.hinv
    gnorm = parts.gnorm
    sigma = SIGMA[kid, dim - 1]
    bad = 0
    for i in prange(p.size):
        if form == FORM_PAIR:
            p_fac[i] = p[i] * vol[i]
            q_w[i] = vol[i]
            g_off[i] = 0.0
        else:
            p_fac[i] = p[i] * vol[i] / (y[i] * omega[i])
            q_w[i] = z[i]
            g_off[i] = p_fac[i] * gradh[i]
        if not use_balsara:
            balsara[i] = 1.0
        else:
            a = abs(div[i])
            balsara[i] = a / (a + curl[i] + 1e-4 * cs[i] / h[i])
        hv = 0.5 / h[i]
        hinv[i] = hv
        gn = sigma * hv
        for _k in range(dim):
            gn *= hv
        gnorm[i] = gn
        if not (np.isfinite(balsara[i]) and np.isfinite(vol[i]) and np.isfinite(rho[i]) and np.isfinite(cs[i])):
            bad += 1
    return bad


def force_factors(parts, prm):
    """Per-particle factors of the force loop (module docstring) and the Balsara switch, into
    parts.p_fac, q_w, balsara, and the kernel factors hinv = 1 / H_i, gnorm = sigma / H_i^(d+1)
    (dW/dr(r, h_i) = gnorm_i f'(r hinv_i)).  FORM_STANDARD carries the grad-h terms of the
    Lagrangian derivation (engine.gather.volume_sums): the factor 1 / omega_i with
    h_i = eta V_i^(1/d) (Springel & Hernquist 2002; Price 2012), and for another h condition
    the offset factor g_off_i = P_i F_i of the pair term P_i (Q_j - a_j F_i) (0 in the pair
    form and with h from the volume).  Returns True when every factor of the viscosity term is finite (force_sums' `finite`).
    """
    return 0 == jit.run_loop(_force_factors, parts.p.size, jit.PARALLEL_MIN_SIMPLE, parts, prm)


@njit(inline="always", cache=True)
def _pair_weight(m_i, m_j, vol_i, vol_j, rho_i, rho_j, visc_mass):
    """The viscosity's and conduction's pair weight: m_i m_j / mean(rho) with the h condition's
    density (visc_mass), else V_i V_j times the harmonic mean of rho = m / V."""
    if visc_mass:
        return 2.0 * m_i * m_j / (rho_i + rho_j)
    return vol_i * vol_j * (2.0 * rho_i * rho_j / (rho_i + rho_j))


@njit(inline="always", cache=True)
def _force_one(i, parts, rows, cells, prm, kid, dim, branchless):
    x, v, h, hinv, gnorm, m = parts.x, parts.v_pred, parts.h, parts.hinv, parts.gnorm, parts.m
    vol, cs, p_fac, q_w, balsara = parts.vol, parts.cs, parts.p_fac, parts.q_w, parts.balsara
    offset, visc_mass, cond_alpha = prm.offset, prm.visc_mass, prm.cond_alpha
    conduction = cond_alpha > 0.0
    rho = parts.rho_visc if visc_mass else parts.rho
    g_off, hw = parts.g_off, parts.hw
    row_start, pair_j, pair_n = rows.row_start, rows.j, rows.count
    length, periodic = cells.length, cells.periodic
    av_alpha, av_beta = prm.av_alpha, prm.av_beta
    p, u, cond_lim = parts.p, parts.u, parts.cond_lim
    p_i = u_i = cl_i = 0.0
    if conduction:
        p_i, u_i, cl_i = p[i], u[i], cond_lim[i]
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    du = 0.0
    comp = 0.0
    cs_i = cs[i]
    vs = 2.0 * cs_i
    count = 0
    h_i = h[i]
    hinv_i = hinv[i]
    gn_i = gnorm[i]
    pf_i = p_fac[i]
    qw_i = q_w[i]
    go_i = g_off[i] if offset else 0.0
    hw_i = hw[i] if offset else 0.0
    rho_i = rho[i]
    vol_i = vol[i]
    m_i = m[i]
    bal_i = balsara[i]
    base = row_start[i]
    for k in range(base, base + pair_n[i]):
        j = pair_j[k]
        r2, d0, d1, d2 = separation_d(x, i, j, length, periodic, dim)
        hmax = max(h_i, h[j])
        if r2 >= 4.0 * hmax * hmax or j == i:
            continue
        r = np.sqrt(r2)
        rinv = 1.0 / r
        dwi = gn_i * shape(r * hinv_i, kid)[1]
        if h[j] == h_i:
            dwj = dwi  # constant h (vsph's default): one kernel evaluation
        else:
            dwj = gnorm[j] * shape(r * hinv[j], kid)[1]
        g_mean = 0.5 * (dwi + dwj) * rinv  # gradW_ij = g * (x_i - x_j)
        vdx = (v[i, 0] - v[j, 0]) * d0
        if dim > 1:
            vdx += (v[i, 1] - v[j, 1]) * d1
        if dim > 2:
            vdx += (v[i, 2] - v[j, 2]) * d2
        w = vdx * rinv
        sig = cs_i + cs[j] - av_beta * min(w, 0.0)
        vs = max(vs, sig)
        if branchless:
            # for every pair, times min(w, 0), not branched on the unpredictable sign of w
            # (2D square test: 26% faster); the branch's value whenever the factors are finite
            weight = _pair_weight(m_i, m[j], vol_i, vol[j], rho_i, rho[j], visc_mass)
            visc = -0.25 * av_alpha * (bal_i + balsara[j]) * sig * min(w, 0.0) * weight
        else:
            visc = 0.0
            weight = _pair_weight(m_i, m[j], vol_i, vol[j], rho_i, rho[j], visc_mass) if w < 0.0 or conduction else 0.0
            if w < 0.0:
                visc = -0.25 * av_alpha * (bal_i + balsara[j]) * sig * w * weight
        pi_term = pf_i * q_w[j]
        pj_term = p_fac[j] * qw_i
        if offset:
            # the grad-h terms of an h not from the volume: P_i (Q_j - a_j F_i) (force_factors)
            pi_term -= go_i * hw[j]
            pj_term -= g_off[j] * hw_i
        if conduction:
            # Price (2008) eq. 28 written with V: the pair flux is antisymmetric, so sum(U) is kept;
            # the viscosity's pair weight (its density: rho_visc or m / V)
            v_u = np.sqrt(abs(p_i - p[j]) / (0.5 * (rho_i + rho[j])))
            lim = 0.5 * (cl_i + cond_lim[j])
            du += cond_alpha * lim * v_u * (u_i - u[j]) * weight * 0.5 * (dwi + dwj)
        # each pressure term with its own particle's gradient (the grad-h form)
        g_i = dwi * rinv
        fij = pi_term * g_i + pj_term * dwj * rinv + visc * g_mean
        du += (pi_term * g_i + 0.5 * visc * g_mean) * vdx
        a0 -= fij * d0
        if dim > 1:
            a1 -= fij * d1
        if dim > 2:
            a2 -= fij * d2
        comp += vol[j] * g_mean * vdx
        count += 1
    minv = 1.0 / m[i]
    acc = parts.acc
    acc[i, 0] = a0 * minv
    if dim > 1:
        acc[i, 1] = a1 * minv
    if dim > 2:
        acc[i, 2] = a2 * minv
    parts.dudt[i] = du
    parts.vsig[i] = vs
    parts.compression[i] = comp
    return count


def _make_force_sums(KID, DIM, BRANCHLESS):
    """force_sums compiled for one kernel, dimension and viscosity branch form (`_force_one`);
    the per-particle function is its own compiled function (engine.jit, NamedTuple writes)."""

    @njit(**jit.FAST)
    def per_particle(i, parts, rows, cells, prm):
        return _force_one(i, parts, rows, cells, prm, KID, DIM, BRANCHLESS)

    def force_sums_kd(parts, rows, cells, prm):
        KID, DIM, BRANCHLESS  # noqa: B018  the cache key (engine.jit.calling)
        n = parts.x.shape[0]
        pairs = 0
        for i in prange(n):
            pairs += one(np.int64(i), parts, rows, cells, prm)  # noqa: F821  bound by jit.calling
        return pairs

    return njit(parallel=True, **jit.FAST)(jit.calling(force_sums_kd, one=per_particle))


def force_sums(parts, rows, cells, prm, kid, finite=True):
    """Accelerations, dU/dt, the signal velocity and the compression rate
    D_i = sum_j V_j v_ij . gradW_ij (FORMULATION.md; mean gradient), which integrated schemes
    need for (27) and (39), into parts.acc, dudt, vsig, compression.  Returns the pair count.
    Loops over the pair list `rows` (pairs r < 2 max(h_i, h_j) of it), with the factors of
    `force_factors`.  The pressure term uses each particle's own kernel gradient,
    P_i Q_j gradW(h_i) + P_j Q_i gradW(h_j) (the grad-h form; antisymmetric), the viscosity the
    mean gradient.  `finite` (force_factors' result) allows the branch-free viscosity.
    `prm` (ForceParams): the coefficients, the grad-h offset P_i (Q_j - a_j F_i) of an h
    condition not from the volume, and the viscosity's density rho_visc (the h condition's
    m_i n_i / a_i: with rho = m / V the weight V_i V_j rho_h vanishes with the smaller V).
    With prm.cond_alpha > 0 the energy equation gets artificial conduction of the specific
    internal energy parts.u (Price 2008; signal speed sqrt(|p_i - p_j| / rho_bar), which
    vanishes across a contact in pressure equilibrium; limiter parts.cond_lim, engine.viscosity;
    rho_bar and the pair weight with the viscosity's density).
    """
    fn = jit.specialised(_make_force_sums, int(kid), parts.x.shape[1], bool(finite))
    return jit.run_loop(fn, parts.x.shape[0], jit.PARALLEL_MIN_PAIRS, parts, rows, cells, prm)
