"""The Butterworth low-pass of the UN R79 KPIs against its closed-form magnitude response and
against scipy.signal's design and filter (an independent implementation)."""

import math

import numpy as np
import pytest
from scipy import signal

from evaluator.lowpass import butterworth_sections, lowpass_from_rest


def response(sections, frequency, sample_rate):
    """The cascade's frequency response at ``frequency`` [Hz]."""
    z_inv = np.exp(-2j * math.pi * frequency / sample_rate)
    h = 1.0 + 0j
    for b0, b1, b2, a0, a1, a2 in sections:
        h *= (b0 + b1 * z_inv + b2 * z_inv**2) / (a0 + a1 * z_inv + a2 * z_inv**2)
    return h


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 8])
@pytest.mark.parametrize("cutoff, sample_rate", [(0.5, 100.0), (0.5, 10.0), (12.0, 50.0)])
def test_magnitude_is_the_bilinear_butterworth(order, cutoff, sample_rate):
    sections = butterworth_sections(order, cutoff, sample_rate)
    assert sections.shape == ((order + 1) // 2, 6)
    warped_cutoff = math.tan(math.pi * cutoff / sample_rate)
    for frequency in np.linspace(0.0, 0.49 * sample_rate, 23):
        expected = 1.0 / math.sqrt(1.0 + (math.tan(math.pi * frequency / sample_rate) / warped_cutoff) ** (2 * order))
        assert abs(response(sections, frequency, sample_rate)) == pytest.approx(expected, rel=1e-11, abs=1e-14)
    assert abs(response(sections, cutoff, sample_rate)) == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-12)


@pytest.mark.parametrize("order", [2, 3, 4])
def test_sections_and_filter_match_scipy(order):
    sample_rate, cutoff = 100.0, 0.5
    ours = butterworth_sections(order, cutoff, sample_rate)
    theirs = signal.butter(order, cutoff, fs=sample_rate, output="sos")
    # the same denominators (poles), in any order; the gains may sit in other sections
    assert sorted(map(tuple, np.round(ours[:, 3:], 13))) == sorted(map(tuple, np.round(theirs[:, 3:], 13)))
    x = 1.5 + np.random.default_rng(3).normal(size=3000).cumsum() * 0.01
    expected, _ = signal.sosfilt(theirs, x, zi=signal.sosfilt_zi(theirs) * x[0])
    np.testing.assert_allclose(lowpass_from_rest(ours, x), expected, rtol=0.0, atol=1e-12)


def test_a_constant_start_passes_unchanged():
    sections = butterworth_sections(4, 0.5, 100.0)
    x = np.concatenate((np.full(2000, -3.0), np.full(50, 1.0)))
    y = lowpass_from_rest(sections, x)
    # rounding only: the poles at |z| 0.97-0.99 carry it along (scipy.signal.sosfilt from its
    # sosfilt_zi drifts by 1.3e-12 over the same 2000 samples, this filter by 1.5e-12)
    np.testing.assert_allclose(y[:2000], -3.0, rtol=0.0, atol=5e-12)
    assert y[2000] == pytest.approx(-3.0, abs=1e-6) and -3.0 < y[-1] < 1.0  # then it follows, slowly
    assert len(lowpass_from_rest(sections, np.empty(0))) == 0


@pytest.mark.parametrize("cutoff", [0.0, 50.0, 60.0])
def test_a_cutoff_outside_the_band_is_refused(cutoff):
    with pytest.raises(ValueError, match="cut-off"):
        butterworth_sections(4, cutoff, 100.0)
