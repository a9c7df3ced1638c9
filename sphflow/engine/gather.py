"""The gather: y_i = sum_j Z_j W(r_ij, h_i), the h that goes with it, and the pair list.

Every scheme is a choice of Z_i (FORMULATION.md, notation): this sum gives V_i = Z_i / y_i
and rho_i = m_i / V_i.  One scan of the neighbour cells per particle fills its row of the
pair list (engine.neighbours.PairRows), which the force loop and the kernel matrix then use.
Two variants of the per-particle work, chosen by dimension: in 1D (~5 neighbours) the scan
sums at the starting h and Newton iterations loop over the row (`_volume_one_list`); in 2D
and 3D the scan writes r, Z and the v_ij terms into a scratch the compiler vectorises over
(`_volume_one`).  The terms both are made of: engine.gather_terms.  Measurements:
docs/engine.md.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from . import jit
from .box import separation_d
from .gather_terms import (
    H_FROM_VOLUME,
    dv_sums,
    grad_h_terms,
    h_density,
    h_step,
    h_sums,
    pair_dv,
    pair_weight,
    powd,
)
from .kernels import SIGMA, shape


class GatherParams(NamedTuple):
    """eta = h / V^(1/d); adaptive: solve for h (else keep it); h_tol, max_iter of that solve;
    store_w: also store the symmetrised kernel-matrix entries beside the pair list; h_from: the
    h condition's weights (H_FROM_*; parts.hw holds a unless it is the volume's)."""

    eta: float
    adaptive: bool
    h_tol: float
    max_iter: int
    store_w: bool
    h_from: int


@njit(inline="always", cache=True)
def _volume_one_list(i, parts, cells, rows, prm, kid, dim):
    """The gather for particle i without scratch (1D: short rows); returns 1 if its h hit the cap.

    The scan takes the sums at the starting h and fills row i of the pair list; further
    Newton iterations and the final div/curl sums loop over the row.
    """
    x, v, h, z, hw = parts.x, parts.v_pred, parts.h, parts.z, parts.hw
    cell_of, cell_start, nbr_ptr, nbr_cells = cells.cell_of, cells.cell_start, cells.nbr_ptr, cells.nbr_cells
    length, periodic = cells.length, cells.periodic
    row_start, pair_j, pair_n, pair_w, h_cap = rows.row_start, rows.j, rows.count, rows.w, rows.h_cap
    eta, adaptive, h_tol, max_iter, store_w = prm.eta, prm.adaptive, prm.h_tol, prm.max_iter, prm.store_w
    h_from = prm.h_from
    sigma = SIGMA[kid, dim - 1]
    hi = h[i]
    cap = h_cap[i]
    target = (z[i] if h_from == H_FROM_VOLUME else hw[i]) * powd(eta, dim)
    lo_h = 0.0
    hi_h = cap
    have_upper = False
    capped = 0
    base = row_start[i]
    hinv_i = 0.5 / cap
    norm_i = sigma * powd(hinv_i, dim)
    # pass 1: scan the cells, keep the candidates of the pair list, sum at the starting h
    hinv = 0.5 / hi
    reach2 = 4.0 * hi * hi
    sf = 0.0
    sh = 0.0
    af = 0.0  # the h condition's sums with the weights a = hw (h_from not the volume)
    ah = 0.0
    count = 0
    dv = 0.0
    c0 = 0.0
    c1 = 0.0
    c2 = 0.0
    npair = 0
    c = cell_of[i]
    for kk in range(nbr_ptr[c], nbr_ptr[c + 1]):
        b = nbr_cells[kk]
        for j in range(cell_start[b], cell_start[b + 1]):
            r2, d0, d1, d2 = separation_d(x, i, j, length, periodic, dim)
            hm = max(cap, h_cap[j])
            if r2 >= 4.0 * hm * hm:
                continue
            pair_j[base + npair] = j
            if store_w:
                pair_w[base + npair] = pair_weight(r2, i, j, h_cap, norm_i, hinv_i, kid, dim)
            npair += 1
            if r2 >= reach2:
                continue
            r = np.sqrt(r2)
            s = r * hinv
            f, df = shape(s, kid)
            zj = z[j]
            sf += zj * f
            sh += zj * (dim * f + s * df)
            if h_from != H_FROM_VOLUME:
                af += hw[j] * f
                ah += hw[j] * (dim * f + s * df)
            count += 1
            if r > 0.0:
                e, e0, e1, e2 = pair_dv(i, j, v, d0, d1, d2, dim, zj * df / r)
                dv += e
                c0 += e0
                c1 += e1
                c2 += e2
    pair_n[i] = npair
    fresh = True  # dv, c* belong to the h of the last evaluation
    it = 0
    while True:
        norm = sigma * powd(hinv, dim)  # sigma / H^d
        yi = norm * sf
        dyi = -2.0 * norm * hinv * sh  # sum_j Z_j dW/dh
        ni, dni = h_density(yi, dyi, norm, hinv, af, ah, h_from)
        h_eval = hi
        hinv_eval = hinv
        count_eval = count
        it += 1
        if not adaptive:
            break
        hd = powd(hi, dim)
        fh = ni * hd - target
        if abs(fh) <= h_tol * target:
            break
        hi, lo_h, hi_h, have_upper, capped = h_step(hi, fh, dni * hd + dim * ni * hd / hi, lo_h, hi_h, have_upper, cap)
        if capped or it >= max_iter:
            break
        hinv = 0.5 / hi
        reach2 = 4.0 * hi * hi
        sf = 0.0
        sh = 0.0
        af = 0.0
        ah = 0.0
        count = 0
        for k in range(base, base + npair):
            j = pair_j[k]
            r2 = separation_d(x, i, j, length, periodic, dim)[0]
            if r2 >= reach2:
                continue
            s = np.sqrt(r2) * hinv
            f, df = shape(s, kid)
            sf += z[j] * f
            sh += z[j] * (dim * f + s * df)
            if h_from != H_FROM_VOLUME:
                af += hw[j] * f
                ah += hw[j] * (dim * f + s * df)
            count += 1
        fresh = False
    if not fresh:
        # div and curl at the final h, from the list
        reach2 = 4.0 * h_eval * h_eval
        dv = 0.0
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        for k in range(base, base + npair):
            j = pair_j[k]
            r2, d0, d1, d2 = separation_d(x, i, j, length, periodic, dim)
            if r2 >= reach2 or r2 == 0.0:
                continue
            r = np.sqrt(r2)
            df = shape(r * hinv_eval, kid)[1]
            e, e0, e1, e2 = pair_dv(i, j, v, d0, d1, d2, dim, z[j] * df / r)
            dv += e
            c0 += e0
            c1 += e1
            c2 += e2
    gfac = sigma * powd(hinv_eval, dim) * hinv_eval / yi  # dW/dr = sigma H^-(d+1) f'
    parts.y[i] = yi
    parts.div[i] = dv * gfac
    parts.curl[i] = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) * gfac
    parts.n_ngb[i] = count_eval
    grad_h_terms(i, parts, h_eval, yi, dyi, ni, dni, adaptive, dim, h_from)
    h[i] = hi
    return capped


# the 2D/3D gather works on particles in chunks; each chunk owns one scratch buffer
VOLUME_CHUNK = 64


@njit(inline="always", cache=True)
def _volume_one(i, parts, cells, rows, prm, buf, kid, dim):
    """The gather for particle i in 2D/3D; returns 1 if its h hit the cap.

    One scan of the neighbour cells fills row i of the pair list and, for the j within the
    cap 2 hcap_i, the scratch rows r_ij, Z_j, Z_j v_ij.x_ij / r, Z_j (v_ij x x_ij) / r; the
    h iteration and the div/curl sums then run over the scratch only.
    """
    x, v, h, z, hw = parts.x, parts.v_pred, parts.h, parts.z, parts.hw
    cell_of, cell_start, nbr_ptr, nbr_cells = cells.cell_of, cells.cell_start, cells.nbr_ptr, cells.nbr_cells
    length, periodic = cells.length, cells.periodic
    row_start, pair_j, pair_n, pair_w, h_cap = rows.row_start, rows.j, rows.count, rows.w, rows.h_cap
    eta, adaptive, h_tol, max_iter, store_w = prm.eta, prm.adaptive, prm.h_tol, prm.max_iter, prm.store_w
    h_from = prm.h_from
    sigma = SIGMA[kid, dim - 1]
    hi = h[i]
    cap = h_cap[i]
    cap2 = 4.0 * cap * cap
    target = (z[i] if h_from == H_FROM_VOLUME else hw[i]) * powd(eta, dim)
    base = row_start[i]
    hinv_i = 0.5 / cap
    norm_i = sigma * powd(hinv_i, dim)
    npair = 0
    nloc = 0
    vi0 = v[i, 0]
    vi1 = v[i, 1] if dim > 1 else 0.0
    vi2 = v[i, 2] if dim > 2 else 0.0
    c = cell_of[i]
    for kk in range(nbr_ptr[c], nbr_ptr[c + 1]):
        b = nbr_cells[kk]
        for j in range(cell_start[b], cell_start[b + 1]):
            r2, d0, d1, d2 = separation_d(x, i, j, length, periodic, dim)
            hm = max(cap, h_cap[j])
            if r2 >= 4.0 * hm * hm:
                continue
            pair_j[base + npair] = j
            if store_w:
                pair_w[base + npair] = pair_weight(r2, i, j, h_cap, norm_i, hinv_i, kid, dim)
            npair += 1
            if r2 >= cap2:
                continue
            r = np.sqrt(r2)
            zj = z[j]
            g = zj / r if r > 0.0 else 0.0
            vx = vi0 - v[j, 0]
            buf[0, nloc] = r
            buf[1, nloc] = zj
            if h_from != H_FROM_VOLUME:
                buf[6, nloc] = hw[j]
            if dim == 1:
                buf[2, nloc] = g * vx * d0
            else:
                vy = vi1 - v[j, 1]
                if dim == 2:
                    buf[2, nloc] = g * (vx * d0 + vy * d1)
                else:
                    vz = vi2 - v[j, 2]
                    buf[2, nloc] = g * (vx * d0 + vy * d1 + vz * d2)
                    buf[3, nloc] = g * (vy * d2 - vz * d1)
                    buf[4, nloc] = g * (vz * d0 - vx * d2)
                buf[5, nloc] = g * (vx * d1 - vy * d0)
            nloc += 1
    pair_n[i] = npair

    lo_h = 0.0
    hi_h = cap
    have_upper = False
    capped = 0
    it = 0
    while True:
        hinv = 0.5 / hi
        sf, sh, af, ah, count = h_sums(buf, nloc, hinv, kid, dim, h_from)
        norm = sigma * powd(hinv, dim)  # sigma / H^d
        yi = norm * sf
        dyi = -2.0 * norm * hinv * sh  # sum_j Z_j dW/dh
        ni, dni = h_density(yi, dyi, norm, hinv, af, ah, h_from)
        h_eval = hi
        it += 1
        if not adaptive:
            break
        hd = powd(hi, dim)
        fh = ni * hd - target
        if abs(fh) <= h_tol * target:
            break
        hi, lo_h, hi_h, have_upper, capped = h_step(hi, fh, dni * hd + dim * ni * hd / hi, lo_h, hi_h, have_upper, cap)
        if capped or it >= max_iter:
            break
    hinv = 0.5 / h_eval
    dv, c0, c1, c2 = dv_sums(buf, nloc, hinv, kid, dim)
    gfac = sigma * powd(hinv, dim) * hinv / yi  # dW/dr = sigma H^-(d+1) f'
    parts.y[i] = yi
    parts.div[i] = dv * gfac
    parts.curl[i] = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) * gfac
    parts.n_ngb[i] = count
    grad_h_terms(i, parts, h_eval, yi, dyi, ni, dni, adaptive, dim, h_from)
    h[i] = hi
    return capped


def _make_volume_sums(KID, DIM):
    """volume_sums compiled for one kernel and dimension (constants folded); the h condition
    (prm.h_from) is read at run time: a branch that goes the same way for every pair, which
    halves the variants a suite compiles (each ~9 CPU-s, docs/engine.md).

    The per-particle functions are compiled as functions of their own (LLVM inlines them),
    not inlined into the prange body: see engine.jit on writes through NamedTuples."""

    @njit(**jit.FAST)
    def listed(i, parts, cells, rows, prm):
        return _volume_one_list(i, parts, cells, rows, prm, KID, DIM)

    @njit(**jit.FAST)
    def scratch(i, parts, cells, rows, prm, buf):
        return _volume_one(i, parts, cells, rows, prm, buf, KID, DIM)

    def volume_sums_kd(parts, cells, rows, prm):
        KID, DIM  # noqa: B018  the specialisation, in the cache key (engine.jit.calling)
        n = parts.x.shape[0]
        n_capped = 0
        if DIM == 1:
            for i in prange(n):
                n_capped += one_listed(np.int64(i), parts, cells, rows, prm)  # noqa: F821  jit.calling
            return n_capped
        row_start = rows.row_start
        max_cand = 1
        for i in range(n):
            max_cand = max(max_cand, row_start[i + 1] - row_start[i])
        n_chunks = (n + VOLUME_CHUNK - 1) // VOLUME_CHUNK
        for ch in prange(n_chunks):
            buf = np.empty((6 if prm.h_from == H_FROM_VOLUME else 7, max_cand))
            capped = 0
            for i in range(ch * VOLUME_CHUNK, min(n, (ch + 1) * VOLUME_CHUNK)):
                capped += one_scratch(np.int64(i), parts, cells, rows, prm, buf)  # noqa: F821  jit.calling
            n_capped += capped
        return n_capped

    return njit(parallel=True, **jit.FAST)(jit.calling(volume_sums_kd, one_listed=listed, one_scratch=scratch))


def volume_sums(parts, cells, rows, prm, kid):
    """Gather y_i = sum_j Z_j W(r_ij, h_i) and, with prm.adaptive, solve the h condition for h_i.

    parts: engine.particles.LoopParticles (reads x, v_pred, h, z, hw; writes y, div, curl,
    n_ngb, omega, gradh, h_dens and, when adaptive, h).  The h condition
    n_i(h) h^d = a_i eta^d, n_i = sum_j a_j W(r_ij, h), is monotone in h; it is solved per
    particle by Newton's method kept inside a bisection bracket (as Gadget/SWIFT do for
    rho h^d = m eta^d).  prm.h_from picks a: H_FROM_VOLUME a = Z (n = y: V_i = (h_i / eta)^d),
    H_FROM_NUMBER a = 1, H_FROM_MASS a = m (parts.hw).  div_i = sum_j Z_j v_ij . gradW_ij / y_i
    (approximates -div v, FORMULATION.md D_i in gather form), |curl v|_i for the Balsara
    switch, and the grad-h terms of the Lagrangian derivation with this h (Springel & Hernquist
    2002; Hopkins 2013, MNRAS 428, 2840, eq. 8, with its general h condition):

        grad_i y_i = sum_j (Z_j - a_j F_i) gradW_ij(h_i),  F_i = k dy_i/dh / (1 + k dn_i/dh),
        k = h_i / (d n_i),

    as omega_i = 1 + h_i / (d y_i) dy_i/dh (for a = Z, Z_j - Z_j F_i = Z_j / omega_i) and
    gradh F_i = 0 with h from the volume; omega_i = 1 and gradh F_i otherwise (1 and 0 at
    constant h); h_dens = n_i.  h may not exceed rows.h_cap (the cell list's reach): returns the number of particles that
    wanted more, and the caller rebuilds the grid with more room and calls again.

    Fills rows (row i: rows.j[row_start[i]:row_start[i] + count[i]], in cell-scan order, every
    j with r_ij < 2 max(hcap_i, hcap_j)); with prm.store_w (constant h only, h = h_cap) also
    each listed pair's symmetrised kernel-matrix entry in rows.w (engine.matrix then copies).
    """
    if prm.store_w and prm.adaptive:
        raise ValueError("pair weights are stored only at constant h")
    fn = jit.specialised(_make_volume_sums, int(kid), parts.x.shape[1])
    return jit.run_loop(fn, parts.x.shape[0], jit.PARALLEL_MIN_PAIRS, parts, cells, rows, prm)


@njit(parallel=True, cache=True)
def _volume_and_density(z, y, m, vol, rho):
    for i in prange(z.size):
        vol[i] = z[i] / y[i]
        rho[i] = m[i] / vol[i]


def volume_and_density(parts):
    """V_i = Z_i / y_i and rho_i = m_i / V_i (FORMULATION.md, notation), into parts.vol, parts.rho."""
    jit.run_loop(
        _volume_and_density, parts.z.size, jit.PARALLEL_MIN_SIMPLE, parts.z, parts.y, parts.m, parts.vol, parts.rho
    )
