"""Neighbour search: a cell list that builds a Verlet neighbour list in linear time.

The neighbour list holds every pair (i < j) with at least one free grain whose surfaces are closer
than ``extra`` (m), sorted by the pair key ``i * N + j``. The solver reuses it over many steps and
asks for a rebuild once a grain has moved more than half the Verlet skin (see solver.advance), so
the contacts it derives do not depend on when the list was built.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .space import minimum_image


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
                            buf2 = np.empty(2 * nb, dtype=np.int64)
                            buf2[:nb] = buf[:nb]
                            buf = buf2
                        # insertion into the sorted partners of i
                        q = nb
                        while q > 0 and buf[q - 1] > j:
                            buf[q] = buf[q - 1]
                            q -= 1
                        buf[q] = j
                        nb += 1
        if n_pairs + nb > cap:
            cap = 2 * (n_pairs + nb)
            pi2 = np.empty(cap, dtype=np.int64)
            pj2 = np.empty(cap, dtype=np.int64)
            pi2[:n_pairs] = pi[:n_pairs]
            pj2[:n_pairs] = pj[:n_pairs]
            pi = pi2
            pj = pj2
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
