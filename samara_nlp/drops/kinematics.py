"""Trajectory analysis of one drop, [samara-dyn] "Symbols and equations",
"Steady-state" and "Transition".

Smoothing
    A Kalman (Rauch-Tung-Striebel) smoother on the height, with a
    constant-acceleration state (z, v, a) driven by white jerk, the usual
    model for tracked positions ([samara-dyn] "Apply Kalman Filter to smooth
    out velocity data"). Its two noise levels (jerk spectral density q,
    measurement variance r) are not tuned by hand: they maximise the
    likelihood of the record (statsmodels' compiled Kalman filter and
    smoother, KalmanSmoother: exact likelihood, missing data; a Nelder-Mead
    search over the two log levels). Lost frames are missing observations, not
    interpolated. The smoother returns v and a with their standard
    deviations, so the slides' finite differences (which amplify noise by
    1/dt and 1/dt^2) are not needed.

Regions ([samara-dyn] "Summary": 1 free fall, 2 flip and spin, 3 steady)
    steady   from the first time after which the smoothed acceleration,
             averaged over one rotation period (the spin makes the tracked
             point wobble once per revolution; the rate is taken from the
             last two thirds of the record), stays within
             max(band, 3 sigma) for the rest of the record, with band the
             larger of steady_fraction g (default 0.02 g) and the
             fluctuation of that average over the last third of the record
             (|mean| + 4 std: coning wobble and tracking noise are not a
             transition); resolved to about half a period. It must hold at least
             max(8, n/10) frames, else ``steady_state_reached`` is false;
    free fall  from the start while the smoothed downward acceleration is at
             least ``free_fall_fraction`` g (none if the first frame is not);
    transition between the two. ``transition_time_s`` is the time from the
    first frame (release) to the start of the steady region ([samara-dyn]
    "Stages of flight": "from start of fall to the instant it begins
    steady-state rotation"); ``None`` when the record starts steady.

Steady values (over the steady region)
    descent speed  slope of a least-squares line through the heights; its
                   standard error inflated for lag-1 autocorrelation of the
                   residuals;
    acceleration   twice the quadratic coefficient of a least-squares
                   parabola (downward positive), with its standard error;
    thrust         T = m (g - a), specific thrust T/m ([samara-dyn] table).

Rates by Fourier transform, with sub-bin peak interpolation (Hann window,
zero-padding x16, parabola through the log power of the three top bins):

- orientation (``samara track`` output): the body axis from an ellipse is
  an undirected line, so e^{2 i alpha} turns twice per revolution: the
  rotation rate is half its peak frequency (harmonic 2); its sign is the
  spin direction (positive counter-clockwise seen from above).
- wing-tip tracks (horizontal offset of each tip from the seed), two or
  more: two signals that do not depend on how the tracks are labelled, the
  tips' extent (max - min over the tips: repeats every half revolution for
  any rigid seed turning about a vertical axis, harmonic lcm(2, N) for a
  symmetric N-bladed one) and their mean offset (one rigid vector turning
  once per revolution, harmonic 1). Both significant and agreeing: the
  extent's line gives the rate; disagreeing: the more significant. Each
  tip's own offset holds both lines, and on unfolded Rabault seeds the
  once-per-revolution one is often the stronger: halving it (the rule
  before issue 28) read a quarter of them at half their rate.
  ``rotation_line`` and ``rotation_evidence`` say which line was used and
  why; ``rotation_source`` whether the tracks are labelled by image
  position (their order the same in at least 90 % of the frames) or
  followed. One tip track: its own offset, harmonic N when it never
  changes side (labelled by position), else 1. N is ``blades``, by default
  the number of tip tracks in the file. A side view shows no sense of
  rotation: ``rotation_sense`` says so and the rate is positive.
- coning: the elevation beta of the directed body axis (unwrapped through
  the undirected fits) about its mean; ``coning_rate_hz`` is its dominant
  frequency when the window holds at least three cycles of it and it is
  not a harmonic of the rotation rate, else ``None`` with
  ``coning_reason`` (no orientation, no significant peak, too few cycles,
  a spin harmonic).

A peak is significant when its power is at least ``significance_threshold``
times the median power of the band searched: white noise alone passes with
probability at most ``FALSE_ALARM`` however long the record (at least
``SIGNIFICANCE`` times). From orientation the rate is refined by the slope
of the phasor's phase, with its least-squares standard error
(:func:`_phase_rate`); otherwise the frequency uncertainty is the
Cramer-Rao bound of a sinusoid in white noise at the fitted amplitude and
residual (a lower bound), or, with several signals (tips), the standard
error of their separate peaks if larger; the spectral resolution 1/T is
reported beside it.
"""
from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .io import DropDataError, Trajectory

log = logging.getLogger(__name__)

GRAVITY = 9.80665
SCHEMA_VERSION = 1
SIGNIFICANCE = 10.0
FALSE_ALARM = 1e-3        # the chance that white noise alone gives a line (significance_threshold)
BETWEEN_BINS = 4.0        # independent chances per Fourier frequency of a peak sought on the oversampled grid
MIN_SPECTRUM_FRAMES = 16
REST_FRACTION = 0.1         # a seed slower than this fraction of its record's 90th-percentile speed is at rest
REST_SEEN = 0.8             # ... in a stretch where at least this share of the frames found the seed
REST_MIN_FRAMES = 5         # ... for at least this many frames before the release or after the landing
ROUNDED_JITTER = 0.1        # time stamps within this fraction of a frame of a uniform grid are uniform samples
MIN_CYCLES = 2.0          # a rate needs at least two cycles in the window searched
PHASE_SCATTER_MAX = 0.7   # rad: above it a phase is not unwrapped for the rotation rate (_phase_rate)
ALIASED_HARMONICS = 12    # spin harmonics checked, folded back by the frame rate, before a line is coning
PRECESSION_CONDITION = 30.0   # the circle's fit: its columns' condition number at most this
NYQUIST_MARGIN = 0.9      # a precession circle at a rate within 10 % of half the frame rate is not resolved
MIN_CONING_CYCLES = 3.0   # a coning rate, three: the elevation also carries spin harmonics and drift


# ============================================================================ smoothing
@dataclass
class Smoothed:
    z: np.ndarray
    v: np.ndarray          # dz/dt (negative when falling)
    a: np.ndarray          # d2z/dt2
    z_sd: np.ndarray
    v_sd: np.ndarray
    a_sd: np.ndarray
    q: float               # jerk spectral density [m^2/s^5]
    r: float               # measurement variance [m^2]


def _ca_model(dt, q):
    F = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    Q = q * np.array([[dt ** 5 / 20, dt ** 4 / 8, dt ** 3 / 6],
                      [dt ** 4 / 8, dt ** 3 / 3, dt ** 2 / 2],
                      [dt ** 3 / 6, dt ** 2 / 2, dt]])
    return F, Q


def _defer_scipy_stats():
    """Make ``scipy.stats`` a module that loads on first use (the standard
    library's ``importlib.util.LazyLoader``). statsmodels' state-space tools
    import it at module level for a random-state helper the smoother never
    calls: 0.23 s of the 0.8 s a one-drop ``samara kinematics`` takes
    (measured, ``python -X importtime``). Anything that uses it later loads
    it then, unchanged. A no-op once it is loaded."""
    import importlib.util
    import sys

    if "scipy.stats" in sys.modules:
        return
    import scipy

    spec = importlib.util.find_spec("scipy.stats")
    if spec is None or spec.loader is None:
        return
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules["scipy.stats"] = module
    spec.loader.exec_module(module)
    # ``from scipy import stats`` then finds the attribute instead of importing (which, through
    # importlib's check of ``module.__spec__``, would load it at once)
    scipy.stats = module


def _ca_smoother(zz, dt, x0, P0):
    """The constant-acceleration state-space model as a statsmodels
    KalmanSmoother (its compiled filter and smoother; imported on first use,
    and not through MLEModel, whose module imports scipy.signal, ~0.5 s)."""
    _defer_scipy_stats()
    from statsmodels.tsa.statespace.kalman_smoother import KalmanSmoother

    ks = KalmanSmoother(k_endog=1, k_states=3, k_posdef=3)
    ks.bind(np.asarray(zz, float))
    ks.initialize_known(x0, P0)
    F, _ = _ca_model(dt, 1.0)
    ks["design"] = np.array([[1.0, 0.0, 0.0]])
    ks["transition"] = F
    ks["selection"] = np.eye(3)
    return ks


def _set_noise(ks, dt, log_q, log_r):
    _, Q = _ca_model(dt, math.exp(log_q))
    ks["state_cov"] = Q
    ks["obs_cov"] = np.array([[math.exp(log_r)]])


def kalman_smooth(t, z, *, q=None, r=None) -> Smoothed:
    """RTS smoother of heights ``z`` (NaN = missing) at uniform times ``t``;
    ``q`` and ``r`` by maximum likelihood (statsmodels' exact Kalman likelihood)
    unless both are given."""
    t = np.asarray(t, float)
    z = np.asarray(z, float)
    dt = float(np.median(np.diff(t)))
    ok = np.flatnonzero(np.isfinite(z))
    if ok.size < 4:
        raise ValueError("fewer than four valid heights to smooth")
    # work in units of the record (metres of 1e-3 make the likelihood badly scaled)
    zs = max(float(np.ptp(z[ok])), 1e-9)
    zz = (z - z[ok[0]]) / zs
    d3 = np.diff(zz[ok], 3)
    r0 = max(float(np.var(d3)) / 20.0, 1e-12)
    q0 = max(r0 / dt ** 5 * 1e-2, 1e-6 / (t[-1] - t[0]) ** 5)
    k3 = ok[min(3, ok.size - 1)]
    v0 = (zz[k3] - zz[ok[0]]) / (t[k3] - t[ok[0]])
    x0 = np.array([zz[ok[0]], v0, 0.0])
    P0 = np.diag([r0 * 10 + 1e-12, (10 * abs(v0) + 1.0 / (t[-1] - t[0])) ** 2,
                  (100.0 / zs) ** 2])
    ks = _ca_smoother(zz, dt, x0, P0)
    if q is None or r is None:
        from scipy.optimize import minimize

        def nll(p):
            _set_noise(ks, dt, p[0], p[1])
            v = -float(ks.loglike())
            return v if math.isfinite(v) else 1e300

        # the exact likelihood of the record (missing heights skipped by the filter);
        # a derivative-free search over the two log noise levels
        fit = minimize(nll, np.log([q0, r0]), method="Nelder-Mead",
                       options={"xatol": 1e-4, "fatol": 1e-9, "maxiter": 400})
        params = fit.x
    else:
        params = np.log([q / zs ** 2, r / zs ** 2])
    _set_noise(ks, dt, params[0], params[1])
    res = ks.smooth()
    mean = res.smoothed_state.T * zs
    cov = res.smoothed_state_cov.transpose(2, 0, 1) * zs ** 2
    sd = np.sqrt(np.maximum(np.einsum("nii->ni", cov), 0.0))
    mean[:, 0] += z[ok[0]]
    return Smoothed(mean[:, 0], mean[:, 1], mean[:, 2], sd[:, 0], sd[:, 1], sd[:, 2],
                    float(math.exp(params[0]) * zs ** 2), float(math.exp(params[1]) * zs ** 2))


# ============================================================================ spectra
@dataclass
class Peak:
    frequency_hz: float            # of the signal (not yet divided by a harmonic)
    sd_hz: float | None
    resolution_hz: float
    significance: float            # peak power / median power of the band
    amplitude: float               # of the first signal at the peak


def _detrend(t, x):
    """x less its least-squares line in t."""
    A = np.column_stack([np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    return x - A @ coef


def _interp_peak(freqs, power, k):
    if 0 < k < power.size - 1 and np.all(power[k - 1:k + 2] > 0):
        a, b, c = np.log(power[k - 1:k + 2])
        den = a - 2 * b + c
        d = 0.5 * (a - c) / den if den < 0 else 0.0
        return freqs[k] + d * (freqs[1] - freqs[0])
    return freqs[k]


def _crlb(t, x, f):
    """Cramer-Rao bound (Hz) of the frequency of a sinusoid fitted to ``x`` at ``f``."""
    w = 2 * np.pi * f
    A = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t - t.mean()])
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    res = x - A @ coef
    amp2 = coef[0] ** 2 + coef[1] ** 2
    n = t.size
    if amp2 <= 0 or n < 5:
        return None, 0.0
    sig2 = float(np.sum(res ** 2) / max(n - 4, 1))
    dt = float(np.median(np.diff(t)))
    var_w = 12 * sig2 / (amp2 * n * (n * n - 1))          # (rad/sample)^2, real sinusoid
    return math.sqrt(var_w) / (2 * np.pi * dt), math.sqrt(amp2)


def significance_threshold(independent: float) -> float:
    """The peak-to-median power ratio a line must reach among ``independent`` Fourier frequencies
    for white noise to reach it with probability at most FALSE_ALARM: a periodogram ordinate of noise
    is exponential (its median ln 2 of its mean), so the largest of M exceeds z means with probability
    about M e^-z (Scargle 1982). Summed periodograms of correlated signals have the same tail; of
    independent ones a lighter one: this threshold holds for both. At least SIGNIFICANCE. (10 x the
    median alone let pure noise through in 7 of 10 records of 1000 frames.)"""
    # the peak is sought between the Fourier frequencies too (16 x oversampled): about four times the chances,
    # measured: white noise of 77 / 300 / 1000 frames then passes in 0.8 / 0.1 / 0.3 % of 1000 records
    m = max(float(independent), 1.0) * BETWEEN_BINS
    return max(SIGNIFICANCE, math.log(m / FALSE_ALARM) / math.log(2.0))


def spectral_peak(t, signals, *, fmin=None, fmax=None, complex_signal=False, oversample=16) -> Peak | None:
    """The dominant frequency of one or more signals sampled at times ``t``
    (summed normalised periodograms). Uniform sampling uses the FFT; samples
    with gaps (NaN) use the Lomb-Scargle periodogram on the same fine grid.
    A complex signal gives a signed frequency. ``None`` without a
    significant peak."""
    t = np.asarray(t, float)
    signals = [np.asarray(s) for s in signals]
    n = t.size
    dt = float(np.median(np.diff(t)))
    duration = n * dt
    fmin = MIN_CYCLES / duration if fmin is None else max(fmin, MIN_CYCLES / duration)
    fmax = 0.5 / dt if fmax is None else min(fmax, 0.5 / dt)
    if fmin >= fmax:
        return None
    nfft = 1 << int(math.ceil(math.log2(n * oversample)))
    total = None
    gaps = any(np.any(~np.isfinite(s)) for s in signals)
    if gaps:
        freqs = np.arange(fmin * 0.5, fmax, 1.0 / (nfft * dt))
    for s in signals:
        if gaps:
            ok = np.isfinite(s)
            if ok.sum() < MIN_SPECTRUM_FRAMES:
                continue
            tt, ss = t[ok], s[ok]
            if complex_signal:
                raise ValueError("complex signals with gaps are not supported")
            from scipy.signal import lombscargle       # only with gaps: scipy.signal costs ~0.5 s to import

            ss = _detrend(tt, ss)
            p = lombscargle(tt, ss - ss.mean(), 2 * np.pi * freqs)
            fr = freqs
        else:
            ss = s - s.mean() if complex_signal else _detrend(t, s.astype(float))
            win = np.hanning(n)
            spec = np.fft.fft(ss * win, nfft)
            fr = np.fft.fftfreq(nfft, dt)
            p = np.abs(spec) ** 2
            if not complex_signal:
                keep = fr >= 0
                fr, p = fr[keep], p[keep]
            order = np.argsort(fr)
            fr, p = fr[order], p[order]
        tot = p.sum()
        if tot <= 0:
            continue
        p = p / tot
        total = p if total is None else total + p
        freqs = fr
    if total is None:
        return None
    band = (np.abs(freqs) >= fmin) & (np.abs(freqs) <= fmax)
    if not np.any(band):
        return None
    idx = np.flatnonzero(band)
    k = int(idx[np.argmax(total[idx])])
    med = float(np.median(total[idx]))
    sig = float(total[k] / med) if med > 0 else float("inf")
    f = _interp_peak(freqs, total, k)
    if sig < significance_threshold((fmax - fmin) * duration * (2 if complex_signal else 1)):
        return None
    # uncertainty: the Cramer-Rao bound of the first signal; with several
    # signals, at least the standard error of their separate peaks
    s0 = signals[0]
    ok = np.isfinite(s0)
    sd, amp = _crlb(t[ok], np.real(s0[ok]).astype(float), abs(f))
    if len(signals) > 1:
        each = [spectral_peak(t, [s], fmin=fmin, fmax=fmax, complex_signal=complex_signal, oversample=oversample)
                for s in signals]
        fs_ = [abs(p.frequency_hz) for p in each if p is not None]
        if len(fs_) > 1:
            se = float(np.std(fs_, ddof=1) / math.sqrt(len(fs_)))
            sd = se if sd is None else max(sd, se)
    return Peak(float(f), sd, 1.0 / duration, sig, amp)


# ============================================================================ analysis
@dataclass
class Kinematics:
    """Results of one drop; ``series`` is the per-frame table."""

    values: dict
    series: pd.DataFrame = field(repr=False)

    def __getitem__(self, k):
        return self.values[k]


def _line_fit(t, z, deg=1):
    """Least-squares polynomial with standard errors inflated for lag-1 autocorrelation."""
    tc = t - t.mean()
    A = np.vander(tc, deg + 1)
    coef, *_ = np.linalg.lstsq(A, z, rcond=None)
    res = z - A @ coef
    n = t.size
    dof = max(n - deg - 1, 1)
    s2 = float(res @ res / dof)
    cov = s2 * np.linalg.inv(A.T @ A)
    rho = 0.0
    if n > 3 and np.var(res) > 0:
        rho = float(np.corrcoef(res[:-1], res[1:])[0, 1])
        rho = min(max(rho, 0.0), 0.95)
    inflate = math.sqrt((1 + rho) / (1 - rho))
    return coef, np.sqrt(np.diag(cov)) * inflate


def _steady_region(a_down, a_sd, ok, tol):
    """Start index of the steady region: the first valid frame after which
    the smoothed acceleration stays within max(tol, 3 sigma_a)."""
    idx = np.flatnonzero(ok)
    outside = np.flatnonzero(ok & (np.abs(a_down) > np.maximum(tol, 3 * a_sd)))
    # the smoother's end effect at the last frames found (a record whose tail is lost: the window became the
    # lost tail and the descent 2 x the truth, an audit) is not the transient
    end = idx[max(0, idx.size - max(5, idx.size // 20))]
    outside = outside[outside < end]
    if outside.size == 0:
        return int(idx[0])
    later = idx[idx > outside[-1]]
    return int(later[0]) if later.size else int(idx[-1])


def _motion_span(t, v_down, ok, gravity):
    """The frames ``lo:hi`` from the release to the landing: a record that starts with the seed held still,
    or goes on with it lying on the floor, at rest (the smoothed speed below REST_FRACTION of the record's
    90th-percentile speed) for at least REST_MIN_FRAMES frames and, before the release, for longer than a
    released seed takes to pass that speed. The landing is cut where the speed last was 0.8 of it, less a
    frame (the impact's deceleration is not descent)."""
    n = t.size
    vt = float(np.nanpercentile(v_down[ok], 90)) if ok.any() else float("nan")
    if not (np.isfinite(vt) and vt > 0):
        return 0, n
    rest = ok & (np.abs(v_down) < REST_FRACTION * vt)
    moving = ok & ~rest
    if not moving.any():
        return 0, n
    first, last = int(np.flatnonzero(moving)[0]), int(np.flatnonzero(moving)[-1])
    lo, hi = 0, n
    # at rest means seen at rest: a stretch mostly lost (tracking gaps) is not a landing or a held seed
    if rest[last + 1:].sum() >= REST_MIN_FRAMES and ok[last + 1:].mean() >= REST_SEEN:
        fast = np.flatnonzero(ok[:last + 1] & (v_down[:last + 1] >= 0.8 * vt))
        hi = max(int(fast[-1]) if fast.size else last, 1)           # the last fast frame, less one: hi excludes it
    held = rest[:first].sum()
    if held >= REST_MIN_FRAMES and ok[:first].mean() >= REST_SEEN and t[first] - t[0] > 3 * REST_FRACTION * vt / gravity:
        lo = max(first - 1, 0)                                      # the last frame at rest: the release
    return (lo, hi) if hi - lo >= MIN_SPECTRUM_FRAMES else (0, n)


def _frames(traj: Trajectory, lo: int, hi: int) -> Trajectory:
    """``traj`` from frame ``lo`` to ``hi`` (exclusive)."""
    cut = slice(lo, hi)

    def part(d):
        return {a: (v[cut], u) for a, (v, u) in d.items()}

    return dataclasses.replace(
        traj, t=traj.t[cut], height=None if traj.height is None else traj.height[cut],
        horizontal=part(traj.horizontal), tips=[part(tp) for tp in traj.tips],
        alpha=None if traj.alpha is None else traj.alpha[cut], beta=None if traj.beta is None else traj.beta[cut],
        lost=None if traj.lost is None else traj.lost[cut])


def analyse(traj: Trajectory, mass: float | None, *, blades: int | None = None, gravity: float = GRAVITY,
            steady_fraction: float = 0.02, free_fall_fraction: float = 0.5, min_steady_frames: int | None = None,
            _at_rest=None) -> Kinematics:
    """Kinematics, thrust and rates of one drop (SI in, SI out). Frames before the release and after the
    landing (the seed at rest) are left out, and said (``rest_before_release_s``, ``rest_after_landing_s``)."""
    where = traj.path
    t = traj.t
    n = traj.n
    if n < MIN_SPECTRUM_FRAMES:
        raise DropDataError(where, None, f"at least {MIN_SPECTRUM_FRAMES} frames for smoothing and spectra; "
                            f"it has {n}")
    steps = np.diff(t)
    if np.ptp(steps) > 0.01 * np.median(steps):
        # time stamps rounded (to 1 ms at 30 frames/s: steps of 33 and 34 ms) are uniform samples: within
        # ROUNDED_JITTER of a step off one uniform grid; a missing frame is a whole step off it
        k = np.arange(n, dtype=float)
        dt, t0 = np.polyfit(k, t, 1)
        off = float(np.max(np.abs(t - (t0 + dt * k))))
        column = traj.time_column
        if dt > 0 and off <= ROUNDED_JITTER * dt:
            log.warning("%s: %s: times off a uniform grid by up to %.3g s (%.0f %% of a frame: rounded time "
                        "stamps?); read as one frame every %.6g s", where, column, off, 100 * off / dt, dt)
            t = t0 + dt * k
            traj = dataclasses.replace(traj, t=t)
            steps = np.diff(t)
        else:
            i = int(np.argmax(np.abs(steps - np.median(steps))))
            raise DropDataError(where, column, f"uniform sampling (within 1 %); the step after row {i + 1} is "
                                f"{steps[i]:.6g} s against a median of {np.median(steps):.6g} s (a frame "
                                "missing from the table: keep its row, flagged 1 in a 'lost' column)")
    if blades is not None and blades < 1:
        raise ValueError("blades must be a whole number >= 1")
    ok = traj.valid
    if ok.sum() < MIN_SPECTRUM_FRAMES:
        raise DropDataError(where, None, f"at least {MIN_SPECTRUM_FRAMES} frames where the seed is tracked; "
                            f"it has {int(ok.sum())}")
    z = np.where(ok, traj.height, np.nan)
    sm = kalman_smooth(t, z)
    v_down, v_sd = -sm.v, sm.v_sd
    if _at_rest is None:
        lo, hi = _motion_span(t, v_down, ok, gravity)
        if (lo, hi) != (0, n):
            # at rest on the floor, the record's end was taken for the steady descent (0.0001 m/s for 1.0),
            # and a seed held before its release counted in the transition time (1.3 s for none)
            before = float(t[lo] - t[0]) if lo else None
            after = float(t[-1] - t[hi - 1]) if hi < n else None
            log.warning("%s: the seed is at rest %s: those frames are left out", where, " and ".join(
                w for w in (f"for {before:.4g} s before its release" if before else "",
                            f"for {after:.4g} s after landing" if after else "") if w))
            return analyse(_frames(traj, lo, hi), mass, blades=blades, gravity=gravity,
                           steady_fraction=steady_fraction, free_fall_fraction=free_fall_fraction,
                           min_steady_frames=min_steady_frames, _at_rest=(before, after, n))
        _at_rest = (None, None, n)
    a_down, a_sd = -sm.a, sm.a_sd
    min_frames = min_steady_frames or max(8, n // 10)
    # the spin makes the tracked point wobble once per revolution: judge the
    # acceleration averaged over one rotation period
    first = _rotation(traj, np.arange(n) >= n // 3, blades, where)["rotation_rate_hz"]
    n_w = int(round(traj.fps / abs(first))) if first else 1
    n_w = max(1, min(n_w, n // 4))
    a_avg, a_avg_sd = a_down.copy(), a_sd.copy()
    if n_w > 1:                 # full windows only; the half-windows at the ends take their neighbour's verdict
        kern = np.ones(n_w) / n_w
        full = np.convolve(a_down, kern, mode="valid")
        full_sd = np.sqrt(np.convolve(a_sd ** 2, kern, mode="valid") / n_w)
        lo = n_w // 2
        a_avg[:] = np.nan
        a_avg[lo:lo + full.size] = full
        a_avg_sd[lo:lo + full.size] = full_sd
        a_avg[:lo], a_avg[lo + full.size:] = full[0], full[-1]
        a_avg_sd[:lo], a_avg_sd[lo + full.size:] = full_sd[0], full_sd[-1]
    # and above the fluctuation it shows in the last third (coning wobble,
    # tracking noise): a band of four standard deviations
    # the last third of the frames found (of the record's frames: a lost tail left none, and the band fell to
    # 2 % g, under the wobble: the descent came out 2 x the truth)
    found = np.flatnonzero(ok)
    tail = np.zeros(n, bool)
    tail[found[(2 * found.size) // 3:]] = True
    band = steady_fraction * gravity
    if tail.sum() >= 3:
        band = max(band, abs(float(np.mean(a_avg[tail]))) + 4 * float(np.std(a_avg[tail])))
    start = _steady_region(a_avg, a_avg_sd, ok, band)
    idx = np.flatnonzero(ok)
    steady_reached = (np.sum(ok[start:]) >= min_frames)
    steady = np.zeros(n, bool)
    steady[start:] = True
    steady &= ok
    # free fall from the first frame while a >= fraction g
    free_end = None
    if a_down[idx[0]] >= free_fall_fraction * gravity:
        below = np.flatnonzero(ok & (a_down < free_fall_fraction * gravity) & (np.arange(n) >= idx[0]))
        free_end = int(below[0]) if below.size else n - 1
        free_end = min(free_end, start)
    region = np.full(n, 3)
    region[:start] = 2
    if free_end is not None:
        region[:free_end] = 1
    t0 = t[idx[0]]
    starts_steady = start == idx[0]
    transition_time = None if (starts_steady or not steady_reached) else float(t[start] - t0)
    # steady values ------------------------------------------------------
    if steady.sum() < 5:                     # no steady region: fit the last frames, flagged
        steady = ok & (np.arange(n) >= idx[max(0, idx.size - min_frames)])
    ts, zs = t[steady], traj.height[steady]
    coef1, se1 = _line_fit(ts, zs, 1)
    u, u_se = -coef1[0], se1[0]
    if steady.sum() >= 5:
        coef2, se2 = _line_fit(ts, zs, 2)
        a_ss, a_ss_se = -2 * coef2[0], 2 * se2[0]
    else:
        a_ss, a_ss_se = float("nan"), float("nan")
    if steady_reached and np.isfinite(a_ss) and np.isfinite(a_ss_se) and abs(a_ss) > UNSTEADY_SD * a_ss_se:
        # a gradual transition the band missed biased the descent speed (-2.6 sd, an audit): said
        log.warning("%s: the descent is not steady where it is taken as steady: acceleration %.3g +- %.2g m/s^2 "
                    "there (the descent speed is its mean over that stretch)", where, a_ss, a_ss_se)
    vals = {
        "schema_version": SCHEMA_VERSION,
        "file": where,
        "frames": int(_at_rest[2]),
        "frames_used": int(ok.sum()),
        "frames_lost": int(n - ok.sum()),
        "rest_before_release_s": _at_rest[0],
        "rest_after_landing_s": _at_rest[1],
        "steady_frames": int(steady.sum()),
        "fps": traj.fps,
        "duration_s": float(t[-1] - t[0]),
        "steady_state_reached": bool(steady_reached),
        "descent_speed_m_s": float(u),
        "descent_speed_sd_m_s": float(u_se),
        "terminal_speed_smoothed_m_s": float(np.mean(v_down[steady])),
        "acceleration_m_s2": float(a_ss),
        "acceleration_sd_m_s2": float(a_ss_se),
        "transition_time_s": transition_time,
        "free_fall_end_s": None if free_end is None else float(t[free_end] - t0),
        "steady_start_s": float(t[start] - t0),
        "max_descent_speed_m_s": float(np.nanmax(v_down[ok])),
        "smoother_q_m2_s5": sm.q,
        "smoother_noise_m": math.sqrt(sm.r),
        "mass_kg": mass,
    }
    if mass is not None:
        vals["thrust_n"] = float(mass * (gravity - a_ss))
        vals["thrust_sd_n"] = float(mass * a_ss_se)
        vals["specific_thrust_n_per_kg"] = float(gravity - a_ss)
        vals["specific_thrust_sd_n_per_kg"] = float(a_ss_se)
    else:
        vals.update(thrust_n=None, thrust_sd_n=None, specific_thrust_n_per_kg=None, specific_thrust_sd_n_per_kg=None)
    # rates over the steady region (the whole record when it starts steady) ----
    window = np.zeros(n, bool)
    window[start:] = True
    if window.sum() < MIN_SPECTRUM_FRAMES:
        window[:] = True
    vals.update(_rotation(traj, window, blades, where))
    rate = vals.get("rotation_rate_hz")
    if rate is not None and vals.get("rotation_source") == "orientation" and abs(rate) > 0.8 * traj.fps / 4:
        # an undirected axis repeats twice a turn: a spin faster than fps / 4 folds back to here (80 Hz at 300
        # frames/s read -70 Hz); the record cannot tell, so it is said
        note = (f"{abs(rate):.4g} Hz is near the fastest spin {traj.fps:.4g} frames/s resolve from an undirected "
                f"axis ({traj.fps / 4:.4g} Hz): a faster spin would read as {traj.fps / 2 - abs(rate):.4g} Hz the "
                "other way")
        log.warning("%s: rotation rate %s", where, note)
        vals["rotation_evidence"] = "; ".join(v for v in (vals.get("rotation_evidence"), note) if v)
    vals["rotation_sense"] = _sense(vals)
    ev = vals.get("rotation_evidence") or ""
    vals.update(_coning(traj, window, vals.get("rotation_rate_hz"), vals.get("rotation_rate_sd_hz"),
                        ev.split(": ", 1)[1] if ev.startswith("no rotation rate from orientation: ") else None))
    vals.update(_precession(traj, window, vals.get("rotation_rate_hz"), vals.get("rotation_rate_sd_hz")))
    series = pd.DataFrame({
        "t_s": t, "height_m": traj.height, "height_smoothed_m": sm.z, "descent_speed_m_s": v_down,
        "descent_speed_sd_m_s": v_sd, "acceleration_m_s2": a_down, "acceleration_sd_m_s2": a_sd,
        "region": region, "lost": ~ok})
    if mass is not None:
        series["thrust_n"] = mass * (gravity - a_down)
    return Kinematics(vals, series)


SAMPLING_SIDELOBE = 0.5   # frames found in a pattern whose spectral window reaches this share at some frequency


def sampling_alias(found) -> tuple[float, float] | None:
    """The largest sidelobe of the spectral window of the frames found (a boolean per uniform frame) and its
    frequency in cycles per frame, when it is at least SAMPLING_SIDELOBE: every line of a signal sampled so
    appears again shifted by that frequency, as tall (times the sidelobe). Frames lost at one phase of the
    seed's turn (a strut it passes behind) gave 10.06 +- 0.03 Hz for a 4 Hz spin (an independent audit);
    frames lost at random have sidelobes of about 1 / sqrt(frames found)."""
    found = np.asarray(found, bool)
    n, k = found.size, int(found.sum())
    if k == n or k < 2:
        return None
    m = 1 << int(np.ceil(np.log2(4 * n)))            # oversampled 4 x
    w = np.abs(np.fft.rfft(found.astype(float), m)) / k
    freqs = np.arange(w.size) / m
    far = freqs >= MIN_CYCLES / n                    # beyond the main lobe (the record's length)
    if not far.any():
        return None
    j = int(np.argmax(np.where(far, w, 0.0)))
    return (float(w[j]), float(freqs[j])) if w[j] >= SAMPLING_SIDELOBE else None


UNSTEADY_SD = 3.5         # an acceleration this many of its sds in the steady stretch: the descent is said unsteady
UNWRAP_GAP = 5            # frames: a longer gap in the azimuth is not unwrapped across (its turns are not known)
ALIAS_POWER = 0.5          # an alias at least this share of the line's power, at a lower frequency: ambiguous


def _aliasing_note(found, fps, t, s, f):
    """Why the line at ``f`` (Hz) of the phasor ``s`` sampled at the frames ``found`` (times ``t``) is not
    known: the frames found repeat at f_p (their spectral window's sidelobe), so every line has aliases at
    f +- k f_p; where one of them is lower in frequency and about as strong, which is the seed's is not known
    (frames lost at one phase of the turn, behind a strut: 10.06 Hz for a 4 Hz spin). Aliases above the line
    are the sampling's own Nyquist ambiguity, read as the lower line (every other frame lost: 150 frames/s)."""
    hit = sampling_alias(found)
    if hit is None:
        return None
    side, fp = hit
    fp *= fps
    text = (f"the frames found repeat at {fp:.4g} Hz (spectral window {side:.2f} there; frames lost at one phase "
            f"of the seed's turn?)")
    res = 1.0 / max(float(t[-1] - t[0]), 1e-300)

    def power(q):
        return abs(np.mean(s * np.exp(-2j * np.pi * q * t))) ** 2

    p0 = power(f)
    for k in (1, 2):
        for sign in (1.0, -1.0):
            fa = (f + sign * k * fp + fps / 2) % fps - fps / 2
            if abs(fa) < abs(f) - res and power(fa) >= ALIAS_POWER * p0:
                return (f"{text}: the line at {abs(f):.4g} Hz has an alias as strong at {abs(fa):.4g} Hz, and "
                        "which is the seed's is not known")
    return None


def _rotation(traj, window, blades, where):
    t = traj.t[window]
    out = {"rotation_rate_hz": None, "rotation_rate_sd_hz": None, "rotation_source": None,
           "rotation_harmonic": None, "rotation_line": None, "rotation_evidence": None,
           "spectral_resolution_hz": None, "blades": blades}
    if traj.alpha is not None:
        a = traj.alpha[window]
        ok = np.isfinite(a)
        if ok.sum() >= MIN_SPECTRUM_FRAMES and ok.all():
            pk = spectral_peak(t, [np.exp(2j * a)], complex_signal=True)
            if pk is not None:
                f2, sd2, _ = _phase_rate(t, np.exp(2j * a), pk)
                out.update(rotation_rate_hz=f2 / 2, rotation_rate_sd_hz=_half(sd2, 2),
                           rotation_source="orientation", rotation_harmonic=2,
                           rotation_line="axis direction e^{2 i alpha} (harmonic 2: the fitted axis is undirected)",
                           spectral_resolution_hz=pk.resolution_hz / 2)
                return out
        elif ok.sum() >= MIN_SPECTRUM_FRAMES:
            # gaps: the undirected axis as cos 2 alpha (real), Lomb-Scargle
            pk = spectral_peak(t, [np.cos(2 * a), np.sin(2 * a)])
            if pk is not None:
                # a real peak has no sign: the phasor's slope is taken about +f and -f, the steadier one kept
                about = [dataclasses.replace(pk, frequency_hz=sg * pk.frequency_hz) for sg in (1.0, -1.0)]
                f2, sd2, _ = min((_phase_rate(t[ok], np.exp(2j * a[ok]), q) for q in about), key=lambda r: r[2])
                note = _aliasing_note(ok, traj.fps, t[ok], np.exp(2j * a[ok]), f2)
                if note is not None:
                    out["rotation_evidence"] = f"no rotation rate from orientation: {note}"
                    return out
                out.update(rotation_rate_hz=f2 / 2, rotation_rate_sd_hz=_half(sd2, 2),
                           rotation_source="orientation", rotation_harmonic=2,
                           rotation_line="axis direction e^{2 i alpha} (harmonic 2: the fitted axis is undirected)",
                           spectral_resolution_hz=pk.resolution_hz / 2)
                return out
    if traj.tips:
        by_axis = {}
        for tip in traj.tips:
            for axis, (vals, unit) in tip.items():
                if axis not in traj.horizontal:
                    continue
                seed_vals, seed_unit = traj.horizontal[axis]
                if seed_unit != unit:
                    continue
                off = (vals - seed_vals)[window]
                if np.sum(np.isfinite(off)) < MIN_SPECTRUM_FRAMES:
                    continue
                by_axis.setdefault(axis, []).append(off)
        if by_axis:
            offsets = [np.array(v) for v in by_axis.values()]
            N = blades if blades is not None else len(traj.tips)
            by_position = all(_labelled_by_position(o) for o in offsets)
            source = "tips labelled by position" if by_position else "tips followed"
            if all(o.shape[0] >= 2 for o in offsets):
                out.update(_rotation_from_tip_lines(t, offsets, N), rotation_source=source, blades=N)
            else:                # one tip: its own offset, harmonic N when it never changes side
                harmonic = N if by_position else 1
                pk = spectral_peak(t, [o[0] for o in offsets])
                if pk is not None:
                    out.update(rotation_rate_hz=pk.frequency_hz / harmonic,
                               rotation_rate_sd_hz=_half(pk.sd_hz, harmonic), rotation_source=source,
                               rotation_harmonic=harmonic, spectral_resolution_hz=pk.resolution_hz / harmonic,
                               blades=N, rotation_line=f"offset of the one tip (harmonic {harmonic})")
    return out


def _rotation_from_tip_lines(t, offsets, N):
    """Rotation from two label-free signals of two or more tip tracks (per
    horizontal axis, tips x frames, offsets from the seed):

    - the tips' extent (max - min over the tips) repeats every half
      revolution for any rigid seed turning about a vertical axis (a half
      turn mirrors every offset), every 1/lcm(2, N) revolution for a
      symmetric N-bladed one: its line is harmonic lcm(2, N);
    - the tips' mean offset is one rigid vector turning once per
      revolution: harmonic 1 (the seed's asymmetry, pod off the axis).

    Neither depends on how the tracks are labelled. Each tip's own offset
    holds both lines, and on unfolded (psi = 0) Rabault seeds the
    once-per-revolution one is the stronger in 118 of 280 drops (measured):
    halving the strongest line of the tips then reads the seed at half its
    rate. When both lines are significant and agree within a spectral bin
    the extent's gives the rate (twice the cycles); when they disagree, the
    more significant one, and the output says so."""
    h_ext = math.lcm(2, int(N))
    ext = [np.max(o, axis=0) - np.min(o, axis=0) for o in offsets]       # NaN where a tip is lost
    mean = [np.mean(o, axis=0) for o in offsets]
    pe = spectral_peak(t, ext)
    pm = spectral_peak(t, mean)
    out = {}

    def use(pk, h, line):
        out.update(rotation_rate_hz=pk.frequency_hz / h, rotation_rate_sd_hz=_half(pk.sd_hz, h),
                   rotation_harmonic=h, spectral_resolution_hz=pk.resolution_hz / h, rotation_line=line)

    ext_line = f"extent of the tips (harmonic {h_ext})"
    mean_line = "mean offset of the tips (harmonic 1)"
    if pe is None and pm is None:
        out["rotation_evidence"] = "no significant line in the tips' extent or mean offset"
        return out
    if pm is None:
        use(pe, h_ext, ext_line)
        out["rotation_evidence"] = "extent line only (no significant once-per-revolution line)"
        return out
    if pe is None:
        use(pm, 1, mean_line)
        out["rotation_evidence"] = "once-per-revolution line only (no significant extent line)"
        return out
    fe, fm = abs(pe.frequency_hz) / h_ext, abs(pm.frequency_hz)
    if abs(fe - fm) <= pm.resolution_hz:
        use(pe, h_ext, ext_line)
        out["rotation_evidence"] = (f"extent line / {h_ext} ({fe:.4g} Hz) and once-per-revolution line "
                                    f"({fm:.4g} Hz) agree")
    elif pe.significance >= pm.significance:
        use(pe, h_ext, ext_line)
        out["rotation_evidence"] = (f"extent line / {h_ext} ({fe:.4g} Hz, {pe.significance:.3g}x the median power) "
                                    f"preferred to the disagreeing once-per-revolution line ({fm:.4g} Hz, "
                                    f"{pm.significance:.3g}x)")
    else:
        use(pm, 1, mean_line)
        out["rotation_evidence"] = (f"once-per-revolution line ({fm:.4g} Hz, {pm.significance:.3g}x the median "
                                    f"power) preferred to the disagreeing extent line / {h_ext} ({fe:.4g} Hz, "
                                    f"{pe.significance:.3g}x)")
    return out


def _sense(vals):
    """The sign convention of ``rotation_rate_hz``, in words: only the
    orientation (a bottom view) shows the sense of the spin; tip tracks in
    one side view give a rate without a sense (reported positive)."""
    f = vals.get("rotation_rate_hz")
    if f is None:
        return None
    if vals.get("rotation_source") == "orientation":
        return ("counter-clockwise seen from above (positive)" if f > 0 else
                "clockwise seen from above (negative)")
    return "not observed (one side view shows the rate, not the sense); reported positive"


def _labelled_by_position(offsets):
    """Tracks labelled by image position never cross: their order (or, for
    one track, its sign) is the same in at least 90 % of the frames."""
    fin = np.all(np.isfinite(offsets), axis=0)
    o = offsets[:, fin]
    if o.shape[1] == 0:
        return False
    if o.shape[0] == 1:
        return max(np.mean(o[0] > 0), np.mean(o[0] < 0)) >= 0.9
    order = np.argsort(o, axis=0)
    _, counts = np.unique(order.T, axis=0, return_counts=True)
    return counts.max() / o.shape[1] >= 0.9


def _phase_rate(t, s, pk):
    """The frequency of the phasor ``s`` (e^{2 i alpha}) refined from the spectral peak ``pk``: the slope of
    its phase, demodulated by the peak and unwrapped against its 9-frame average (no cycle slips), by least
    squares with the standard error of :func:`_line_fit`; the maximum-likelihood estimate for phase noise.
    The windowed peak's Cramer-Rao bound was 2.4 times below its actual scatter (40 synthetic drops, an
    independent audit, reproduced: 3.6e-3 against 1.5e-3 Hz); the slope's scatter is 2.0e-3 with a standard
    error of 2.2e-3 (300 records, 5 deg noise; honest to 25 deg). Where the phase scatters by more than
    PHASE_SCATTER_MAX (unwrapping unsure), the peak's frequency is kept, with the larger of the two errors.
    Returns (frequency, its standard error, the phase's scatter in rad)."""
    f0 = pk.frequency_hz
    z = s * np.exp(-2j * np.pi * f0 * t)
    m = min(9, t.size)
    ref = np.unwrap(np.angle(np.convolve(z, np.ones(m) / m, mode="same")))
    ph = ref + np.angle(z * np.exp(-1j * ref))
    coef, se = _line_fit(t, ph, 1)
    f = f0 + coef[0] / (2 * np.pi)
    sd = float(se[0] / (2 * np.pi))
    spread = float(np.std(ph - np.polyval(coef, t - t.mean())))
    if spread > PHASE_SCATTER_MAX or not math.isfinite(f):
        return f0, max(sd, pk.sd_hz or 0.0), spread
    return float(f), sd, spread


def _half(sd, k):
    return None if sd is None else sd / k


def directed_elevation(alpha, beta):
    """Elevation of the directed body axis: the undirected fits (alpha in
    [0, pi)) flip the sign of beta each time the azimuth passes pi; unwrap
    the azimuth and undo the flips. Sign chosen so the mean is >= 0 (wings
    cone upward)."""
    a = np.asarray(alpha, float)
    b = np.asarray(beta, float)
    ok = np.isfinite(a)
    au = np.full_like(a, np.nan)
    bd = np.full_like(b, np.nan)
    idx = np.flatnonzero(ok)
    # unwrapped within each stretch found without a long gap: across 100 lost frames the turns are not known,
    # and a wrong count flipped the rest (cone 0.66 deg for 20); each stretch's sign as the whole's rule
    cuts = np.flatnonzero(np.diff(idx) > UNWRAP_GAP) + 1
    for seg in np.split(idx, cuts):
        if seg.size == 0:
            continue
        au[seg] = np.unwrap(2 * a[seg]) / 2
        k = np.round((au[seg] - a[seg]) / np.pi)
        part = b[seg] * np.where(np.mod(k, 2) == 0, 1.0, -1.0)
        if np.nanmean(part) < 0 if np.isfinite(part).any() else False:
            part = -part
        bd[seg] = part
    return bd, au


def _coning(traj, window, rotation=None, rotation_sd=None, aliased=None):
    """Cone angle and coning rate from the directed elevation. A coning rate
    is reported only when the window holds ``MIN_CONING_CYCLES`` cycles of it
    and its line is not a harmonic of the spin (within half a spectral bin or
    three standard deviations): a wing seen at an angle projects an ellipse
    whose tilt, and so beta, repeats at multiples of the rotation rate (the
    simulated A. palmatum drop: a peak at twice the spin). Otherwise
    ``coning_rate_hz`` is None and ``coning_reason`` says why."""
    out = {"cone_angle_deg": None, "cone_angle_sd_deg": None, "cone_angle_spread_deg": None, "coning_rate_hz": None,
           "coning_rate_sd_hz": None,
           "coning_amplitude_deg": None, "coning_reason": None}
    if traj.alpha is None or traj.beta is None:
        out["coning_reason"] = "no orientation columns (alpha, beta) in the record"
        return out
    bd, _ = directed_elevation(traj.alpha, traj.beta)
    b = bd[window]
    fin = np.isfinite(b)
    if fin.sum() < MIN_SPECTRUM_FRAMES:
        out["coning_reason"] = f"elevation known in {int(fin.sum())} frames of the window (at least {MIN_SPECTRUM_FRAMES})"
        return out
    if aliased:                 # the mean of an elevation sampled at one phase of the turn is not its mean
        out["coning_reason"] = f"no cone angle or coning rate: {aliased}"
        return out
    out["cone_angle_deg"] = float(np.degrees(np.nanmean(b)))
    # the mean's standard error (as every other _sd_ of the table), with the frames' correlation: the
    # frame-to-frame spread (about 5 deg) was given as the sd and weighted fits 20 x too loosely (an audit)
    _, se = _line_fit(traj.t[window][fin], b[fin], 0)
    out["cone_angle_sd_deg"] = float(np.degrees(se[0]))
    out["cone_angle_spread_deg"] = float(np.degrees(np.nanstd(b)))
    t = traj.t[window]
    pk = spectral_peak(t, [b - np.nanmean(b)])
    if pk is None:
        out["coning_reason"] = "no significant line in the elevation"
        return out
    f = abs(pk.frequency_hz)
    cycles = f / pk.resolution_hz
    fs_w = 1.0 / float(np.median(np.diff(t)))
    if f >= NYQUIST_MARGIN * fs_w / 2:
        # a line at half the frame rate: the directed axis flips every frame, a spin folded by the frame rate (80
        # Hz at 300 frames/s): neither a coning rate (149.97 Hz was one) nor a cone angle (0.05 deg for 20)
        out["coning_reason"] = (f"the elevation's line at {f:.4g} Hz is within {100 * (1 - NYQUIST_MARGIN):g} % of half "
                                f"the frame rate ({fs_w / 2:.4g} Hz): a spin too fast for the frame rate? no cone "
                                "angle or coning rate")
        out["cone_angle_deg"] = out["cone_angle_sd_deg"] = out["cone_angle_spread_deg"] = None
        return out
    if cycles < MIN_CONING_CYCLES:
        out["coning_reason"] = (f"the elevation's line at {f:.4g} Hz makes {math.floor(cycles * 100) / 100:.2f} "
                                f"cycles in the record (at least {MIN_CONING_CYCLES:g})")   # 2.97 was shown as 3
        return out
    if rotation is None:
        out["coning_reason"] = (f"the elevation's line at {f:.4g} Hz cannot be told from a spin harmonic without "
                                "a rotation rate")
        return out
    fr = abs(rotation)
    k = max(1, int(round(f / fr)))
    tol = max(0.5 * pk.resolution_hz, 3 * math.hypot(pk.sd_hz or 0.0, k * (rotation_sd or 0.0)))
    if abs(f - k * fr) <= tol:
        out["coning_reason"] = (f"the elevation's line at {f:.4g} Hz is {f / fr:.3g} x the rotation rate: spin "
                                f"harmonic {k} (the wing's projection), not coning")
        return out
    # a harmonic above half the frame rate shows folded back: at 500 frames/s the 10th of a 40 Hz spin is
    # at 100 Hz (it was reported as coning)
    fs = 1.0 / float(np.median(np.diff(t)))
    for k in range(2, ALIASED_HARMONICS + 1):
        if k * fr <= fs / 2:
            continue
        seen = abs((k * fr + fs / 2) % fs - fs / 2)
        tol = max(0.5 * pk.resolution_hz, 3 * math.hypot(pk.sd_hz or 0.0, k * (rotation_sd or 0.0)))
        if abs(f - seen) <= tol:
            out["coning_reason"] = (f"the elevation's line at {f:.4g} Hz is spin harmonic {k} ({k * fr:.4g} Hz) "
                                    f"folded back by the {fs:.4g} frames/s, not coning")
            return out
    out["coning_rate_hz"] = f
    out["coning_rate_sd_hz"] = pk.sd_hz
    out["coning_amplitude_deg"] = float(np.degrees(pk.amplitude))
    return out


def _precession(traj, window, rate, rate_sd=None):
    """Radius of the horizontal circle the seed describes at the rotation rate: only for a rate that
    makes ``MIN_CYCLES`` turns in the window, stands above its own error and lies below half the frame
    rate (else ``precession_reason`` says why: at a rate near zero the circle's cosine is the constant,
    and radii of 125 km were reported for a seed that did not spin)."""
    out = {"precession_radius_m": None, "precession_radius_px": None, "precession_reason": None}
    if not traj.horizontal:
        out["precession_reason"] = "no horizontal position in the record"
        return out
    if rate is None:
        out["precession_reason"] = "no rotation rate"
        return out
    t = traj.t[window]
    f = abs(rate)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    fs = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else 0.0
    if rate_sd is not None and f <= 3 * rate_sd:
        out["precession_reason"] = f"the rotation rate {rate:.3g} +- {rate_sd:.2g} Hz is not three times its error"
        return out
    # the circle's cosine and sine told apart from the drift (a constant and a line) over the window: at a rate
    # near zero they are the same columns (125 km was reported); half a turn of a 0.5 Hz spin is enough
    tc = t - t.mean()
    A = np.column_stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t), np.ones(t.size), tc])
    A = A / np.maximum(np.linalg.norm(A, axis=0), 1e-300)
    cond = float(np.linalg.cond(A))
    if not cond <= PRECESSION_CONDITION:
        out["precession_reason"] = (f"the rotation rate {rate:.3g} Hz makes {f * duration:.3g} turns in the window: "
                                    f"too few to tell its circle from the drift (condition {cond:.3g})")
        return out
    if f >= NYQUIST_MARGIN * fs / 2:
        out["precession_reason"] = (f"the rotation rate {f:.4g} Hz is within {100 * (1 - NYQUIST_MARGIN):g} % of "
                                    f"half the frame rate ({fs / 2:.4g} Hz): its circle is not sampled")
        return out
    comps = {}
    for axis, (vals, unit) in traj.horizontal.items():
        v = vals[window]
        ok = np.isfinite(v)
        if ok.sum() < MIN_SPECTRUM_FRAMES:
            continue
        A = np.column_stack([np.cos(2 * np.pi * f * t[ok]), np.sin(2 * np.pi * f * t[ok]), np.ones(ok.sum()),
                             t[ok] - t[ok].mean()])
        coef, *_ = np.linalg.lstsq(A, v[ok], rcond=None)
        comps[axis] = (math.hypot(coef[0], coef[1]), unit)
    if not comps:
        return out
    units = {u for _, u in comps.values()}
    unit = "m" if "m" in units else "px"
    amps = [a for a, u in comps.values() if u == unit]
    # a circle of radius R: each horizontal coordinate oscillates with amplitude R
    out[f"precession_radius_{unit}"] = float(np.mean(amps))
    return out
