"""The terms both gather variants (engine.gather) are made of: the h condition's weights, its
safeguarded Newton step and grad-h terms, the scratch sums of the 2D/3D variant, a pair's
velocity terms and kernel-matrix entry.

The h condition sum_j a_j W(r_ij, h_i) h_i^d = a_i eta^d (Springel & Hernquist 2002 for a = m;
Hopkins 2013, MNRAS 428, 2840, for general a) is solved per particle; its grad-h terms are
Hopkins' eq. 8 (engine.gather.volume_sums gives them in full).
"""

import numpy as np
from numba import njit

from .kernels import SIGMA, matrix_entry, shape_clamped

# what the h condition sum_j a_j W(r_ij, h_i) h_i^d = a_i eta^d counts (kernel.h_from):
H_FROM_VOLUME = 0  # a = Z: n = y, h_i = eta V_i^(1/d) with the scheme's own V = Z / y
H_FROM_NUMBER = 1  # a = 1: the number density (SWIFT; Hopkins 2013)
H_FROM_MASS = 2  # a = m: the mass density (standard SPH's own, for any scheme)
H_FROM = {"volume": H_FROM_VOLUME, "number_density": H_FROM_NUMBER, "mass_density": H_FROM_MASS}


@njit(inline="always", cache=True)
def powd(x, dim):
    """x**dim for a small constant integer dim (folded at compile time)."""
    if dim == 1:
        return x
    if dim == 2:
        return x * x
    return x * x * x


@njit(inline="always", cache=True)
def pair_dv(i, j, v, d0, d1, d2, dim, g):
    """g v_ij . x_ij and the curl components g (v_ij x x_ij) of one pair."""
    vx = v[i, 0] - v[j, 0]
    if dim == 1:
        return g * vx * d0, 0.0, 0.0, 0.0
    vy = v[i, 1] - v[j, 1]
    if dim == 2:
        return g * (vx * d0 + vy * d1), 0.0, 0.0, g * (vx * d1 - vy * d0)
    vz = v[i, 2] - v[j, 2]
    return (
        g * (vx * d0 + vy * d1 + vz * d2),
        g * (vy * d2 - vz * d1),
        g * (vz * d0 - vx * d2),
        g * (vx * d1 - vy * d0),
    )


@njit(inline="always", cache=True)
def h_step(hi, fh, dfh, lo_h, hi_h, have_upper, cap):
    """One safeguarded Newton step on f(h) = y(h) h^d - Z eta^d inside the bracket (lo_h, hi_h);
    returns the next h, the bracket, and 1 if f < 0 at the cap (the particle wants more h
    than the cell list reaches)."""
    if fh < 0.0:
        lo_h = hi
        if hi >= cap:
            return hi, lo_h, hi_h, have_upper, 1
    else:
        hi_h = hi
        have_upper = True
    h_new = hi - fh / dfh if dfh > 0.0 else 2.0 * hi
    if not (h_new > lo_h and (not have_upper or h_new < hi_h)):
        if have_upper and lo_h > 0.0:
            h_new = 0.5 * (lo_h + hi_h)
        elif have_upper:
            h_new = 0.5 * hi
        else:
            h_new = 2.0 * hi
    # past the cell reach: evaluate at the cap, which flags the particle if f is still < 0
    return min(h_new, cap), lo_h, hi_h, have_upper, 0


@njit(inline="always", cache=True)
def pair_weight(r2, i, j, h, norm_i, hinv_i, kid, dim):
    """The symmetrised kernel-matrix entry of pair (i, j) at constant h (kernels.matrix_entry);
    j's factors are formed only where h_j != h_i."""
    r = np.sqrt(r2)
    if h[j] == h[i]:
        return matrix_entry(r, hinv_i, norm_i, hinv_i, norm_i, kid, False)
    hinv_j = 0.5 / h[j]
    return matrix_entry(r, hinv_i, norm_i, hinv_j, SIGMA[kid, dim - 1] * powd(hinv_j, dim), kid, True)


@njit(inline="always", cache=True)
def h_density(yi, dyi, norm, hinv, af, ah, h_from):
    """n_i and dn_i/dh of the h condition: y_i itself with h from the volume, else from the
    sums sum_j a_j f, sum_j a_j (d f + s f') of its weights."""
    if h_from == H_FROM_VOLUME:
        return yi, dyi
    return norm * af, -2.0 * norm * hinv * ah


@njit(inline="always", cache=True)
def grad_h_terms(i, parts, hi, yi, dyi, ni, dni, adaptive, dim, h_from):
    """Particle i's grad-h terms (volume_sums): omega_i with h from the volume; else omega_i = 1
    and F_i = k dy_i/dh / (1 + k dn_i/dh), k = h_i / (d n_i); n_i into parts.h_dens."""
    if not adaptive:
        parts.omega[i] = 1.0
        parts.gradh[i] = 0.0
    elif h_from == H_FROM_VOLUME:
        parts.omega[i] = 1.0 + hi * dyi / (dim * yi)
        parts.gradh[i] = 0.0
    else:
        k = hi / (dim * ni)
        parts.omega[i] = 1.0
        parts.gradh[i] = k * dyi / (1.0 + k * dni)
    parts.h_dens[i] = ni


@njit(inline="always", cache=True)
def h_sums(buf, nloc, hinv, kid, dim, h_from):
    """sum_k Z_k f(s_k), sum_k Z_k (d f + s f')(s_k) and the count of s_k < 1, s_k = r_k / H,
    over the scratch list (rows r, Z), and the same two sums with the h condition's weights a
    (row 6) unless h_from is the volume's.  One branch-free loop for each case, so that the
    compiler vectorises either with h_from read at run time."""
    sf = 0.0
    sh = 0.0
    af = 0.0
    ah = 0.0
    cnt = 0
    if h_from == H_FROM_VOLUME:
        for k in range(nloc):
            s = buf[0, k] * hinv
            f, df = shape_clamped(s, kid)
            zk = buf[1, k]
            sf += zk * f
            sh += zk * (dim * f + s * df)
            cnt += 1 if s < 1.0 else 0
        return sf, sh, af, ah, cnt
    for k in range(nloc):
        s = buf[0, k] * hinv
        f, df = shape_clamped(s, kid)
        zk = buf[1, k]
        ak = buf[6, k]
        sf += zk * f
        sh += zk * (dim * f + s * df)
        af += ak * f
        ah += ak * (dim * f + s * df)
        cnt += 1 if s < 1.0 else 0
    return sf, sh, af, ah, cnt


@njit(inline="always", cache=True)
def dv_sums(buf, nloc, hinv, kid, dim):
    """sum_k f'(s_k) times the rows Z v_ij.x_ij / r, Z (v_ij x x_ij) / r of the scratch list
    (the curl rows that the dimension has: z in 2D, all three in 3D)."""
    dv = 0.0
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    for k in range(nloc):
        df = shape_clamped(buf[0, k] * hinv, kid)[1]
        dv += buf[2, k] * df
        if dim > 1:
            c2 += buf[5, k] * df
        if dim > 2:
            c0 += buf[3, k] * df
            c1 += buf[4, k] * df
    return dv, c0, c1, c2
