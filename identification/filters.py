"""Linear-phase low-pass FIR filters, applied without phase shift (numpy only).

A symmetric FIR filter of length L = 2h + 1 delays every frequency by exactly h samples,
so applying it centred (output k from inputs k − h … k + h) gives a zero-phase filter:
the offline equivalent of the Butterworth `filtfilt` practitioners use. Run online, the
same filter gives the same output h samples later, which is its latency.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import IdentificationError

HAMMING_TRANSITION = 3.3
"""Transition width of a Hamming-windowed sinc, times the sample rate over the length."""


def lowpass_taps(cutoff: float, rate: float, transition: float) -> np.ndarray:
    """Hamming-windowed sinc low-pass taps, unit DC gain, odd length.

    Args:
        cutoff: −6 dB frequency [Hz], 0 < cutoff < rate / 2.
        rate: sample rate [Hz].
        transition: width of the transition band [Hz] (> 0): the length is
            ≈ 3.3 rate / transition; the stop band (−53 dB) starts at cutoff + transition/2.

    Returns:
        Taps, shape (2h + 1,).
    """
    for name, value in (("cutoff", cutoff), ("rate", rate), ("transition", transition)):
        if not (math.isfinite(value) and value > 0):
            raise IdentificationError(f"filter {name} must be > 0 Hz, got {value!r}")
    if not cutoff < 0.5 * rate:
        raise IdentificationError(f"filter cutoff {cutoff} Hz must be below the Nyquist frequency {0.5 * rate} Hz")
    half = max(1, math.ceil(0.5 * HAMMING_TRANSITION * rate / transition))
    n = np.arange(-half, half + 1)
    taps = 2.0 * cutoff / rate * np.sinc(2.0 * cutoff / rate * n) * np.hamming(2 * half + 1)
    return taps / taps.sum()


def zero_phase(signal: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """Filter each column of `signal`, shape (N, ...), with symmetric `taps`, centred.

    The ends are extended by odd reflection (2 x_0 − x_k), which keeps a ramp a ramp;
    the first and last h output samples still depend on that extension and should be
    trimmed by the caller.
    """
    signal = np.asarray(signal, dtype=float)
    half = (taps.shape[0] - 1) // 2
    if signal.shape[0] <= half:
        raise IdentificationError(f"signal of {signal.shape[0]} samples is shorter than the filter half-length {half}")
    head = 2.0 * signal[:1] - signal[half:0:-1]
    tail = 2.0 * signal[-1:] - signal[-2 : -half - 2 : -1]
    padded = np.concatenate([head, signal, tail], axis=0)
    flat = padded.reshape(padded.shape[0], -1)
    out = np.empty((signal.shape[0], flat.shape[1]))
    for column in range(flat.shape[1]):
        out[:, column] = np.convolve(flat[:, column], taps, mode="valid")
    return out.reshape(signal.shape)
