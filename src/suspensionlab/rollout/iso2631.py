"""The ISO 2631-1 frequency weightings Wk (vertical) and We (rotational), in one place.

Wk = H_h · H_l · H_t · H_s (ISO 2631-1:1997 Annex A, ISO 8041), with
f1 = 0.4 Hz, f2 = 100 Hz, Q1 = Q2 = 1/√2 (band limiting), f3 = f4 = 12.5 Hz,
Q4 = 0.63 (acceleration–velocity transition), f5 = 2.37 Hz, Q5 = 0.91,
f6 = 3.35 Hz, Q6 = 0.91 (upward step). Published magnitudes: |Wk| = 0.4825 at
1 Hz, 1.054 at 6.3 Hz, 0.405 at 31.5 Hz.

Lower layers (the envs' comfort reward) and the evaluation both use this module. Only the
causal digital filters (`wk_sos`, `we_sos`, `wk_filter`: the comfort reward) need
``scipy.signal``, which takes about a second to import; it is imported there, so that the
offline weighting of the evaluation (`wk_weight`) costs numpy only.
"""

from __future__ import annotations

import numpy as np

F1, F2, Q1, Q2 = 0.4, 100.0, 1 / np.sqrt(2), 1 / np.sqrt(2)
F3, F4, Q4 = 12.5, 12.5, 0.63
F5, Q5, F6, Q6 = 2.37, 0.91, 3.35, 0.91


def wk_analog(band_limit: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator polynomials of Wk(s), s in rad/s (highest power first).

    With ``band_limit=False`` the 100 Hz low-pass H_l is left out.
    """
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * f for f in (F1, F2, F3, F4, F5, F6))
    sections = [
        ([1.0, 0.0, 0.0], [1.0, w1 / Q1, w1**2]),             # H_h: high-pass at f1
        ([w4**2 / w3, w4**2], [1.0, w4 / Q4, w4**2]),  # H_t: (1 + s/ω3)/(1 + s/(Q4ω4) + s²/ω4²)
        ([1.0, w5 / Q5, w5**2], [1.0, w6 / Q6, w6**2]),        # H_s: upward step
    ]
    if band_limit:
        sections.append(([w2**2], [1.0, w2 / Q2, w2**2]))     # H_l: low-pass at f2
    return _cascade(sections)


F3_E, F4_E, Q4_E = 1.0, 1.0, 0.63
"""We (rotational vibration, ISO 2631-1 Table A.2, ISO 8041): the a–v transition at 1 Hz and
no upward step; the same band limits as Wk."""


def we_analog(band_limit: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator polynomials of We(s) (rotational), s in rad/s."""
    w1, w2, w3, w4 = (2 * np.pi * f for f in (F1, F2, F3_E, F4_E))
    sections = [
        ([1.0, 0.0, 0.0], [1.0, w1 / Q1, w1**2]),                 # H_h: high-pass at f1
        ([w4**2 / w3, w4**2], [1.0, w4 / Q4_E, w4**2]),           # H_t at 1 Hz
    ]
    if band_limit:
        sections.append(([w2**2], [1.0, w2 / Q2, w2**2]))         # H_l: low-pass at f2
    return _cascade(sections)


def we_response(f: np.ndarray) -> np.ndarray:
    """Complex We at frequencies f [Hz]."""
    b, a = we_analog()
    s = 2j * np.pi * np.asarray(f, dtype=np.float64)
    return np.polyval(b, s) / np.polyval(a, s)


def _cascade(sections) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, denominator) of the product of (num, den) sections."""
    b = np.array([1.0])
    a = np.array([1.0])
    for num, den in sections:
        b = np.polymul(b, num)
        a = np.polymul(a, den)
    return b, a


def wk_response(f: np.ndarray) -> np.ndarray:
    """Complex Wk at frequencies f [Hz]."""
    b, a = wk_analog()
    s = 2j * np.pi * np.asarray(f, dtype=np.float64)
    return np.polyval(b, s) / np.polyval(a, s)


def wk_sos(fs: float) -> np.ndarray:
    """A causal digital Wk (second-order sections) at sample rate fs [Hz].

    Bilinear transform of the analog filter; the 100 Hz band limit is dropped
    when it lies above the Nyquist frequency (it would only fold onto it).
    Near fs/2 the bilinear warping bends the response; for exact offline
    weighting use `wk_response` in the frequency domain.
    """
    from scipy import signal

    b, a = wk_analog(band_limit=F2 < fs / 2)
    z, p, k = signal.tf2zpk(b, a)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs)
    return signal.zpk2sos(zd, pd, kd)


def we_sos(fs: float) -> np.ndarray:
    """A causal digital We (rotational; second-order sections) at sample rate fs [Hz], as
    `wk_sos` is for Wk."""
    from scipy import signal

    b, a = we_analog(band_limit=F2 < fs / 2)
    z, p, k = signal.tf2zpk(b, a)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs)
    return signal.zpk2sos(zd, pd, kd)


ROLL_FACTOR = 0.63
"""ISO 2631-1 multiplying factor of roll (r_x) at the seat for comfort [m/rad]."""
PITCH_FACTOR = 0.4
"""ISO 2631-1 multiplying factor of pitch (r_y) at the seat for comfort [m/rad]."""


def wk_weight(a: np.ndarray, fs: float, axis: int = -1, response=None) -> np.ndarray:
    """Wk-weighted acceleration, offline, with the filter's exact analog magnitude and phase.

    The signal is taken as zero before its first sample (a car starting at
    rest) and weighted by linear convolution in the frequency domain:
    zero-padded FFT, multiplication by `wk_response` at the bin frequencies,
    inverse FFT, first N samples kept. The padding (at least N samples and
    at least 20 s) is long enough for Wk's impulse response, which decays
    with the 0.4 Hz high-pass (time constant ≈ 0.56 s), not to wrap around.

    The magnitude and phase are Wk's exactly up to fs/2 (a sine's weighted
    RMS is |Wk(f)|·A/√2 to < 1e-5 once the 0.4 Hz transient has passed).
    The price is the band-limited impulse response: Wk is not zero at fs/2,
    so the response rings slightly before an impulse (about 1 % of its
    energy at fs = 100 Hz), immaterial for body accelerations, whose content
    near fs/2 is small. Use `wk_filter` where strict causality matters.

    Parameters
    ----------
    a : ndarray, [m/s²]
        Unweighted acceleration, sampled along `axis`.
    fs : float, [Hz]
        Sample rate. Content of `a` is taken as band-limited to fs/2.
    axis : int
        Time axis.

    response : callable f [Hz] → complex, optional
        Another weighting's analog response (`we_response` for rotations); Wk if None.

    Returns
    -------
    ndarray, [m/s²]
        a_w, same shape as `a`.
    """
    if not (fs > 0 and np.isfinite(fs)):
        raise ValueError(f"fs = {fs!r}: must be a finite number > 0 [Hz]")
    response = wk_response if response is None else response
    a = np.moveaxis(np.asarray(a, dtype=np.float64), axis, -1)
    n = a.shape[-1]
    n_fft = fft_length(n, fs)
    spectrum = np.fft.rfft(a, n=n_fft, axis=-1)
    spectrum *= response(np.fft.rfftfreq(n_fft, d=1.0 / fs))
    out = np.fft.irfft(spectrum, n=n_fft, axis=-1)[..., :n]
    return np.moveaxis(out, -1, axis)


def wk_filter(a: np.ndarray, fs: float, axis: int = -1) -> np.ndarray:
    """Wk-weighted acceleration by the causal digital filter `wk_sos` (streaming use).

    Zero initial conditions. Accurate where the bilinear warping is small
    (f ≪ fs/2: within 1 % of |Wk| up to 31.5 Hz at fs >= 1 kHz); at the
    0.01 s control rate prefer `wk_weight`.
    """
    if not (fs > 0 and np.isfinite(fs)):
        raise ValueError(f"fs = {fs!r}: must be a finite number > 0 [Hz]")
    from scipy import signal

    return signal.sosfilt(wk_sos(fs), np.asarray(a, dtype=np.float64), axis=axis)


def fft_length(n: int, fs: float) -> int:
    """FFT length `wk_weight` pads a signal of n samples at fs [Hz] to: at least 2n and at
    least n + 20 s, so that the weighting's impulse response does not wrap around."""
    return _next_fast_len(n + max(n, int(np.ceil(20.0 * fs))))


def _next_fast_len(n: int) -> int:
    """The smallest 5-smooth number (2^a·3^b·5^c) >= n: the FFT length of `wk_weight`.

    What ``scipy.fft.next_fast_len(n, real=True)`` returns (a test pins it), without
    importing scipy.fft for it.
    """
    n = int(n)
    if n <= 1:
        return 1
    best = 1 << (n - 1).bit_length()           # the power of 2 at or above n
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            # the smallest p35·2^a >= n
            q = -(-n // p35)
            candidate = p35 * (1 << (q - 1).bit_length())
            best = min(best, candidate)
            p35 *= 3
        p5 *= 5
    return best
