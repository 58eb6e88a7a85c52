r"""Neighbour search: a cell list that builds a Verlet neighbour list in linear time, and the
streaming profile that keeps the list valid in a fast shear flow.

The neighbour list holds every pair (i < j) with at least one free grain whose surfaces are closer
than ``extra`` (m), sorted by the pair key ``i * N + j``. The solver reuses it over many steps and
asks for a rebuild once a pair it did not list could have come within reach (see
:func:`list_margin`), so the contacts it derives do not depend on when the list was built.

Streaming profile (a list valid in a moving frame)
--------------------------------------------------
A flow down the incline carries every grain along x at up to tens of √(g d): a list checked
against the grains' absolute displacements would be rebuilt every step although neighbours
barely move with respect to each other. The validity test therefore measures displacements
from a streaming profile U(y) (m/s, along x), piecewise linear on nodes y_k = y_b + k b
(y_b the highest centre of a glued grain, b the bin width) with U(y ≤ y_b) = 0 and U constant
above the last node; U_k (k ≥ 1) is the mean x-velocity of the free grains within b/2 of y_k
when the list is built (the previous node's value where a bin is empty). Any U would do for
correctness: only its Lipschitz constant Λ = max_k |U_k − U_(k−1)| / b enters the bound. A glued
grain is taken to stream with 0, which is U at its height or within Λ |y_i − y_j| of it.

With τ the time since the build, a free grain's displacement Δ_a splits into U(y_a,ref) τ x̂
and a deviation d̃_a; its velocity into U(y_a) x̂ and ṽ_a. For any pair, |U(y_i) − U(y_j)| ≤
Λ |y_i − y_j|, so a pair whose centres were more than ρ + e apart at the build (ρ = r_i + r_j,
e = ``extra``) is now more than (ρ + e)(1 − Λ τ) − 2 D̃ apart (D̃ = max_a |d̃_a|), and its
relative velocity is at most 2 Ṽ + Λ s at separation s (Ṽ = max_a |ṽ_a|). The solver needs
every pair whose gap at the predicted configuration (a further (1 − θ) Δt of relative motion)
is below alert + Δt |v_i − v_j|. That holds for every unlisted pair while

    M = (2 r_max + e)(1 − Λ τ)(1 − c) − 2 r_max − 2 D̃ (1 − c) − alert − 2 (2 − θ) Δt Ṽ > 0,

with c = (2 − θ) Δt Λ (the worst pair has ρ = 2 r_max). With U = 0 this is the classic test on
absolute displacements. In a steady chute flow the deviations are the granular agitation,
~1 √(g d), so a list lasts several steps where the absolute test rebuilt it every step, with a
reach e of about alert + skin instead of alert + skin + 4 Δt max |v|.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .space import minimum_image


@njit(cache=True)
def _grown(a, n, length):
    """A new int64 array of ``length`` holding a[:n] (a loop: a slice assignment would compile
    numba's broadcasting and its shape-error messages, ~5 s of one core)."""
    out = np.empty(length, dtype=np.int64)
    for k in range(n):
        out[k] = a[k]
    return out


@njit(cache=True)
def build_neighbor_list(x, y, radius, n_free, box_length, extra):
    """Pairs (i < j) with gap < ``extra``, i or j free, sorted by key i·N + j.

    Parameters
    ----------
    x, y : (N,) float64, m. Positions, x in [0, L).
    radius : (N,) float64, m.
    n_free : int. Grains 0 … n_free−1 are free, the rest glued (glued pairs are skipped).
    box_length : float, m. Period L in x.
    extra : float, m. Gap below which a pair is listed (alert distance + skin).

    Returns
    -------
    pair_i, pair_j : (P,) int64 arrays.

    Grains are binned (counting sort) into square-ish cells at least 2 r_max + extra wide; each
    grain i gathers its partners j > i from the 3 × 3 cells around it and sorts them (a few, by
    insertion), so the list comes out in key order with no global sort: O(N).
    """
    n = x.shape[0]
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    rmax = radius.max()
    cell = 2.0 * rmax + extra
    ncx = int(box_length // cell)
    if ncx < 1:
        ncx = 1
    cwx = box_length / ncx
    ymin = y.min()
    ncy = int((y.max() - ymin) // cell) + 1
    ncell = ncx * ncy
    cell_of = np.empty(n, dtype=np.int64)
    count = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        cx = int(x[i] / cwx)
        if cx >= ncx:
            cx = ncx - 1
        if cx < 0:
            cx = 0
        cy = int((y[i] - ymin) / cell)
        if cy >= ncy:
            cy = ncy - 1
        c = cy * ncx + cx
        cell_of[i] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):        # grains of a cell in ascending index order
        c = cell_of[i]
        members[start[c]] = i
        start[c] += 1
    # neighbouring cell columns, without duplicates when the box has fewer than 3 columns
    if ncx >= 3:
        n_off = 3
        off0 = -1
    elif ncx == 2:
        n_off = 2
        off0 = 0
    else:
        n_off = 1
        off0 = 0
    cap = 8 * n + 16
    pi = np.empty(cap, dtype=np.int64)
    pj = np.empty(cap, dtype=np.int64)
    buf = np.empty(64, dtype=np.int64)
    n_pairs = 0
    for i in range(n):
        c = cell_of[i]
        cxi = c % ncx
        cyi = c // ncx
        nb = 0
        for dcy in range(-1, 2):
            cy = cyi + dcy
            if cy < 0 or cy >= ncy:
                continue
            for k in range(n_off):
                cx = (cxi + off0 + k) % ncx
                cc = cy * ncx + cx
                for m in range(count[cc], count[cc + 1]):
                    j = members[m]
                    if j <= i or (i >= n_free and j >= n_free):
                        continue
                    dx = minimum_image(x[i] - x[j], box_length)
                    dy = y[i] - y[j]
                    reach = radius[i] + radius[j] + extra
                    if dx * dx + dy * dy < reach * reach:
                        if nb == buf.shape[0]:
                            buf = _grown(buf, nb, 2 * nb)
                        # insertion into the sorted partners of i
                        q = nb
                        while q > 0 and buf[q - 1] > j:
                            buf[q] = buf[q - 1]
                            q -= 1
                        buf[q] = j
                        nb += 1
        if n_pairs + nb > cap:
            cap = 2 * (n_pairs + nb)
            pi = _grown(pi, n_pairs, cap)
            pj = _grown(pj, n_pairs, cap)
        for q in range(nb):
            pi[n_pairs] = i
            pj[n_pairs] = buf[q]
            n_pairs += 1
    return pi[:n_pairs].copy(), pj[:n_pairs].copy()


@njit(cache=True)
def brute_force_pairs(x, y, radius, n_free, box_length, extra):
    """Reference O(N²) version of :func:`build_neighbor_list` (for tests)."""
    n = x.shape[0]
    out_i = []
    out_j = []
    for i in range(n):
        for j in range(i + 1, n):
            if i >= n_free and j >= n_free:
                continue
            dx = minimum_image(x[i] - x[j], box_length)
            dy = y[i] - y[j]
            reach = radius[i] + radius[j] + extra
            if dx * dx + dy * dy < reach * reach:
                out_i.append(i)
                out_j.append(j)
    return np.array(out_i, dtype=np.int64), np.array(out_j, dtype=np.int64)


@njit(cache=True)
def streaming_profile(y, vx, n_free, y_base, bin_width):
    """Nodes U_k (m/s) of the streaming profile (module docstring) and its Lipschitz constant Λ
    (1/s), from the free grains' heights y (m) and x-velocities vx (m/s); y_base (m) the
    highest glued centre, bin_width b (m). U_0 = 0 at y_base."""
    top = y_base
    for a in range(n_free):
        top = max(top, y[a])
    k_max = int((top - y_base) / bin_width) + 2
    total = np.zeros(k_max + 1)
    count = np.zeros(k_max + 1)
    for a in range(n_free):
        k = int(math.floor((y[a] - y_base) / bin_width + 0.5))
        if 1 <= k <= k_max:
            total[k] += vx[a]
            count[k] += 1.0
    u = np.zeros(k_max + 1)
    lip = 0.0
    for k in range(1, k_max + 1):
        u[k] = total[k] / count[k] if count[k] > 0.0 else u[k - 1]
        lip = max(lip, abs(u[k] - u[k - 1]) / bin_width)
    return u, lip


@njit(cache=True, inline="always")
def profile_at(u, y_base, bin_width, yy):
    """U(yy) (m/s) of the streaming profile with nodes u (module docstring)."""
    s = (yy - y_base) / bin_width
    if s <= 0.0:
        return 0.0
    k = int(s)
    if k >= u.shape[0] - 1:
        return u[u.shape[0] - 1]
    w = s - k
    return (1.0 - w) * u[k] + w * u[k + 1]


@njit(cache=True)
def largest_relative_speed(vx, vy, y, n_free, u, y_base, bin_width):
    """Ṽ (m/s) of the module docstring: the largest speed of a grain relative to the streaming
    profile with nodes u (free grains; the glued ones, at rest, relative to the lab), from the
    velocities vx, vy (m/s) and heights y (m) of all grains (free first)."""
    dev_v = 0.0
    for a in range(vx.shape[0]):
        ux = vx[a]
        if a < n_free:
            ux -= profile_at(u, y_base, bin_width, y[a])
        dev_v = max(dev_v, math.sqrt(ux * ux + vy[a] * vy[a]))
    return dev_v


@njit(cache=True)
def list_margin(extra, r_max, lip, tau, dev_disp, dev_speed, alert, theta, dt):
    """M (m) of the module docstring: the list built with reach ``extra`` (m) still holds every
    pair the solver needs while M > 0. r_max (m) the largest radius, lip Λ (1/s), tau τ (s) the
    time since the build, dev_disp D̃ (m), dev_speed Ṽ (m/s), alert (m), theta θ, dt Δt (s)."""
    a = lip * tau
    c = (2.0 - theta) * dt * lip
    if a >= 1.0 or c >= 1.0:
        return -1.0
    return ((2.0 * r_max + extra) * (1.0 - a) * (1.0 - c) - 2.0 * r_max
            - 2.0 * dev_disp * (1.0 - c) - alert - 2.0 * (2.0 - theta) * dt * dev_speed)
