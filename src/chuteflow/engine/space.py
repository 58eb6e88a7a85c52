"""Periodic space: a box periodic in x with period L (m), open in y.

Small pure numba kernels, shared by the partition and the solver, and their array form for the
analysis (one convention: the separation reduced to [−L/2, L/2)).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def minimum_image(dx: float, box_length: float) -> float:
    """The x separation (m) reduced to [−L/2, L/2) for a box of period L (m)."""
    return dx - box_length * math.floor(dx / box_length + 0.5)


@njit(cache=True, inline="always")
def wrap(x: float, box_length: float) -> float:
    """A position x (m) wrapped into [0, L)."""
    x = x - box_length * math.floor(x / box_length)
    if x >= box_length:  # guards the rounding of x = −tiny
        x -= box_length
    return x


def minimum_image_array(dx, box_length: float) -> np.ndarray:
    """:func:`minimum_image` of an array of x separations (m): each reduced to [−L/2, L/2)."""
    dx = np.asarray(dx, float)
    return dx - box_length * np.floor(dx / box_length + 0.5)
