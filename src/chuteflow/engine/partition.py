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
    """
    n = x.shape[0]
    rmax = radius.max()
    cell = 2.0 * rmax + extra
    ncx = int(box_length // cell)
    if ncx < 1:
        ncx = 1
    cwx = box_length / ncx
    ymin = y.min()
    ncy = int((y.max() - ymin) // cell) + 1
    head = -np.ones(ncx * ncy, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    cx_of = np.empty(n, dtype=np.int64)
    cy_of = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx = int(x[i] / cwx)
        if cx >= ncx:
            cx = ncx - 1
        if cx < 0:
            cx = 0
        cy = int((y[i] - ymin) / cell)
        if cy >= ncy:
            cy = ncy - 1
        cx_of[i] = cx
        cy_of[i] = cy
        c = cy * ncx + cx
        nxt[i] = head[c]
        head[c] = i
    # neighbouring cell columns, without duplicates when the box has fewer than 3 columns
    if ncx >= 3:
        offsets = np.array([-1, 0, 1])
    elif ncx == 2:
        offsets = np.array([0, 1])
    else:
        offsets = np.array([0])
    cap = 8 * n + 16
    pi = np.empty(cap, dtype=np.int64)
    pj = np.empty(cap, dtype=np.int64)
    count = 0
    for i in range(n):
        for dcy in range(-1, 2):
            cy = cy_of[i] + dcy
            if cy < 0 or cy >= ncy:
                continue
            for k in range(offsets.shape[0]):
                cx = (cx_of[i] + offsets[k]) % ncx
                j = head[cy * ncx + cx]
                while j >= 0:
                    if j > i and (i < n_free or j < n_free):
                        dx = minimum_image(x[i] - x[j], box_length)
                        dy = y[i] - y[j]
                        reach = radius[i] + radius[j] + extra
                        if dx * dx + dy * dy < reach * reach:
                            if count == cap:
                                cap *= 2
                                pi2 = np.empty(cap, dtype=np.int64)
                                pj2 = np.empty(cap, dtype=np.int64)
                                pi2[:count] = pi[:count]
                                pj2[:count] = pj[:count]
                                pi = pi2
                                pj = pj2
                            pi[count] = i
                            pj[count] = j
                            count += 1
                    j = nxt[j]
    keys = pi[:count] * n + pj[:count]
    order = np.argsort(keys)
    return pi[:count][order], pj[:count][order]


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
