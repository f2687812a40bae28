"""The dominant mode of a small deviation, fitted from its samples: the numerics of
`orchestrator stability` (no FMU, no file; a plain function of arrays).

The deviation d(t) of two runs a small initial offset apart is, while it stays small, a sum of
the closed loop's modes, d(t) = sum_j c_j exp(s_j t). The fit takes the samples in a window,
decimated to one every `sample_period_s`, and finds the s_j by the matrix-pencil method (Hua and
Sarkar 1990, IEEE Trans. ASSP 38(5): the rank-M right singular subspace of the Hankel matrix of
the samples, shifted by one row, gives z_j = exp(s_j T) as the eigenvalues of the pencil), then
the amplitudes c_j by least squares. The dominant mode is the mode of largest real part among
those that carry at least `MODE_SHARE` of the signal at the window's end: the one that decides
whether the deviation grows.
"""
import math
from typing import NamedTuple

import numpy as np

MODE_SHARE = 0.01             # share of the window-end signal a mode must carry to count (the
#   rounding left in a noise-free fit is some 1e-10 of it: far below)
SINGULAR_VALUE_FLOOR = 1e-7   # relative: below it a singular value is rounding, not a mode
MAX_MODES = 12
MAX_RELATIVE_RESIDUAL = 1e-3  # rms(fit - d) / rms(d): above it d is no sum of exponentials
MIN_SAMPLES = 24


class ModeFit(NamedTuple):
    """The fitted dominant mode, or why there is none (`undecided` says why; then the numbers
    are None)."""

    growth_rate_1_s: float | None
    period_s: float | None       # None for a real (aperiodic) mode
    window_s: tuple | None       # (first, last) time of the samples fitted [s]
    modes: int                   # how many modes the fit used
    relative_residual: float | None
    undecided: str | None


def _undecided(reason: str, window=None, modes=0, residual=None) -> ModeFit:
    return ModeFit(None, None, window, modes, residual, reason)


def fit_window(t: np.ndarray, deviation: np.ndarray, fit_from_s: float,
               linear_limit: float, noise_floor: float) -> np.ndarray:
    """Indices of the samples to fit: from `fit_from_s` on, up to (not including) the first
    sample whose |deviation| exceeds `linear_limit` (beyond it the deviation is no longer
    small), and no later than the last sample above `noise_floor` (below it only rounding is
    left)."""
    start = int(np.searchsorted(t, fit_from_s))
    above = np.nonzero(np.abs(deviation[start:]) > linear_limit)[0]
    end = start + (int(above[0]) if above.size else len(t) - start)
    alive = np.nonzero(np.abs(deviation[start:end]) > noise_floor)[0]
    end = start + (int(alive[-1]) + 1 if alive.size else 0)
    return np.arange(start, end)


def matrix_pencil(samples: np.ndarray) -> np.ndarray:
    """z_j of samples x_n = sum_j c_j z_j^n (noise-free up to rounding)."""
    count = len(samples)
    rows = count // 3 * 2
    hankel = np.lib.stride_tricks.sliding_window_view(samples, count - rows + 1)[:rows]
    _u, singular, vh = np.linalg.svd(hankel, full_matrices=False)
    rank = int(np.sum(singular > SINGULAR_VALUE_FLOOR * singular[0]))
    basis = vh[:min(rank, MAX_MODES)].conj().T            # columns: the signal subspace
    return np.linalg.eigvals(np.linalg.pinv(basis[:-1]) @ basis[1:])


def fit_dominant_mode(t: np.ndarray, deviation: np.ndarray, *, fit_from_s: float,
                      linear_limit: float, noise_floor: float,
                      sample_period_s: float = 0.1) -> ModeFit:
    """The dominant mode of `deviation` sampled at times `t` [s] (uniform grid)."""
    stride = max(1, int(round(sample_period_s / float(t[1] - t[0]))))
    index = fit_window(t, deviation, fit_from_s, linear_limit, noise_floor)[::stride]
    if len(index) < MIN_SAMPLES:
        return _undecided(f"only {len(index)} samples between {fit_from_s:g} s and where the "
                          "deviation leaves the linear range or falls to rounding",
                          window=(float(t[index[0]]), float(t[index[-1]])) if len(index) else None)
    window = (float(t[index[0]]), float(t[index[-1]]))
    samples = deviation[index] / np.max(np.abs(deviation[index]))
    step = float(t[index[1]] - t[index[0]])
    z = matrix_pencil(samples)
    z = z[np.abs(z) > 0.0]
    powers = np.arange(len(samples))[:, None]
    vandermonde = z[None, :] ** powers
    amplitudes = np.linalg.lstsq(vandermonde, samples.astype(complex), rcond=None)[0]
    fitted = (vandermonde @ amplitudes).real
    residual = float(np.sqrt(np.mean((fitted - samples) ** 2) / np.mean(samples ** 2)))
    if residual > MAX_RELATIVE_RESIDUAL:
        return _undecided(f"the deviation is no sum of exponentials over {window[0]:g}-"
                          f"{window[1]:g} s (residual {residual:.1e}): not linear there",
                          window, len(z), residual)
    at_end = np.abs(amplitudes * z ** (len(samples) - 1))
    counted = at_end >= MODE_SHARE * np.max(at_end)
    rates = np.log(z.astype(complex)) / step
    lead = rates[counted][np.argmax(rates[counted].real)]
    period = float(2.0 * math.pi / abs(lead.imag)) if abs(lead.imag) * step > 1e-6 else None
    return ModeFit(float(lead.real), period, window, len(z), residual, None)
