"""Uncertainties of time-averaged scalars: integrated autocorrelation time and block bootstrap.

Conventions
-----------
* The integrated autocorrelation time of a series x_t (in frames) is Sokal's
  τ_int = 1/2 + Σ_{k=1}^{W} ρ_k, with the window W the smallest lag such that W ≥ c τ_int(W)
  (automatic windowing, c = 5). For a white series τ_int = 1/2; the variance of the mean of N
  samples is Var(x) · 2 τ_int / N. (emcee's ``integrated_time`` is τ = 1 + 2 Σ ρ_k = 2 τ_int
  here, with Var(mean) = Var(x) τ / N: the same estimate, a factor 2 in the name.)
* The block length (frames) is b = ceil(``block_factor`` · τ_max) with τ_max the largest τ_int
  over the input series (default factor 5), and at least 1. The non-overlapping block variance
  estimate of a series with exponential correlations of time τ is biased low by roughly τ/b,
  i.e. ≈ 20 % in variance (10 % in the error bar) at the default factor.
* Replicates are circular moving-block resamples: ceil(F/b) block starts drawn uniformly in
  [0, F) from a ``numpy.random.Generator`` with an explicit seed, each block covers b consecutive
  frames (wrapping at the end), truncated to F frames in total. A replicate is represented by
  the multiplicity w_f of every frame (Σ w_f = F), so any statistic that is a function of
  frame-averaged accumulators is re-evaluated with weights w_f / F.
* A window with fewer than ``min_frames`` frames, or fewer than ``min_blocks`` blocks of length b,
  raises ValueError.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["integrated_autocorr_time", "choose_block_length", "block_weights",
           "check_window", "bootstrap_error", "mean_and_error", "half_drift"]


def integrated_autocorr_time(x, c: float = 5.0) -> float:
    """Sokal's integrated autocorrelation time (frames) of a 1D series; NaNs are dropped.
    Returns 0.5 for a constant or too-short series."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n < 4:
        return 0.5
    scale = float(np.abs(x).max())
    x = x - x.mean()
    var = float(np.dot(x, x)) / n
    if var == 0.0 or math.sqrt(var) <= 1e-9 * scale:  # constant up to rounding
        return 0.5
    nfft = 1 << (2 * n - 1).bit_length()
    fx = np.fft.rfft(x, nfft)
    acf = np.fft.irfft(fx * np.conj(fx), nfft)[:n] / (n * var)
    tau = 0.5 + np.cumsum(acf[1:])  # tau(W) for W = 1..n-1
    W = np.arange(1, n)
    ok = W >= c * tau
    if not ok.any():
        return float(max(0.5, tau[-1]))
    return float(max(0.5, tau[np.argmax(ok)]))


def choose_block_length(series, block_factor: float = 5.0) -> tuple[int, float]:
    """Block length b = ceil(block_factor · max τ_int) over an iterable of 1D series (or a 2D
    array, one series per column). Returns (b, τ_max)."""
    if isinstance(series, np.ndarray) and series.ndim == 2:
        series = list(series.T)
    taus = [integrated_autocorr_time(s) for s in series]
    tau = max(taus) if taus else 0.5
    return max(1, int(math.ceil(block_factor * tau))), float(tau)


def check_window(n_frames: int, block_length: int, min_frames: int = 20, min_blocks: int = 3,
                 tau: float | None = None) -> None:
    """Raise ValueError when the steady window is too short for a time average with an error."""
    if n_frames < min_frames:
        raise ValueError(f"steady window too short: {n_frames} frames < min_frames={min_frames}")
    n_blocks = n_frames // block_length
    if n_blocks < min_blocks:
        extra = f", integrated autocorrelation time {tau:.3g} frames" if tau is not None else ""
        raise ValueError(f"steady window too short: {n_frames} frames hold only {n_blocks} "
                         f"block(s) of length {block_length}{extra}; need min_blocks={min_blocks}")


def block_weights(n_frames: int, block_length: int, n_boot: int, rng) -> np.ndarray:
    """(n_boot, n_frames) integer frame multiplicities of circular moving-block resamples."""
    F, b = int(n_frames), int(block_length)
    if isinstance(rng, (int, np.integer)) or rng is None:
        rng = np.random.default_rng(rng)
    nb = -(-F // b)
    starts = rng.integers(0, F, size=(n_boot, nb))
    idx = (starts[:, :, None] + np.arange(b)[None, None, :]).reshape(n_boot, nb * b)[:, :F] % F
    w = np.zeros((n_boot, F), np.int64)
    rows = np.repeat(np.arange(n_boot), F)
    np.add.at(w, (rows, idx.ravel()), 1)
    return w


def bootstrap_error(series, block_length: int | None = None, n_boot: int = 1000, seed: int = 0,
                    block_factor: float = 5.0, min_frames: int = 20, min_blocks: int = 3,
                    statistic=None) -> tuple[float, float, int, float]:
    """Time mean of a per-frame series with its block-bootstrap standard error.

    ``statistic`` (optional) maps a weight vector w (F,) with Σw = 1 to a scalar; the default
    is the weighted mean of ``series``. Returns (estimate, error, block_length, τ_int)."""
    x = np.asarray(series, float)
    tau = integrated_autocorr_time(x)
    if block_length is None:
        block_length = max(1, int(math.ceil(block_factor * tau)))
    check_window(x.size, block_length, min_frames, min_blocks, tau)
    w = block_weights(x.size, block_length, n_boot, np.random.default_rng(seed)) / x.size
    if statistic is None:
        est = float(np.mean(x))
        reps = w @ x
    else:
        est = float(statistic(np.full(x.size, 1.0 / x.size)))
        reps = np.array([statistic(wi) for wi in w])
    return est, float(np.nanstd(reps, ddof=1)), int(block_length), float(tau)


def mean_and_error(x) -> tuple[float, float, float]:
    """(mean, standard error of the mean, τ_int in frames) of a 1D series: the error is
    s_x √(2 τ_int / F) (s_x the standard deviation, F frames), the large-F limit of the block
    bootstrap. NaN error for fewer than 2 values."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    tau = integrated_autocorr_time(x)
    if x.size < 2:
        return (float(x.mean()) if x.size else float("nan")), float("nan"), tau
    return float(x.mean()), float(np.std(x, ddof=1)) * math.sqrt(2.0 * tau / x.size), tau


def half_drift(x) -> tuple[float, float]:
    """Drift of a series over its window: the means m₁, m₂ of its first and second half give
    (relative change (m₂ − m₁)/|mean|, z = (m₂ − m₁)/√(e₁² + e₂²)), with e the standard errors
    of :func:`mean_and_error`. A stationary series has |z| ≲ 2; a flow still speeding up has a
    large positive z; a constant series has z = 0. NaN for fewer than 8 values."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size < 8:
        return float("nan"), float("nan")
    h = x.size // 2
    m1, e1, _ = mean_and_error(x[:h])
    m2, e2, _ = mean_and_error(x[h:])
    mean = float(np.mean(x))
    rel = (m2 - m1) / abs(mean) if mean != 0 else float("nan")
    err = math.hypot(e1, e2)
    if err > 0:
        return float(rel), float((m2 - m1) / err)
    # a constant series (no scatter): no drift if the halves agree, else an infinite one
    return float(rel), 0.0 if m2 == m1 else math.copysign(math.inf, m2 - m1)
