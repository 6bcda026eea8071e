"""ISO 2631-1 frequency weightings: tabulated values, exact time-domain realisation, errors.

Expected values come from outside the module: the weighting factors tabulated in
ISO 2631-1:1997 (Tables 3 and 4, as found in public copies, see below), closed-form
steady-state responses, scipy.signal.lsim (an independent first-order-hold
discretisation) and scipy.signal.bilinear as the counter-example.
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal as sps
from scipy.interpolate import CubicSpline

from motoride.comfort import (
    METHODS,
    WEIGHTING_NAMES,
    WEIGHTINGS,
    ComfortError,
    apply_weighting,
    frequency_weighting,
    weighted_rms,
    weighting_parameters,
    weighting_tf,
)
from motoride.errors import MotorideError

# --------------------------------------------------------------------------
# Tabulated weighting factors
# --------------------------------------------------------------------------

# Nominal one-third-octave band centres (ISO 266 / IEC 61260), band numbers
# n = -17 (0.02 Hz) ... 26 (400 Hz); the exact centre of band n is 10**(n/10) Hz.
NOMINAL = dict(
    zip(
        range(-17, 27),
        (
            0.02, 0.025, 0.0315, 0.04, 0.05, 0.063, 0.08, 0.1, 0.125, 0.16,
            0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6,
            2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0,
            20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
            200.0, 250.0, 315.0, 400.0,
        ),
        strict=True,
    )
)  # fmt: skip

# ISO 2631-1:1997, weighting factors x 1000, typed as printed (the number of
# decimals is the printed precision).  The standard itself could not be read
# here; the values are those of public copies in GitHub code found through the
# stored code index (file ids of that index in brackets), which agree with one
# another wherever they overlap:
#   A  Python "overall_aw_value" script [18026302511]: Table 3, Wk and Wd,
#      0.1-400 Hz;
#   B  Python "ISO2631Analyzer" class, "Exact frequency weightings from ISO
#      2631-1 Tables 3 and 4" [25104960787]: Table 3 Wk, Wd 0.1-80 Hz, Wf
#      0.02-4 Hz; Table 4 Wc, We, Wj 0.1-80 Hz (the only copy found of We, Wj);
#   C  C# comfort class [42047033972]: Wk, Wd, Wc 0.5-80 Hz;
#   D  C file "Elaborazioni.c" [14761639684]: Wd and Wc 1-400 Hz (the Wc
#      column is labelled "Weight_k" there); the only copy of Wc 100-400 Hz;
#   E  MATLAB Wf script [62505681546]: Wf 0.02-4 Hz, same as B.
# Each entry: first band number, factors from that band upwards.
TABLE = {
    # Table 3, column Wk (copy A; B and C agree on 0.1-80 Hz and 0.5-80 Hz).
    "Wk": (-10, "31.2 48.6 79.0 121 182 263 352 418 459 477 482 484 494 531 631 804 967 "
                "1039 1054 1036 988 902 768 636 513 405 314 246 186 132 88.7 54.0 28.5 "
                "15.2 7.90 3.98 1.95"),
    # Table 3, column Wd (copy A; B, C and D agree, including the 212 at 10 Hz).
    "Wd": (-10, "62.4 97.3 158 243 365 530 713 853 944 992 1011 1008 968 890 776 642 512 "
                "409 323 253 212 161 125 100 80.0 63.2 49.4 38.8 29.5 21.1 14.1 8.63 4.55 "
                "2.43 1.26 0.64 0.31"),
    # Table 3, column Wf, 0.02-4 Hz (copies B and E).
    "Wf": (-17, "24.2 37.7 59.7 97.1 157 267 461 695 895 1006 992 854 619 384 224 116 "
                "53.0 23.5 9.98 3.77 1.55 0.64 0.25 0.097"),
    # Table 4, column Wc: 0.1-80 Hz copy B (C agrees on 0.5-80 Hz), 100-400 Hz copy D.
    "Wc": (-10, "62.4 97.2 158 243 364 527 708 843 929 972 991 1000 1007 1012 1017 1022 "
                "1024 1013 974 891 776 647 512 409 325 256 199 156 118 84.4 "
                "56.7 34.5 18.2 9.71 5.06 2.55 1.25"),
    # Table 4, column We, 0.1-80 Hz (copy B).
    "We": (-10, "62.5 97.5 159 245 368 536 723 862 939 941 880 772 632 512 409 323 253 "
                "202 160 125 100 80.1 62.5 50.0 39.9 31.6 24.7 19.4 14.8 10.5"),
    # Table 4, column Wj, 0.1-80 Hz (copy B).
    "Wj": (-10, "31.0 48.3 78.5 120 181 262 351 417 458 478 484 485 483 482 489 524 528 "
                "793 946 1017 1030 1026 1018 1012 1007 1001 991 972 931 843"),
}  # fmt: skip

# Values in the copies that disagree with the standard's own formula far beyond
# the printed precision: (name, band) -> (as printed, as the formula gives).
TYPOS = {
    # Wd at 10 Hz (band 10): every copy found (A, B, C, D and a fifth, a Python
    # VDV script [39683989109]) prints 212, so the misprint may be in the
    # standard itself.  The formula gives 201.7 (10 Hz is an exact band centre,
    # so nominal and exact agree); the neighbours 253 and 161 and the
    # exact-centre table below (0.2020) agree with 202.
    ("Wd", 10): ("212", "202"),
    # Wj at 4 Hz (band 6): copy B prints 528 between 524 (3.15 Hz) and 793
    # (5 Hz); the formula gives 628.1 at 4 Hz (625.1 at 10**0.6 Hz): a 5 for a 6.
    ("Wj", 6): ("528", "628"),
}

# Table entries one unit of the last digit away from the rounded formula value,
# identical in every copy found (A, B, C): Wk at 1.25 Hz is 484 in the table,
# 484.55 by the formula at 1.25 Hz (484.65 at 10**0.1 Hz); Wk at 16 Hz is 768 in
# the table, 768.70 by the formula at 16 Hz (774.3 at 10**1.2 Hz).  Neither
# nominal nor exact frequencies nor Q1 = 0.71 instead of 1/sqrt(2) explain
# them; most likely rounding in the standard's own computation.  +-1 allowed.
ROUNDING = {("Wk", 1), ("Wk", 12)}


def _table_rows():
    for name, (first, text) in TABLE.items():
        for k, printed in enumerate(text.split()):
            yield name, first + k, printed


TABLE_ROWS = list(_table_rows())


def _decimals(printed: str) -> int:
    return len(printed.split(".")[1]) if "." in printed else 0


def test_table_has_the_expected_bands():
    # 0.1-400 Hz for Wk, Wd and Wc; 0.02-4 Hz for Wf; 0.1-80 Hz for We, Wj.
    counts = {name: len(text.split()) for name, (_, text) in TABLE.items()}
    assert counts == {"Wk": 37, "Wd": 37, "Wf": 24, "Wc": 37, "We": 30, "Wj": 30}


@pytest.mark.parametrize(("name", "band", "printed"), TABLE_ROWS)
def test_magnitude_matches_iso_2631_tables_at_nominal_frequencies(name, band, printed):
    """|W| x 1000 at the nominal band centre, rounded as printed, is the table value."""
    value = abs(frequency_weighting(name, NOMINAL[band])) * 1000.0
    digits = _decimals(printed)
    unit = 10.0**-digits
    expected = float(printed)
    if (name, band) in TYPOS:
        as_printed, corrected = TYPOS[name, band]
        assert printed == as_printed
        # the printed value is off by many units of its last digit, not by rounding
        assert abs(value - expected) > 5 * unit
        expected = float(corrected)
    units_off = round(value, digits) - expected
    allowed = 1 if (name, band) in ROUNDING else 0
    assert abs(units_off) <= (allowed + 0.01) * unit, (value, printed)


def test_tables_use_nominal_not_exact_band_centres():
    """The tabulated factors fit the nominal frequencies; at 10**(n/10) most do not."""
    match_nominal = match_exact = 0
    for name, band, printed in TABLE_ROWS:
        if (name, band) in TYPOS or (name, band) in ROUNDING:
            continue
        digits = _decimals(printed)
        for f, counter in ((NOMINAL[band], "nominal"), (10.0 ** (band / 10), "exact")):
            ok = round(abs(frequency_weighting(name, f)) * 1000.0, digits) == float(printed)
            if ok and counter == "nominal":
                match_nominal += 1
            elif ok:
                match_exact += 1
    rows = len(TABLE_ROWS) - len(TYPOS) - len(ROUNDING)
    assert match_nominal == rows
    assert match_exact < rows / 2
    # For instance Wk at band -9: 48.6 in the table, 48.62 at 0.125 Hz, 49.31 at
    # 10**-0.9 = 0.12589 Hz.
    assert abs(frequency_weighting("Wk", 0.125)) * 1000 == pytest.approx(48.62, abs=0.005)
    assert abs(frequency_weighting("Wk", 10**-0.9)) * 1000 == pytest.approx(49.31, abs=0.005)


# Factors at the exact band centres 10**(n/10) Hz, n = -10 ... 19 (0.1-80 Hz),
# from the table WK_TABLE of laghbani/Road-Condition-Analysis-Tool-V2,
# iso_weighting.py (commit 14207309604c94af74743a3667d81b777ef230cd), there
# labelled "ISO 2631-1 and VDI 2057"; it names no table, its values are the
# formula at the exact centres (e.g. Wk 0.0493 at band -9, Wd 0.2020 at 10 Hz),
# the convention of ISO 8041 / VDI 2057 rather than of ISO 2631-1.  Printed as
# factors with 4 decimals, i.e. x 1000 to 3 significant figures (integers from
# 100 up).
EXACT_CENTRE_TABLE = {
    "Wk": "0.0312 0.0493 0.0776 0.1210 0.1830 0.2640 0.3500 0.4190 0.4590 0.4770 "
          "0.4820 0.4850 0.4930 0.5310 0.6330 0.8070 0.9650 1.0390 1.0540 1.0370 "
          "0.9880 0.8990 0.7740 0.6370 0.5100 0.4030 0.3160 0.2450 0.1860 0.1340",
    "Wd": "0.0624 0.0987 0.1550 0.2420 0.3680 0.5330 0.7100 0.8540 0.9440 0.9910 "
          "1.0110 1.0070 0.9710 0.8910 0.7730 0.6400 0.5140 0.4080 0.3230 0.2550 "
          "0.2020 0.1600 0.1270 0.1000 0.0796 0.0630 0.0496 0.0387 0.0295 0.0213",
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(EXACT_CENTRE_TABLE))
def test_magnitude_matches_exact_centre_table(name):
    values = [float(v) for v in EXACT_CENTRE_TABLE[name].split()]
    bands = np.arange(-10, 20)
    thousandths = np.abs(frequency_weighting(name, 10.0 ** (bands / 10))) * 1000.0
    rounded = [round(v, 1 if v < 100 else 0) for v in thousandths]
    assert rounded == pytest.approx([1000 * v for v in values], abs=1e-9)


def test_reference_points():
    # Wk at 1 Hz: 0.482 (Table 3); each translational weighting is about 1 at its
    # most sensitive frequency and rolls off outside 0.4-100 Hz (0.08-0.63 Hz Wf).
    assert abs(frequency_weighting("Wk", 1.0)) == pytest.approx(0.48247, abs=5e-6)
    assert frequency_weighting("Wk", 0.0) == 0.0
    h = frequency_weighting("Wd", np.array([[0.0, 1.0], [2.0, 1e4]]))
    assert h.shape == (2, 2) and h.dtype == np.complex128
    assert abs(h[1, 1]) < 1e-5


# --------------------------------------------------------------------------
# Parameters and transfer functions
# --------------------------------------------------------------------------


def test_parameters_are_the_standard_ones():
    assert WEIGHTING_NAMES == ("Wc", "Wd", "We", "Wf", "Wj", "Wk")
    wk = weighting_parameters("Wk")
    assert (wk.f1, wk.f2, wk.f3, wk.f4, wk.q4) == (0.4, 100.0, 12.5, 12.5, 0.63)
    assert (wk.f5, wk.q5, wk.f6, wk.q6) == (2.37, 0.91, 3.35, 0.91)
    assert wk.q1 == wk.q2 == pytest.approx(1 / math.sqrt(2))
    wf = WEIGHTINGS["Wf"]
    assert (wf.f1, wf.f2, wf.f3, wf.f4, wf.q4) == (0.08, 0.63, math.inf, 0.25, 0.86)
    assert (wf.f5, wf.q5, wf.f6, wf.q6) == (0.0625, 0.80, 0.10, 0.80)
    wj = WEIGHTINGS["Wj"]
    assert math.isinf(wj.f3) and math.isinf(wj.f4)
    assert (wj.f5, wj.q5, wj.f6, wj.q6) == (3.75, 0.91, 5.32, 0.91)
    assert all(p.gain == 1.0 for p in WEIGHTINGS.values())
    assert WEIGHTINGS["We"].unit == "rad/s^2"
    assert {p.unit for n, p in WEIGHTINGS.items() if n != "We"} == {"m/s^2"}
    with pytest.raises(AttributeError):
        wk.f1 = 1.0  # frozen
    with pytest.raises(TypeError):
        WEIGHTINGS["Wx"] = wk  # read-only mapping


@pytest.mark.parametrize("name", WEIGHTING_NAMES)
def test_transfer_function_polynomials(name):
    num, den = weighting_tf(name)
    assert den[0] == 1.0
    assert len(den) - 1 == {"Wk": 8, "Wf": 8}.get(name, 6)
    assert len(num) < len(den)
    f = np.geomspace(0.01, 1000.0, 61)
    s = 2j * np.pi * f
    np.testing.assert_allclose(
        np.polyval(num, s) / np.polyval(den, s), frequency_weighting(name, f), rtol=1e-12
    )
    # scipy's own evaluation of the same polynomials
    _, h = sps.freqs(num, den, worN=2 * np.pi * f)
    np.testing.assert_allclose(h, frequency_weighting(name, f), rtol=1e-10)


# --------------------------------------------------------------------------
# Time domain: sinusoids
# --------------------------------------------------------------------------

SINE_CASES = [
    (name, f0)
    for name in WEIGHTING_NAMES
    # the band's low end, its middle and its high end (the magnitudes at every band
    # centre are the tables' tests above; this is the time-domain filter realising them)
    for f0 in ((0.05, 0.2, 1.0) if name == "Wf" else (0.5, 5.0, 62.5))
]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("name", "f0"), SINE_CASES)
def test_sine_weighted_rms_is_gain_times_rms(name, f0, method):
    """Steady state of A sin(2 pi f0 t): weighted r.m.s. = |W(f0)| A / sqrt(2) to 0.1 %."""
    amplitude = 2.5
    fs = 20.0 if name == "Wf" else 1000.0  # whole number of samples per period
    if method == "linear":
        fs *= 5.0  # linear hold: sinc(f0 dt)^2 droop, < 0.05 % at f0 dt < 0.0126
    settle = 60.0 if name == "Wf" else 20.0  # start-up transient from rest, s
    window = 40.0  # whole number of periods for every f0
    if method == "fft":
        settle = 0.0  # periodic record, no transient
    n_settle, n_window = round(settle * fs), round(window * fs)
    t = np.arange(n_settle + n_window) / fs
    x = amplitude * np.sin(2 * np.pi * f0 * t + 0.4)
    y = apply_weighting(name, x, 1.0 / fs, method)
    rms = np.sqrt(np.mean(y[n_settle:] ** 2))
    expected = abs(frequency_weighting(name, f0)) * amplitude / math.sqrt(2)
    assert rms == pytest.approx(expected, rel=1e-3)
    if method == "fft":
        assert weighted_rms(name, x, 1.0 / fs, method) == pytest.approx(expected, rel=1e-3)


def _held_gain(name, f0, fs, method, images=6):
    """Complex gain of the sampled system for a sampled sine, from the hold's spectrum.

    The input between samples is the samples convolved with the hold kernel
    (triangle for linear, cardinal cubic spline for cubic); its spectrum at
    f0 + k fs is K(f0/fs + k), which H weights; sampling the output folds
    the images back onto f0.
    """
    k = np.arange(-images, images + 1)
    f = f0 + k * fs
    h = frequency_weighting(name, np.abs(f))
    h = np.where(f < 0, np.conj(h), h)
    nu = f0 / fs + k
    if method == "linear":
        kernel = np.sinc(nu) ** 2
    else:
        kernel = np.sinc(nu) ** 4 * 3.0 / (2.0 + np.cos(2 * np.pi * nu))
    return np.sum(h * kernel)


@pytest.mark.parametrize("method", ["linear", "cubic"])
@pytest.mark.parametrize(
    ("name", "f0"), [("Wk", 12.0), ("Wk", 30.0), ("Wd", 40.0), ("Wj", 30.0), ("Wj", 50.0)]
)
def test_sampled_sine_at_200_hz_gives_the_holds_exact_gain(name, f0, method):
    """What the realisation assumes, exactly: the analog filter driven by the held input.

    At 200 Hz the hold matters (linear: sinc(0.06)^2 = 0.988 at 12 Hz), and the
    measured gain is the hold's predicted one to 1e-4.
    """
    fs = 200.0
    t = np.arange(round(60 * fs)) / fs
    y = apply_weighting(name, np.sin(2 * np.pi * f0 * t), 1.0 / fs, method)
    amplitude = math.sqrt(2.0 * np.mean(y[t >= 20.0] ** 2))
    assert amplitude == pytest.approx(abs(_held_gain(name, f0, fs, method)), rel=1e-4)
    if method == "linear" and name == "Wk" and f0 == 12.0:
        droop = amplitude / abs(frequency_weighting(name, f0))
        assert droop == pytest.approx(np.sinc(0.06) ** 2, rel=1e-4)
        assert droop < 0.989


# --------------------------------------------------------------------------
# Time domain: independence of the sampling rate
# --------------------------------------------------------------------------


def _sines(t, freqs, phase=0.3):
    return sum(np.sin(2 * np.pi * f * t + phase * i) for i, f in enumerate(freqs))


def _rms_after(y, t, start=20.0):
    return float(np.sqrt(np.mean(y[t >= start] ** 2)))


def _bilinear_rms(name, x, t, fs):
    b, a = sps.bilinear(*weighting_tf(name), fs=fs)  # no prewarping
    return _rms_after(sps.lfilter(b, a, x), t)


# 60 s records; from 20 s on, every frequency has a whole number of periods.
MILD = (0.8, 3.0, 12.0)
WITH_40_HZ = (0.8, 3.0, 12.0, 40.0)


@pytest.mark.parametrize("method", ["cubic", "fft"])
@pytest.mark.parametrize("freqs", [MILD, WITH_40_HZ], ids=["0.8-3-12Hz", "0.8-3-12-40Hz"])
@pytest.mark.parametrize("name", ["Wk", "Wd", "Wc", "We", "Wj"])
def test_same_rms_at_200_1000_5000_hz(name, freqs, method):
    results = []
    for fs in (200.0, 1000.0, 5000.0):
        t = np.arange(round(60 * fs)) / fs
        results.append(_rms_after(apply_weighting(name, _sines(t, freqs), 1 / fs, method), t))
    expected = math.sqrt(sum(abs(frequency_weighting(name, f)) ** 2 / 2 for f in freqs))
    assert results == pytest.approx([expected] * 3, rel=5e-3)
    assert max(results) / min(results) - 1 < 5e-3


def test_bilinear_at_200_hz_misses_where_it_matters():
    """The same check fails for a plain bilinear transform at 200 Hz with 40 Hz content.

    Wk with 0.8, 3, 12 and 40 Hz: scipy.signal.bilinear (no prewarping) is off
    by 1 % at 200 Hz, the exact realisation by 0.03 %.  With 0.8, 3 and 12 Hz
    only, bilinear stays within 0.5 % too (shown for contrast).
    """
    name, fs = "Wk", 200.0
    t = np.arange(round(60 * fs)) / fs
    ratios = {}
    for label, freqs in (("mild", MILD), ("40 Hz", WITH_40_HZ)):
        x = _sines(t, freqs)
        t_ref = np.arange(round(60 * 5000.0)) / 5000.0
        reference = _rms_after(apply_weighting(name, _sines(t_ref, freqs), 1 / 5000.0), t_ref)
        exact = _rms_after(apply_weighting(name, x, 1 / fs), t)
        assert exact == pytest.approx(reference, rel=5e-3)
        ratios[label] = _bilinear_rms(name, x, t, fs) / reference - 1
    assert abs(ratios["mild"]) < 5e-3
    assert abs(ratios["40 Hz"]) > 5e-3  # -1.0 %
    assert ratios["40 Hz"] < -0.009


# --------------------------------------------------------------------------
# Time domain: against independent realisations
# --------------------------------------------------------------------------


@pytest.mark.parametrize("name", WEIGHTING_NAMES)
def test_linear_equals_scipy_lsim_first_order_hold(name):
    """method="linear" is the exact response to the linearly interpolated input."""
    rng = np.random.default_rng(7)
    fs, n = 200.0, 3000
    x = rng.standard_normal(n)
    t = np.arange(n) / fs
    _, expected, _ = sps.lsim(weighting_tf(name), x, t, interp=True)
    y = apply_weighting(name, x, 1 / fs, "linear")
    scale = np.sqrt(np.mean(expected**2))
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-9 * scale)
    assert y[0] == 0.0  # at rest at the first sample, no direct feed-through


@pytest.mark.parametrize("name", ["Wk", "Wj", "Wf"])
def test_cubic_equals_linear_hold_on_the_refined_spline(name):
    """method="cubic" is the exact response to the not-a-knot spline through the samples."""
    rng = np.random.default_rng(11)
    fs, n, refine = 200.0, 800, 40
    t = np.arange(n) / fs
    b, a = sps.butter(4, 30.0, fs=fs)
    x = sps.lfilter(b, a, rng.standard_normal(n))  # smooth-ish random input
    fine_t = np.arange((n - 1) * refine + 1) / (fs * refine)
    fine_x = CubicSpline(t, x)(fine_t)
    fine_y = apply_weighting(name, fine_x, 1 / (fs * refine), "linear")[::refine]
    y = apply_weighting(name, x, 1 / fs, "cubic")
    scale = np.sqrt(np.mean(y**2))
    np.testing.assert_allclose(y, fine_y, rtol=0, atol=2e-4 * scale)


def test_fft_method_is_periodic():
    fs, n = 100.0, 1000
    t = np.arange(n) / fs
    x = np.cos(2 * np.pi * 7.0 * t)  # 70 whole periods
    y = apply_weighting("Wd", x, 1 / fs, "fft")
    h = frequency_weighting("Wd", 7.0)
    np.testing.assert_allclose(y, abs(h) * np.cos(2 * np.pi * 7.0 * t + np.angle(h)), atol=1e-12)


# --------------------------------------------------------------------------
# Shapes and conveniences
# --------------------------------------------------------------------------


@pytest.mark.parametrize("method", METHODS)
def test_batched_signals_match_row_by_row(method):
    rng = np.random.default_rng(3)
    x = rng.standard_normal((2, 3, 500))
    y = apply_weighting("Wk", x, 0.01, method)
    assert y.shape == x.shape
    for i in range(2):
        for j in range(3):
            np.testing.assert_allclose(y[i, j], apply_weighting("Wk", x[i, j], 0.01, method))
    rms = weighted_rms("Wk", x, 0.01, method)
    assert rms.shape == (2, 3)
    np.testing.assert_allclose(rms, np.sqrt(np.mean(y**2, axis=-1)))
    single = weighted_rms("Wk", x[0, 0], 0.01, method)
    assert np.ndim(single) == 0


def test_short_signals():
    assert apply_weighting("Wk", [1.0], 0.01).tolist() == [0.0]
    assert apply_weighting("Wk", [1.0, 2.0], 0.01).shape == (2,)
    assert apply_weighting("Wk", [1.0, 2.0, 0.5], 0.01, "linear").shape == (3,)


def test_import_does_not_load_scipy():
    code = "import sys, motoride.comfort; print('scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------


def _one_line_error(excinfo, *fragments):
    message = str(excinfo.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, message
    assert isinstance(excinfo.value, ValueError)
    assert isinstance(excinfo.value, MotorideError)


@pytest.mark.parametrize("name", ["Wx", "wk", "", None, 3])
def test_unknown_name(name):
    for call in (
        lambda: frequency_weighting(name, 1.0),
        lambda: weighting_tf(name),
        lambda: weighting_parameters(name),
        lambda: apply_weighting(name, [0.0, 1.0], 0.01),
        lambda: weighted_rms(name, [0.0, 1.0], 0.01),
    ):
        with pytest.raises(ComfortError) as excinfo:
            call()
        _one_line_error(excinfo, f"unknown weighting {name!r}", "Wk", "allowed are")


@pytest.mark.parametrize(
    ("f", "shown"),
    [
        (-1.0, "f = -1.0 Hz"),
        (math.nan, "f = nan Hz"),
        ([1.0, math.inf], "f[1] = inf Hz"),
        ([[0.5, -2.0]], "f[0, 1] = -2.0 Hz"),
    ],
)
def test_bad_frequency(f, shown):
    with pytest.raises(ComfortError) as excinfo:
        frequency_weighting("Wk", f)
    _one_line_error(excinfo, shown, "is not allowed: must be finite and >= 0")


def test_bad_frequency_type():
    with pytest.raises(ComfortError) as excinfo:
        frequency_weighting("Wk", 1.0 + 2.0j)
    _one_line_error(excinfo, "f = (1+2j)", "must be real numbers")
    with pytest.raises(ComfortError) as excinfo:
        frequency_weighting("Wk", "one")
    _one_line_error(excinfo, "f = 'one'", "must be real numbers")


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf, "0.01", None, True])
def test_bad_dt(dt):
    for call in (
        lambda: apply_weighting("Wk", [0.0, 1.0], dt),
        lambda: weighted_rms("Wk", [0.0, 1.0], dt),
    ):
        with pytest.raises(ComfortError) as excinfo:
            call()
        _one_line_error(excinfo, f"dt = {dt!r} s is not allowed: must be")
        assert "> 0" in str(excinfo.value) or "a finite real number" in str(excinfo.value)


@pytest.mark.parametrize(
    ("signal", "shown"),
    [
        ([0.0, math.nan, 1.0], "signal[1] = nan is not allowed: must be finite"),
        ([[0.0, 1.0], [math.inf, 0.0]], "signal[1, 0] = inf is not allowed"),
        ([], "shape (0,)"),
        (1.0, "shape ()"),
        ([1j, 0.0], "must be real numbers"),
        (["a", "b"], "must be real numbers"),
    ],
)
def test_bad_signal(signal, shown):
    with pytest.raises(ComfortError) as excinfo:
        apply_weighting("Wk", signal, 0.01)
    _one_line_error(excinfo, shown)


@pytest.mark.parametrize("method", ["bilinear", "", None])
def test_bad_method(method):
    with pytest.raises(ComfortError) as excinfo:
        apply_weighting("Wk", [0.0, 1.0], 0.01, method)
    _one_line_error(excinfo, f"method = {method!r} is not allowed", "'cubic'", "'fft'")


@pytest.mark.parametrize("shape", [(2,), (3,), (4,), (5,), (3, 1001), (2, 3, 57)])
def test_the_cubic_hold_is_scipys_not_a_knot_spline(shape):
    """The cubic pieces between samples are those of SciPy's not-a-knot CubicSpline."""
    from motoride.comfort.filtering import _hold_coefficients

    x = np.random.default_rng(len(shape) + shape[-1]).standard_normal(shape)
    ours = _hold_coefficients(x, 3)
    c = CubicSpline(np.arange(shape[-1], dtype=float), x, axis=-1, bc_type="not-a-knot").c
    for m in range(4):  # c[3 - m] multiplies sigma^m on each unit interval
        np.testing.assert_allclose(ours[m], np.moveaxis(c[3 - m], 0, -1), rtol=1e-12, atol=1e-12)
