"""The per-passage chain of cm_metrics written as vectorised numpy/SciPy, for bench/passage_chain.

Same method, constants and steps as core/monitor (train_speed, bogie_detection, train_layout,
motion_reconstruction, indicator, passage_metrics) and core/signal (zero-phase Butterworth =
scipy.signal.sosfiltfilt(butter(...)); integrate_fd = FFT integration with the |H|^2 Butterworth
high-pass and the padding of core/signal/integrate.cpp). Whole-array operations throughout; the
only Python loops run over a handful of candidates, bogies, rest points, reflected stretches or
optimiser steps, never over samples.

Only for the benchmark: it assumes the inputs are valid (the C++ validates; this does not).
"""
import math
from functools import lru_cache

import numpy as np
from scipy import fft as sfft
from scipy import signal
from scipy.linalg import solve_banded

# core/monitor/bogie_detection.hpp, train_layout.hpp, train_speed.cpp
X2_AXLE_SPACING = 2.9
BOGIE_WINDOW = 10.0
QS_LONG, QS_SHORT = 20.0, 1.5
MIN_RELATIVE_STRENGTH = 0.12
EDGE_FADE, EDGE_CLEARANCE = 3.0, 1.0
ENV_LOW, ENV_HIGH, ENV_SMOOTHING, ENV_RATE, ENV_FADE = 1.0, 30.0, 0.010, 500.0, 0.1
DETECTION_RATE, DETECTION_HALF_TAPS, DETECTION_BETA = 333.0, 5, 8.0  # speed and bogies: a decimated copy
MIN_SPEED, MAX_SPEED = 5.0, 110.0
CANDIDATE_SHARE, MAX_CANDIDATES = 0.5, 4
X2_GAPS = (7.25, 8.0125, 8.975, 17.7)
SPEED_LAYOUT_TOLERANCE = 0.09
X2_RECURRING = (2.9, 7.25, 8.975, 17.7, 24.95)
CONFIDENT_RUN, MIN_MATCHED_GAPS, MIN_OUTLIER = 9, 3, 0.05
PULSE_SHARE = 0.3
SEED_RANGE = 0.15
X2_POWER_CAR, X2_POWER_TO_COACH, X2_WITHIN_CAR, X2_BETWEEN_CARS = 8.975, 8.0125, 17.7, 7.25
LAYOUT_TOLERANCE, END_CLEARANCE = 0.07, 9.0
# core/monitor/motion_reconstruction.*
MIN_REST_GAP, REST_HALF, END_REST_DISTANCE, END_REST_SPACING, FLAT_HALF = 12.0, 0.5, 9.0, 4.0, 4.0
MIN_HP, MAX_HP, GRID, GOLDEN_STEPS, INTEGRATION_ORDER, FLAT_WEIGHT, OPT_RATE = 0.1, 2.0, 10, 6, 4, 3.0, 125.0
SEARCH_PADDING = 8.0  # time constants of padding while searching f_hp (the final integration: 20)
MARGIN_TIME_CONSTANTS = 50.0  # indicator.hpp: window + margin processed for C and the peaks
# core/monitor/indicator.hpp, passage_metrics.hpp, saturation.hpp
LAMBDA1, LAMBDA2, INDICATOR_ORDER = 1.0, 0.2, 4
MIN_PASSAGE_SECONDS, MIN_TRAIN_SPEED, MAX_TRAIN_SPEED = 1.0, 5.0, 110.0
NOISY_REST_RMS, PEAK_LOWPASS = 0.5, 250.0
STANDARD_GRAVITY, CLIP_SHARE = 9.80665, 0.995
FLAG_NO_AXLES, FLAG_NO_CABIN, FLAG_SPEED_RANGE, FLAG_NOISY, FLAG_SATURATED, FLAG_NO_RECON = 2, 4, 8, 16, 32, 64
# Gaps that may follow each other along an X2 set (indices into X2_GAPS), either direction.
MAY_FOLLOW = {(2, 1), (1, 2), (1, 3), (3, 1), (3, 0), (0, 3)}


class ChainError(Exception):
    pass


# ----------------------------------------------------------------------------------------------
# Signal: zero-phase Butterworth and frequency-domain integration

@lru_cache(maxsize=256)
def _butter(order, btype, f1, f2, fs):
    wn = (f1, f2) if btype == 'bandpass' else f1
    return signal.butter(order, wn, btype, fs=fs, output='sos')


def bandpass(x, fs, f_low, f_high, order=4):
    return signal.sosfiltfilt(_butter(order, 'bandpass', f_low, f_high, fs), x)


def lowpass(x, fs, fc, order=4):
    return signal.sosfiltfilt(_butter(order, 'lowpass', fc, 0.0, fs), x)


def fft_plan_length(n):
    """core/signal/fft.cpp: the smallest of 2^k * {8, 9, 10, 12, 14, 16} / 8 that is >= n (a
    ladder of few, fast lengths, so that FFT plans are reused)."""
    if n <= 8:
        return max(n, 1)
    octave = 1 << (n.bit_length() - 1)
    for numerator in (8, 9, 10, 12, 14, 16):
        length = octave // 8 * numerator
        if length >= n:
            return length


def integrate_fd_padding(n, fs, f_hp, order, time_constants=20.0):
    tau = 1.0 / (2.0 * math.pi * f_hp * math.sin(math.pi / (2.0 * order)))
    wanted = max(time_constants * tau * fs, 3.0 * fs / f_hp)
    return int(math.ceil(min(wanted, max(4.0 * n, 65536.0))))


def _end_level(x, fs, f_hp, at_end):
    n = x.size
    k = min(max(int(fs / (20.0 * f_hp)), 2), n)
    v = x[n - k:][::-1] if at_end else x[:k]
    t = np.arange(k, dtype=float)
    st, sx, stt, stx = t.sum(), v.sum(), t @ t, t @ v
    denom = k * stt - st * st
    if not denom > 0:
        return x[-1] if at_end else x[0]
    slope = (k * stx - st * sx) / denom
    return (sx - slope * st) / k


@lru_cache(maxsize=64)
def _bins(length, fs, warp=1):
    """tan(pi f / (fs warp)) and 2 pi f of the bins 1 .. length/2 (the plan ladder has few lengths);
    warp > 1: the bilinear warping of the rate warp * fs (a decimated copy, as the record)."""
    f = np.arange(1, length // 2 + 1) * (fs / length)
    tan_f = np.tan(np.pi * f / (fs * warp))
    if warp == 1:
        tan_f[f >= 0.5 * fs] = np.inf
    return tan_f, 2.0 * np.pi * f


def integrate_fd(x, fs, times, f_hp, order, time_constants=20.0):
    return integrate_prepared(prepare_integration(x, fs, f_hp, order, time_constants), times, f_hp)


def prepare_integration(x, fs, f_hp, order, time_constants=20.0, pad=None, warp=1):
    """core/signal/integrate.cpp SpectralIntegrator::prepare: odd reflections about robust end
    levels (repeated when the padding exceeds the record), a raised-cosine bridge, rfft.
    pad given: SpectralIntegrator::prepare_padded (f_hp then only sets the end levels' fit)."""
    n = x.size
    if pad is None:
        pad = integrate_fd_padding(n, fs, f_hp, order, time_constants)
    length = fft_plan_length(n + 2 * pad + 64)
    extended = n + 2 * pad
    bridge = length - extended
    ext = np.empty(length)
    ext[pad:pad + n] = x
    level_left = _end_level(x, fs, f_hp, False)
    level_right = _end_level(x, fs, f_hp, True)
    stretch = n - 1
    first, last = pad, pad + n - 1
    blend = min(stretch, 32)
    # One reflected stretch at a time (each reflects the one before it).
    for r in range(0, (pad - 1) // stretch + 1):
        k = np.arange(r * stretch + 1, min((r + 1) * stretch, pad) + 1)
        if r == 0:
            w = np.where(k >= blend, 1.0, 0.5 * (1.0 - np.cos(np.pi * k / blend)))
            c_right = x[-1] + w * (level_right - x[-1])
            c_left = x[0] + w * (level_left - x[0])
        else:
            c_right = level_right + r * (level_right - level_left)
            c_left = level_left + r * (level_left - level_right)
        ext[last + k] = 2.0 * c_right - ext[last + 2 * r * stretch - k]
        ext[first - k] = 2.0 * c_left - ext[first - 2 * r * stretch + k]
    j = np.arange(1, bridge + 1)
    a, b = ext[extended - 1], ext[0]
    ext[extended:] = a + (b - a) * (0.5 * (1.0 - np.cos(np.pi * j / (bridge + 1))))

    return dict(spectrum=sfft.rfft(ext), fs=fs, order=order, n=n, pad=pad, length=length, warp=warp,
                levels=(level_left, level_right))


def _power_ratio(tan_cut, tan_f, order):
    r2 = (tan_cut / tan_f) ** 2
    power = r2
    for _ in range(order - 1):
        power = power * r2
    return power


def integrate_prepared(prepared, times, f_hp, part=None, f_split=0.0, first=0, count=None):
    """SpectralIntegrator::integrate / above / below: G(f) (none for f_hp = 0), (i 2 pi f)^-times,
    the split mask L = 1 / (1 + (f / f_split)^16) or 1 - L, irfft; samples [first, first + count)."""
    fs, order, n, pad, length, warp = (prepared[k] for k in ('fs', 'order', 'n', 'pad', 'length', 'warp'))
    spectrum = prepared['spectrum'].copy()
    tan_f, omega = _bins(length, fs, warp)
    gain = np.ones(tan_f.size)
    if f_hp > 0:
        gain = 1.0 / (1.0 + _power_ratio(math.tan(math.pi * f_hp / (fs * warp)), tan_f, order))  # 1 at tan_f = inf
    if part is not None:
        with np.errstate(over='ignore', divide='ignore'):
            q = _power_ratio(math.tan(math.pi * f_split / (fs * warp)), tan_f, SPLIT_ORDER)
            gain = gain * (1.0 / (1.0 + q) if part == 'above' else 1.0 / (1.0 + 1.0 / q))
    if not (times == 0 and f_hp == 0 and part != 'above'):
        spectrum[0] = 0.0
    if times == 0:
        spectrum[1:] *= gain
    elif times == 1:
        spectrum[1:] *= -1j * (gain / omega)
        if length % 2 == 0:
            spectrum[-1] = 0.0
    else:
        spectrum[1:] *= -gain / (omega * omega)
    count = n if count is None else count
    return sfft.irfft(spectrum, length)[pad + first:pad + first + count]


# core/signal/two_rate_integrate.*: the part above f_split at the full rate with a short padding,
# the part below on every step-th sample with integrate_fd's padding, Hermite back.
SPLIT_ORDER, SPLIT_PER_LOW_RATE, SPLIT_PADDING_TIME_CONSTANTS, LOW_END_PADDING = 8, 1.0 / 12.5, 20.0, 64


def _split_padding(fs, f_split, step):
    tau = 1.0 / (2.0 * math.pi * f_split * math.sin(math.pi / (2.0 * SPLIT_ORDER)))
    samples = int(math.ceil(SPLIT_PADDING_TIME_CONSTANTS * tau * fs))
    return (samples + step - 1) // step * step


def two_rate_low_part(x, fs, step, order):
    """TwoRateIntegrator::prepare's low_part(): the part below the split, every step-th sample."""
    f_split = SPLIT_PER_LOW_RATE * fs / step
    prepared = prepare_integration(x, fs, 0.25 * f_split, order, pad=_split_padding(fs, f_split, step))
    nodes = (x.size - 1) // step + 1
    return integrate_prepared(prepared, 0, 0.0, 'below', f_split, 0, (nodes - 1) * step + 1)[::step]


def two_rate_integrate(x, fs, step, order, f_hp):
    """TwoRateIntegrator::integrate: (displacement, velocity) as integrate_fd's."""
    n = x.size
    f_split = SPLIT_PER_LOW_RATE * fs / step
    pad = _split_padding(fs, f_split, step)
    prepared = prepare_integration(x, fs, f_hp, order, pad=pad)
    displacement = integrate_prepared(prepared, 2, f_hp, 'above', f_split)
    velocity = integrate_prepared(prepared, 1, f_hp, 'above', f_split)
    below = integrate_prepared(prepared, 0, 0.0, 'below', f_split, -pad, n + 2 * pad)
    # L of integrate_fd's extension on the low-rate grid: the transform's own result within half
    # the padding, beyond it the repeated odd reflections about moving centres.
    level_left, level_right = prepared['levels']
    stretch, reliable = n - 1, pad // 2
    outer = (integrate_fd_padding(n, fs, f_hp, order) + step - 1) // step
    inner = (n - 1) // step + 2
    p = (np.arange(outer + inner + outer) - outer) * step
    sign = np.ones(p.size)
    offset = np.zeros(p.size)
    while True:
        out = (p < -reliable) | (p > n - 1 + reliable)
        if not out.any():
            break
        right = out & (p > n - 1)
        k = np.where(right, p - (n - 1), -p)
        r = (k - 1) // stretch
        centre = np.where(right, level_right + r * (level_right - level_left), level_left + r * (level_left - level_right))
        centre_at = np.where(right, n - 1 + r * stretch, -r * stretch)
        offset = np.where(out, offset + sign * 2.0 * centre, offset)
        sign = np.where(out, -sign, sign)
        p = np.where(out, 2 * centre_at - p, p)
    slow = offset + sign * below[p + pad]
    low = prepare_integration(slow, fs / step, f_hp, order, pad=LOW_END_PADDING, warp=step)
    u, v, a = (integrate_prepared(low, t, f_hp) for t in (2, 1, 0))
    # Cubic Hermite on each interval of nodes, values and derivatives at both ends.
    h = step / fs
    j = np.arange(n)
    i = j // step + outer
    s = (j % step) / step
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * h, 3 * s2 - 2 * s3, (s3 - s2) * h
    displacement += h00 * u[i] + h10 * v[i] + h01 * u[i + 1] + h11 * v[i + 1]
    velocity += h00 * v[i] + h10 * a[i] + h01 * v[i + 1] + h11 * a[i + 1]
    return displacement, velocity


def _prefix(x):
    p = np.empty(x.size + 1)
    p[0] = 0.0
    np.cumsum(x, out=p[1:])
    return p


def _parabolic(y0, y1, y2):
    denom = y0 - 2.0 * y1 + y2
    with np.errstate(divide='ignore', invalid='ignore'):
        off = np.clip(0.5 * (y0 - y2) / denom, -0.5, 0.5)
    return np.where(denom < 0, off, 0.0)


# ----------------------------------------------------------------------------------------------
# Bogies and train layout

@lru_cache(maxsize=None)
def _detection_taps(fs, step):
    return signal.firwin(2 * DETECTION_HALF_TAPS * step + 1, 0.5 * fs / step, window=('kaiser', DETECTION_BETA), fs=fs)


def detection_signal(accel, fs):
    """Low-passed (Kaiser windowed sinc, zero delay, even reflection at the ends) and decimated to
    about DETECTION_RATE, as make_detection_signal in core/monitor/bogie_detection.cpp."""
    step = int(math.floor(fs / DETECTION_RATE))
    half = DETECTION_HALF_TAPS * max(step, 1)
    if step < 2 or accel.size // step < 64:
        return accel, fs
    padded = np.pad(accel, half, mode='reflect')
    out = signal.upfirdn(_detection_taps(fs, step), padded, down=step)
    first = 2 * half // step
    return out[first:first + accel.size // step], fs / step


def faded_ends(x, fade):
    # x minus its mean, faded in and out over `fade` samples at each end (raised cosine): a
    # recording cut mid-train (or mid-impact) would otherwise pivot the filter's odd padding on
    # its loaded end.
    n = x.size
    fade = min(n // 2, fade)
    w = 0.5 * (1 - np.cos(np.pi * np.arange(fade) / fade))
    faded = x - x.mean()
    faded[:fade] *= w
    faded[n - fade:] *= w[::-1]
    return faded


def band_at_rest(x, fs, fade, f_low, f_high):
    # Faded to rest at both ends and extended by two periods of f_low of zeros, so that the
    # filter's odd padding pivots on zero, not on an impact (band_at_rest in bogie_detection.cpp).
    pad = int(min(math.ceil(2.0 * fs / f_low), 2.0 * x.size + 64))
    extended = np.zeros(x.size + 2 * pad)
    extended[pad:pad + x.size] = faded_ends(x, fade)
    return bandpass(extended, fs, f_low, f_high)[pad:pad + x.size]


def quasi_static_band(accel, fs, speed):
    return band_at_rest(accel, fs, int(EDGE_FADE / speed * fs), speed / QS_LONG, min(speed / QS_SHORT, 0.45 * fs))


def moving_average(x, m):
    half = m // 2
    p = _prefix(x)
    i = np.arange(x.size)
    a = np.maximum(0, i - half)
    b = np.minimum(x.size, i + half + 1)
    return (p[b] - p[a]) / (b - a)


def detect_bogies(accel, fs, speed, axle_spacing):
    """Returns (t_center, strength) arrays in time order."""
    band = quasi_static_band(accel, fs, speed)
    spm = fs / speed
    smooth = max(1, int(spm) | 1)
    energy = np.sqrt(moving_average(band * band, smooth))
    half_pair = 0.5 * axle_spacing * spm  # samples, not rounded
    n = energy.size
    idx = np.arange(n, dtype=np.float64)
    before = np.interp(idx - half_pair, idx, energy, left=0.0, right=0.0)
    after = np.interp(idx + half_pair, idx, energy, left=0.0, right=0.0)
    score = np.sqrt(before * after)
    empty = np.empty(0)
    if n == 0 or score.max() <= 0:
        return empty, empty
    # Only where both axle pulses lie inside the recording.
    edge = max(1, int((0.5 * axle_spacing + EDGE_CLEARANCE) * spm))
    if n - edge <= edge:
        return empty, empty
    mid = score[edge:n - edge]
    cand = np.flatnonzero((mid > score[edge - 1:n - edge - 1]) & (mid >= score[edge + 1:n - edge + 1])) + edge
    if cand.size == 0:
        return empty, empty
    cand = cand[np.argsort(-score[cand], kind='stable')]
    top = score[cand[0]]
    cand = cand[score[cand] >= MIN_RELATIVE_STRENGTH * top]
    min_sep = 2.0 * axle_spacing * spm
    # Greedy, strongest first, none within min_sep of a stronger chosen one: each pass takes the
    # strongest candidate left and strikes out its neighbours (one pass per bogie).
    chosen = []
    alive = np.ones(cand.size, bool)
    while alive.any():
        c = cand[int(np.argmax(alive))]
        chosen.append(c)
        alive &= np.abs(cand - c) >= min_sep
    chosen = np.sort(np.array(chosen))
    off = _parabolic(score[chosen - 1], score[chosen], score[chosen + 1])
    return (chosen + off) / fs, score[chosen] / top


def _near(d, expected):
    return abs(d - expected) <= LAYOUT_TOLERANCE * expected


def _matches_from_power_car(gaps):
    if len(gaps) < 3:
        return False
    for k, g in enumerate(gaps):
        expected = X2_POWER_CAR if k == 0 else X2_POWER_TO_COACH if k == 1 else (
            X2_WITHIN_CAR if k % 2 == 0 else X2_BETWEEN_CARS)
        if not _near(g, expected):
            return False
    return True


def recognise_x2(t_center, duration, speed):
    """Index of the cabin-car bogie, or -1 (core/monitor/train_layout.cpp)."""
    n = t_center.size
    if n < 4:
        return -1
    gaps = (np.diff(t_center) * speed).tolist()
    first = _near(gaps[0], X2_POWER_CAR) and _matches_from_power_car(gaps)
    last = (not first) and _near(gaps[-1], X2_POWER_CAR) and _matches_from_power_car(gaps[::-1])
    if not first and not last:
        return -1
    end = n - 1 if first else 0
    far_gap = gaps[-1] if first else gaps[0]
    if (n - 2) % 2 != 0 or not _near(far_gap, X2_WITHIN_CAR):
        return -1
    half_window = 0.5 * BOGIE_WINDOW / speed
    tc = t_center[end]
    clearance = END_CLEARANCE / speed
    in_view = tc + clearance <= duration if first else tc - clearance >= 0
    if not in_view or tc - half_window < 0 or tc + half_window > duration:
        return -1
    return end


# ----------------------------------------------------------------------------------------------
# Speed

def axle_envelope(accel, fs):
    band = band_at_rest(accel, fs, int(ENV_FADE * fs), ENV_LOW, min(ENV_HIGH, 0.45 * fs))
    step = max(1, int(fs / ENV_RATE))
    half = max(1, int(0.5 * ENV_SMOOTHING * fs))
    p = _prefix(band * band)
    i = np.arange(band.size // step) * step
    a = np.maximum(0, i - half)
    b = np.minimum(band.size, i + half + 1)
    return np.sqrt((p[b] - p[a]) / (b - a)), fs / step


def wheelbase_candidates(env, rate, axle_spacing):
    c = env - env.mean()
    energy = c @ c
    if not energy > 0:
        return []
    lo = int(math.floor(axle_spacing / MAX_SPEED * rate))
    hi = min(c.size - 2, int(math.ceil(axle_spacing / MIN_SPEED * rate)))
    if hi <= lo + 2:
        return []
    # Autocorrelation by FFT (zero-padded, so linear, not circular).
    spec = sfft.rfft(c, sfft.next_fast_len(2 * c.size, real=True))
    r = sfft.irfft(spec.real ** 2 + spec.imag ** 2)[:hi + 2] / energy
    lags = np.arange(max(1, lo), hi + 1)
    rl, rm, rr = r[lags - 1], r[lags], r[lags + 1]
    peak = (rm > 0) & (rm > rl) & (rm >= rr)
    lag = (lags + _parabolic(rl, rm, rr))[peak] / rate
    height = rm[peak]
    order = np.argsort(-height, kind='stable')
    lag, height = lag[order], height[order]
    if height.size == 0:
        return []
    keep = height >= CANDIDATE_SHARE * height[0]
    return list(zip(lag[keep][:MAX_CANDIDATES].tolist(), height[keep][:MAX_CANDIDATES].tolist()))


def _match_gap(d):
    for k, g in enumerate(X2_GAPS):
        if abs(d / g - 1) < SPEED_LAYOUT_TOLERANCE:
            return k
    return -1


def robust_slope(x, y):
    x = np.asarray(x)
    y = np.asarray(y)
    keep = np.ones(x.size, bool)
    slope = None
    for p in range(2):
        if keep.sum() < 3:
            return None
        xk, yk = x[keep], y[keep]
        mx, my = xk.mean(), yk.mean()
        sxx = ((xk - mx) ** 2).sum()
        if not sxx > 0:
            return None
        slope = ((xk - mx) * (yk - my)).sum() / sxx
        if p == 1:
            break
        residual = np.abs(y - my - slope * (x - mx))
        med = np.partition(residual, residual.size // 2)[residual.size // 2]
        keep = residual <= max(3 * 1.4826 * med, MIN_OUTLIER)
    return slope


def match_layout(t, gaps, v):
    speed, matched = 0.0, 0
    for _ in range(6):
        match = [_match_gap(g * v) for g in gaps.tolist()]
        best_start, best_length, start = 0, 0, 0
        while start < len(gaps):
            end = start
            if match[start] >= 0:
                end = start + 1
                while end < len(gaps) and (match[end - 1], match[end]) in MAY_FOLLOW:
                    end += 1
            if end - start > best_length:
                best_start, best_length = start, end - start
            start = max(end, start + 1)
        if best_length < MIN_MATCHED_GAPS:
            break
        run = match[best_start:best_start + best_length]
        position = np.concatenate(([0.0], np.cumsum([X2_GAPS[m] for m in run])))
        time = t[best_start:best_start + best_length + 1]
        slope = robust_slope(time, position)
        if slope is None:
            break
        v = slope
        speed, matched = v, best_length
    return speed, matched


def fit_x2_layout(accel, fs, axle_spacing, v0, seeded=False):
    t, _ = detect_bogies(accel, fs, v0, axle_spacing)
    if t.size < 2:
        return 0.0, 0
    gaps = np.diff(t)
    speed, matched = match_layout(t, gaps, v0)
    if not seeded or matched >= MIN_MATCHED_GAPS:
        return speed, matched
    for gap in gaps.tolist():  # seeds: each gap read as each X2 distance, near the hypothesis
        for distance in X2_GAPS:
            v = distance / gap
            if abs(v / v0 - 1) <= SEED_RANGE:
                s2, m2 = match_layout(t, gaps, v)
                if m2 > matched:
                    speed, matched = s2, m2
    return speed, matched


def wheelbase_speed(accel, fs, axle_spacing, v0):
    band = quasi_static_band(accel, fs, v0)
    mid = band[1:-1]
    i = np.flatnonzero((mid > 0) & (mid > band[:-2]) & (mid >= band[2:])) + 1
    if i.size == 0:
        raise ChainError('no axle found: no quasi-static axle pulse')
    times = (i + _parabolic(band[i - 1], band[i], band[i + 1])) / fs
    heights = band[i]
    threshold = PULSE_SHARE * np.sort(heights)[heights.size * 3 // 4]
    pulses = times[heights >= threshold]
    tau0 = axle_spacing / v0
    d = np.diff(pulses)
    pairs = d[(d >= 0.8 * tau0) & (d <= 1.25 * tau0)]
    if pairs.size == 0:
        raise ChainError('no axle found: no two quasi-static axle pulses one bogie apart')
    return axle_spacing / np.sort(pairs)[pairs.size // 2]


def train_speed(accel, fs, axle_spacing=X2_AXLE_SPACING):
    env, rate = axle_envelope(accel, fs)
    candidates = wheelbase_candidates(env, rate, axle_spacing)
    if not candidates:
        raise ChainError('no axle found: no recurring axle pattern in the signal')
    coarse = axle_spacing / candidates[0][0]
    if abs(axle_spacing / X2_AXLE_SPACING - 1) < 0.01:
        speeds = []
        for lag, _ in candidates:
            for d in X2_RECURRING:
                v = d / lag
                if MIN_SPEED <= v <= MAX_SPEED and not any(abs(s / v - 1) < 0.02 for s in speeds):
                    speeds.append(v)
        best_speed, best_matched = 0.0, 0
        for v0 in speeds:
            speed, matched = fit_x2_layout(accel, fs, axle_spacing, v0)
            if matched >= MIN_MATCHED_GAPS:  # the bogies found again at the fitted speed
                refined = fit_x2_layout(accel, fs, axle_spacing, speed)
                if refined[1] >= matched:
                    speed, matched = refined
            if matched >= MIN_MATCHED_GAPS and matched > best_matched:
                best_speed, best_matched, coarse = speed, matched, v0
            if best_matched >= CONFIDENT_RUN:
                break
        for v0 in speeds:  # last resort: seeds from each hypothesis's own gaps
            if best_matched >= MIN_MATCHED_GAPS:
                break
            speed, matched = fit_x2_layout(accel, fs, axle_spacing, v0, True)
            if matched >= MIN_MATCHED_GAPS and matched > best_matched:
                best_speed, best_matched, coarse = speed, matched, v0
        if best_matched >= MIN_MATCHED_GAPS:
            return best_speed
    return wheelbase_speed(accel, fs, axle_spacing, coarse)


# ----------------------------------------------------------------------------------------------
# Displacement reconstruction

def _windows(times, half_metres, rate, speed, n):
    centre = np.asarray(times) * rate
    half = half_metres / speed * rate
    i0 = np.clip(np.ceil(centre - half).astype(np.int64), 0, n)
    i1 = np.clip(np.floor(centre + half).astype(np.int64) + 1, 0, n)
    return i0, i1


def layout_at(rest_times, mid_car, rate, speed, n):
    i0, i1 = _windows(rest_times, REST_HALF, rate, speed, n)
    ok = i1 > i0
    points = (np.asarray(rest_times)[ok], i0[ok], i1[ok])
    f0, f1 = _windows(mid_car, FLAT_HALF, rate, speed, n)
    okf = (f1 - f0) >= 3
    return points, (f0[okf], f1[okf])


def levels_of(u, points):
    _, i0, i1 = points
    p = _prefix(u)
    return (p[i1] - p[i0]) / (i1 - i0)


def _natural_spline(pt, level):
    """Second derivatives of the natural cubic spline through (pt, level): one banded solve."""
    n = pt.size
    m = np.zeros(n)
    if n < 3:
        return m
    h = np.diff(pt)
    ab = np.zeros((3, n - 2))
    ab[0, 1:] = h[1:-1] / 6          # upper diagonal
    ab[1] = (h[:-1] + h[1:]) / 3     # diagonal
    ab[2, :-1] = h[1:-1] / 6         # lower diagonal
    slope = np.diff(level) / h
    m[1:-1] = solve_banded((1, 1), ab, slope[1:] - slope[:-1], check_finite=False)
    return m


def remove_baseline(points, level, rate, u, velocity=None):
    """u minus the natural cubic spline through the at-rest levels (constant outside);
    velocity minus its slope. Returns new arrays."""
    pt = points[0]
    n = u.size
    base = np.full(n, level[0])
    slope = None
    if pt.size > 1:
        # Samples strictly between the outer points, by index (t = i / rate).
        lo = int(np.searchsorted(np.arange(n) / rate, pt[0], side='right'))
        hi = int(np.searchsorted(np.arange(n) / rate, pt[-1], side='left'))
        t = np.arange(lo, hi) / rate
        base[hi:] = level[-1]
        m = _natural_spline(pt, level)
        k = np.searchsorted(pt, t, side='left') - 1
        h = pt[k + 1] - pt[k]
        a = (pt[k + 1] - t) / h
        b = (t - pt[k]) / h
        mk, mk1, lk, lk1 = m[k], m[k + 1], level[k], level[k + 1]
        base[lo:hi] = a * lk + b * lk1 + ((a * a * a - a) * mk + (b * b * b - b) * mk1) * h * h / 6
        if velocity is not None:
            slope = np.zeros(n)
            slope[lo:hi] = (lk1 - lk) / h + ((1 - 3 * a * a) * mk + (3 * b * b - 1) * mk1) * h / 6
    u = u - base
    if velocity is not None and slope is not None:
        velocity = velocity - slope
    return u, velocity


def objective(u, layout, rate):
    points, (f0, f1) = layout
    level = levels_of(u, points)
    pt = points[0]
    if level.size > 2:
        predicted = level[:-2] + (level[2:] - level[:-2]) * (pt[1:-1] - pt[:-2]) / (pt[2:] - pt[:-2])
        loo = np.mean((level[1:-1] - predicted) ** 2)
    else:
        loo = 0.0
    u, _ = remove_baseline(points, level, rate, u)
    flat = 0.0
    if f0.size:
        # Residual about each stretch's least-squares line, all stretches at once from prefix
        # sums of u, u^2 and i u (i the sample index).
        i = np.arange(u.size, dtype=float)
        p1, p2, pi = _prefix(u), _prefix(u * u), _prefix(i * u)
        cnt = (f1 - f0).astype(float)
        su, suu, siu = p1[f1] - p1[f0], p2[f1] - p2[f0], pi[f1] - pi[f0]
        si = (f0 + f1 - 1) * cnt / 2                      # sum of i over the stretch
        sii = ((f1 - 1) * f1 * (2 * f1 - 1) - (f0 - 1) * f0 * (2 * f0 - 1)) / 6.0
        stt = sii - si * si / cnt
        stu = siu - si * su / cnt
        suu_c = suu - su * su / cnt
        resid = suu_c - np.where(stt > 0, stu * stu / np.where(stt > 0, stt, 1), 0.0)
        flat = float(np.mean(np.maximum(resid, 0.0) / cnt))
    return math.sqrt(loo + FLAT_WEIGHT * FLAT_WEIGHT * flat)


def without_line(x):
    n = x.size
    t = np.arange(n, dtype=float)
    dt = t - t.mean()
    mx = x.mean()
    stt = dt @ dt
    slope = (dt @ (x - mx)) / stt if stt > 0 else 0.0
    return x - mx - slope * dt


def _march(start, step, limit_ok):
    """start, start+step, ... while limit_ok (the same running sum as the C++ loop)."""
    out = []
    t = start
    while limit_ok(t):
        out.append(t)
        t += step
    return out


def reconstruct_motion(accel, fs, speed, t_center):
    if t_center.size == 0:
        raise ChainError('no axle found: no bogie passage in the signal')
    n = accel.size
    duration = n / fs
    margin = REST_HALF / speed
    before = _march(t_center[0] - END_REST_DISTANCE / speed, -END_REST_SPACING / speed, lambda t: t - margin >= 0)
    dist_prev = np.diff(t_center) * speed
    mids = (0.5 * (t_center[:-1] + t_center[1:]))[dist_prev >= MIN_REST_GAP]
    after = _march(t_center[-1] + END_REST_DISTANCE / speed, END_REST_SPACING / speed,
                   lambda t: t + margin <= duration)
    rest = np.concatenate((before[::-1], mids, after))
    if rest.size == 0:
        raise ChainError('no at-rest point')
    detrended = without_line(accel)

    step = max(1, int(fs / OPT_RATE))
    split = step >= 2 and n >= 2 * step
    coarse = two_rate_low_part(detrended, fs, step, INTEGRATION_ORDER) if split else detrended
    rate = fs / step if split else fs
    layout = layout_at(rest, mids, rate, speed, coarse.size)
    if layout[0][0].size == 0:
        raise ChainError('no at-rest point inside the signal')

    def evaluate(log_f):
        u = integrate_fd(coarse, rate, 2, math.exp(log_f), INTEGRATION_ORDER, SEARCH_PADDING)
        return objective(u, layout, rate)

    lo, hi = math.log(MIN_HP), math.log(min(MAX_HP, 0.2 * rate))
    dl = (hi - lo) / (GRID - 1)
    best, best_j = lo, math.inf
    for k in range(GRID):
        j = evaluate(lo + k * dl)
        if j < best_j:
            best_j, best = j, lo + k * dl
    a, b = max(lo, best - dl), min(hi, best + dl)
    golden = (math.sqrt(5.0) - 1) / 2
    c, d = b - golden * (b - a), a + golden * (b - a)
    jc, jd = evaluate(c), evaluate(d)
    for _ in range(GOLDEN_STEPS):
        if jc < jd:
            b, d, jd = d, c, jc
            c = b - golden * (b - a)
            jc = evaluate(c)
        else:
            a, c, jc = c, d, jd
            d = a + golden * (b - a)
            jd = evaluate(d)
    f_hp = math.exp(best)
    if min(jc, jd) < best_j:
        f_hp = math.exp(c if jc < jd else d)

    if split and f_hp <= 0.25 * SPLIT_PER_LOW_RATE * rate:
        displacement, velocity = two_rate_integrate(detrended, fs, step, INTEGRATION_ORDER, f_hp)
    else:
        prepared = prepare_integration(detrended, fs, f_hp, INTEGRATION_ORDER)
        displacement = integrate_prepared(prepared, 2, f_hp)
        velocity = integrate_prepared(prepared, 1, f_hp)
    points, _ = layout_at(rest, [], fs, speed, n)
    displacement, velocity = remove_baseline(points, levels_of(displacement, points), fs, displacement, velocity)
    return dict(displacement=displacement, velocity=velocity, f_highpass=f_hp, rest_times=rest,
                t_center=t_center)


# ----------------------------------------------------------------------------------------------
# The chain

def windowed_rms(x, fs, t0, t1):
    n = x.size
    i0 = int(min(max(math.ceil(t0 * fs - 1e-9), 0), n))
    i1 = int(min(max(math.ceil(t1 * fs - 1e-9), 0), n))
    seg = x[i0:i1]
    return math.sqrt((seg @ seg) / seg.size)


def peak_in(x, fs, t0, t1):
    n = x.size
    i0 = int(min(max(math.ceil(t0 * fs), 0), n))
    i1 = int(min(max(math.ceil(t1 * fs), 0), n))
    return float(np.abs(x[i0:i1]).max()) if i1 > i0 else math.nan


def passage_metrics(accel, fs, range_g):
    """The fields of cm_metrics (core/monitor/passage_metrics.cpp), plus peak_u_raw: max |u| of
    the unfiltered displacement over the cabin window (what the chain of separate SQL functions
    computes with ts_max_abs(ts_slice(cm_displacement(...))))."""
    m = dict(flags=0, train_type='unknown', saturated=0, speed=None, t0=None, t1=None, t_center=None,
             peak_u=None, peak_v=None, peak_a=None, c_u=None, c_v=None, c_a=None, f_highpass=None,
             peak_u_raw=None)
    n = accel.size
    duration = n / fs
    if range_g:
        m['saturated'] = int(np.abs(accel).max() >= CLIP_SHARE * range_g * STANDARD_GRAVITY)
        if m['saturated']:
            m['flags'] |= FLAG_SATURATED
    if duration < MIN_PASSAGE_SECONDS:
        m['flags'] |= 1
        return m
    detection, rate = detection_signal(accel, fs)
    try:
        v = train_speed(detection, rate)
    except ChainError:
        m['flags'] |= FLAG_NO_AXLES
        return m
    m['speed'] = v
    if v < MIN_TRAIN_SPEED or v > MAX_TRAIN_SPEED:
        m['flags'] |= FLAG_SPEED_RANGE
        return m
    t_center, _ = detect_bogies(detection, rate, v, X2_AXLE_SPACING)
    try:
        if m['saturated']:  # not reconstructed: no displacement, peaks or indicators anyway
            raise ChainError('saturated')
        motion = reconstruct_motion(accel, fs, v, t_center)
    except ChainError:
        motion = None
    if t_center.size == 0:
        m['flags'] |= FLAG_NO_AXLES
        return m
    cabin = recognise_x2(t_center, duration, v)
    m['train_type'] = 'X2' if cabin >= 0 or _is_x2(t_center, v) else 'other'
    if cabin < 0:
        m['flags'] |= FLAG_NO_CABIN
    else:
        half = 0.5 * BOGIE_WINDOW / v
        tc = t_center[cabin]
        m['t0'], m['t1'], m['t_center'] = tc - half, tc + half, tc
    if motion is None:
        if not m['saturated']:
            m['flags'] |= FLAG_NO_RECON
    else:
        m['f_highpass'] = motion['f_highpass']
        i0 = np.maximum(0.0, (motion['rest_times'] - 0.5 / v) * fs).astype(np.int64)
        i1 = np.minimum(n, ((motion['rest_times'] + 0.5 / v) * fs).astype(np.int64))
        ok = i1 > i0
        p = _prefix(accel * accel)
        count = (i1 - i0)[ok].sum()
        if count > 0 and math.sqrt((p[i1[ok]] - p[i0[ok]]).sum() / count) > NOISY_REST_RMS:
            m['flags'] |= FLAG_NOISY
    if m['t0'] is None or m['saturated']:
        return m
    t0, t1 = m['t0'], m['t1']
    fc = min(PEAK_LOWPASS, 0.45 * fs)
    # Peaks and indicators: only the window and a margin of 50 of the slowest time constants.
    i0 = int(min(max(math.ceil(t0 * fs), 0), n))
    i1 = int(min(max(math.ceil(t1 * fs), 0), n))
    margin = MARGIN_TIME_CONSTANTS / (2.0 * math.pi * fc * math.sin(math.pi / 8.0)) + 1.0 / fs
    s0 = int(min(max(math.ceil((t0 - margin) * fs), 0), n))
    s1 = int(min(max(math.ceil((t1 + margin) * fs), 0), n))
    m['peak_a'] = float(np.abs(lowpass(accel[s0:s1], fs, fc)[i0 - s0:i1 - s0]).max())
    if motion is not None:
        u = motion['displacement']
        m['peak_u'] = float(np.abs(lowpass(u[s0:s1], fs, fc)[i0 - s0:i1 - s0]).max())
        m['peak_v'] = float(np.abs(lowpass(motion['velocity'][s0:s1], fs, fc)[i0 - s0:i1 - s0]).max())
        j0 = int(min(max(math.ceil(t0 * fs - 1e-9), 0), n))
        j1 = int(min(max(math.ceil(t1 * fs - 1e-9), 0), n))
        m['peak_u_raw'] = float(np.abs(u[j0:max(j0, j1)]).max())
    j0 = int(min(max(math.ceil(t0 * fs - 1e-9), 0), n))
    j1 = int(min(max(math.ceil(t1 * fs - 1e-9), 0), n))
    f_int = 0.5 * v / LAMBDA1
    tau = 1.0 / (2.0 * math.pi * f_int * math.sin(math.pi / (2.0 * INDICATOR_ORDER)))
    margin = int(math.ceil(MARGIN_TIME_CONSTANTS * tau * fs))
    s0, s1 = max(0, j0 - margin), min(n, j1 + margin)
    band = bandpass(accel[s0:s1], fs, v / LAMBDA1, v / LAMBDA2, INDICATOR_ORDER)

    def rms(x):
        seg = x[j0 - s0:j1 - s0]
        return math.sqrt((seg @ seg) / seg.size)
    m['c_a'] = rms(band)
    prepared = prepare_integration(band, fs, f_int, INDICATOR_ORDER)
    m['c_v'] = rms(integrate_prepared(prepared, 1, f_int))
    m['c_u'] = rms(integrate_prepared(prepared, 2, f_int))
    return m


def _is_x2(t_center, speed):
    """recognise_x2's is_x2 without the cabin-car conditions (only the train_type label)."""
    if t_center.size < 4:
        return False
    gaps = (np.diff(t_center) * speed).tolist()
    return (_near(gaps[0], X2_POWER_CAR) and _matches_from_power_car(gaps)) or (
        _near(gaps[-1], X2_POWER_CAR) and _matches_from_power_car(gaps[::-1]))


# ----------------------------------------------------------------------------------------------
# Timing helpers for bench/passage_chain

def stage_times(rows):
    """The steps of passage_metrics timed one by one, summed over rows of (fs, range_g, blob):
    the same rows as run_stages in bench/bench_passage_chain.cpp."""
    from time import perf_counter as clock
    t = {}

    def lap(name, since):
        now = clock()
        t[name] = t.get(name, 0.0) + now - since
        return now

    for fs, range_g, blob in rows:
        start = since = clock()
        accel = np.frombuffer(blob, '<f4').astype(np.float64)
        since = lap('decode', since)
        bool(np.abs(accel).max() >= CLIP_SHARE * range_g * STANDARD_GRAVITY)
        since = lap('saturation', since)
        detection, rate = detection_signal(accel, fs)
        since = lap('detection copy (333 Hz)', since)
        try:
            v = train_speed(detection, rate)
        except ChainError:
            continue
        since = lap('speed', since)
        t_center, _ = detect_bogies(detection, rate, v, X2_AXLE_SPACING)
        since = lap('bogie detection', since)
        try:
            motion = reconstruct_motion(accel, fs, v, t_center)
        except ChainError:
            continue
        since = lap('reconstruction', since)
        cabin = recognise_x2(t_center, accel.size / fs, v)
        since = lap('train layout', since)
        if cabin < 0:
            continue
        fc = min(PEAK_LOWPASS, 0.45 * fs)
        half = 0.5 * BOGIE_WINDOW / v
        tc = t_center[cabin]
        n = accel.size
        margin = MARGIN_TIME_CONSTANTS / (2.0 * math.pi * fc * math.sin(math.pi / 8.0)) + 1.0 / fs
        s0 = int(min(max(math.ceil((tc - half - margin) * fs), 0), n))
        s1 = int(min(max(math.ceil((tc + half + margin) * fs), 0), n))
        lowpass(accel[s0:s1], fs, fc)
        lowpass(motion['displacement'][s0:s1], fs, fc)
        lowpass(motion['velocity'][s0:s1], fs, fc)
        since = lap('peaks (3 low-passes)', since)
        f_int = 0.5 * v / LAMBDA1
        tau = 1.0 / (2.0 * math.pi * f_int * math.sin(math.pi / (2.0 * INDICATOR_ORDER)))
        s0 = int(min(max(math.ceil((tc - half) * fs - 1e-9) - math.ceil(MARGIN_TIME_CONSTANTS * tau * fs), 0), n))
        s1 = int(min(max(math.ceil((tc + half) * fs - 1e-9) + math.ceil(MARGIN_TIME_CONSTANTS * tau * fs), 0), n))
        band = bandpass(accel[s0:s1], fs, v / LAMBDA1, v / LAMBDA2, INDICATOR_ORDER)
        windowed_rms(band, fs, tc - half - s0 / fs, tc + half - s0 / fs)
        prepared = prepare_integration(band, fs, f_int, INDICATOR_ORDER)
        windowed_rms(integrate_prepared(prepared, 1, f_int), fs, tc - half - s0 / fs, tc + half - s0 / fs)
        windowed_rms(integrate_prepared(prepared, 2, f_int), fs, tc - half - s0 / fs, tc + half - s0 / fs)
        since = lap('indicators', since)
        t['total'] = t.get('total', 0.0) + since - start
        since = clock()
        step = int(fs / OPT_RATE)
        two_rate_low_part(accel, fs, step, INTEGRATION_ORDER)
        since = lap('  search copy (low part)', since)
        two_rate_integrate(accel, fs, step, INTEGRATION_ORDER, motion['f_highpass'])
        since = lap('  two-rate integrations', since)
    t['  f_hp optimisation (rest)'] = (t.get('reconstruction', 0.0) - t.get('  search copy (low part)', 0.0) -
                                      t.get('  two-rate integrations', 0.0))
    return t


def kernel_times(blob, fs, repeats=20):
    """Microseconds per call of the chain's kernels (as run_kernels in bench_passage_chain.cpp)."""
    from time import perf_counter as clock
    accel = np.frombuffer(blob, '<f4').astype(np.float64)
    coarse = lowpass(accel, fs, 100.0)[::8][:accel.size // 8]
    coarser = lowpass(accel, fs, 25.0)[::32][:accel.size // 32]

    def median_us(f):
        t = []
        for r in range(repeats + 1):
            start = clock()
            f()
            if r:
                t.append(1e6 * (clock() - start))
        return sorted(t)[len(t) // 2]

    def grid(x, rate):
        lo, hi = math.log(0.1), math.log(2.0)
        for k in range(10):
            integrate_fd(x, rate, 2, math.exp(lo + k * (hi - lo) / 9), 4)

    long_signal = np.random.default_rng(1).uniform(-1, 1, 65536)
    return {
        'bandpass 16000 samples, 44-222 Hz': median_us(lambda: bandpass(accel, fs, 44.4, 222.2)),
        'integrate_fd 16000 at 2 kHz, f_hp 0.75 Hz': median_us(lambda: integrate_fd(accel, fs, 2, 0.75, 4)),
        'integrate_fd 16000 at 2 kHz, f_hp 22 Hz': median_us(lambda: integrate_fd(accel, fs, 2, 22.0, 4)),
        'integrate_fd 2000 at 250 Hz, f_hp 0.1 Hz': median_us(lambda: integrate_fd(coarse, 250.0, 2, 0.1, 4)),
        'integrate_fd 2000 at 250 Hz, f_hp 1 Hz': median_us(lambda: integrate_fd(coarse, 250.0, 2, 1.0, 4)),
        'grid of 10 f_hp, 2000 at 250 Hz': median_us(lambda: grid(coarse, 250.0)),
        'grid of 10 f_hp, 500 at 62.5 Hz': median_us(lambda: grid(coarser, 62.5)),
        'rfft + irfft, 65536': median_us(lambda: sfft.irfft(sfft.rfft(long_signal), 65536)),
        'highpass gain, 32769 bins (tan)': median_us(
            lambda: 1.0 / (1.0 + (math.tan(math.pi * 22.0 / fs) / np.tan(np.pi * np.arange(1, 32769) / 65536)) ** 8)),
    }


def _serve(path):
    """Commands on stdin, one JSON line answered for each: round (a timed pass over the database),
    stages, kernels, dump (the latest round's results), quit."""
    import json
    import sqlite3
    import sys
    import time
    con = sqlite3.connect('file:%s?mode=ro' % path, uri=True)
    results = {}
    for command in sys.stdin:
        command = command.strip()
        if command == 'round':
            results = {}
            start = time.perf_counter()
            for pid, fs, range_g, blob in con.execute(
                    'SELECT passage_id, fs, range_g, accel FROM passages ORDER BY passage_id'):
                results[pid] = passage_metrics(np.frombuffer(blob, '<f4').astype(np.float64), fs, range_g)
            seconds = time.perf_counter() - start
            print(json.dumps({'mode': 'numpy', 'passages': len(results), 'seconds': seconds}), flush=True)
        elif command == 'stages':
            rows = con.execute('SELECT fs, range_g, accel FROM passages ORDER BY passage_id').fetchall()
            t = stage_times(rows)
            print(json.dumps({'mode': 'stages', 'passages': len(rows), 'seconds': t.get('total', 0.0),
                              'stages': t}), flush=True)
        elif command == 'kernels':
            fs, blob = con.execute('SELECT fs, accel FROM passages ORDER BY passage_id LIMIT 1').fetchone()
            print(json.dumps({'mode': 'kernels', 'passages': 1, 'seconds': 0.0, 'kernels': kernel_times(blob, fs)}),
                  flush=True)
        elif command == 'dump':
            for pid in sorted(results):
                print(json.dumps({'result': 'numpy', 'passage_id': pid, 'value': results[pid]}), flush=True)
            print(json.dumps({'done': 1}), flush=True)
        elif command == 'quit':
            break
        elif command:
            print(json.dumps({'error': 'unknown command ' + command}), flush=True)


if __name__ == '__main__':
    import sys
    if len(sys.argv) != 3 or sys.argv[1] != 'serve':
        sys.exit('usage: passage_chain_numpy.py serve DB')
    _serve(sys.argv[2])
