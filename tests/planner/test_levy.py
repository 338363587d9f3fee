"""Mantegna Levy sampler: finite, heavy tails below beta = 2, Gaussian limit at 2, validation."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from planner.optimizers.levy import check_beta, levy, mantegna_sigma


@pytest.mark.parametrize("beta", [0.3, 1.0, 1.5, 1.9, 2.0])
def test_finite_with_the_requested_shape(beta):
    L = levy(np.random.default_rng(0), (200, 30), beta)
    assert L.shape == (200, 30) and np.all(np.isfinite(L))


def test_same_generator_state_same_steps():
    a = levy(np.random.default_rng(3), 100, 1.5)
    b = levy(np.random.default_rng(3), 100, 1.5)
    assert np.array_equal(a, b)


def test_sigma_formula_known_values():
    # beta = 1: [Gamma(2) sin(pi/2) / (Gamma(1) * 1 * 2^0)]^1 = 1
    assert mantegna_sigma(1.0) == pytest.approx(1.0, rel=1e-12)
    # beta = 1.5: the value quoted with every cuckoo-search implementation
    assert mantegna_sigma(1.5) == pytest.approx(0.696575, rel=1e-5)
    # beta = 2 through the raw formula: sin(pi) = 0 leaves only round-off
    assert mantegna_sigma(2.0, raw=True) < 1e-7
    with pytest.raises(ValueError, match="Gaussian limit"):
        mantegna_sigma(2.0)


def test_heavy_tails_for_beta_below_two():
    rng = np.random.default_rng(1)
    heavy = np.abs(levy(rng, 400_000, 1.5))
    gauss = np.abs(levy(rng, 400_000, 2.0))
    assert np.mean(gauss > 6) == 0.0           # N(0,1): P(|x| > 6) ~ 2e-9
    assert np.mean(heavy > 6) > 0.01
    # power-law tail P(|L| > x) ~ x^-beta: a decade costs a factor ~ 10^-1.5 ~ 0.032
    ratio = np.mean(heavy > 100) / np.mean(heavy > 10)
    assert 0.015 < ratio < 0.07
    assert stats.kurtosis(heavy) > 100 > stats.kurtosis(gauss)


def test_beta_two_is_the_standard_normal():
    x = levy(np.random.default_rng(2), 100_000, 2.0)
    assert abs(x.mean()) < 0.02 and abs(x.std() - 1.0) < 0.02
    assert stats.kstest(x, "norm").pvalue > 1e-3
    raw = levy(np.random.default_rng(2), 100_000, 2.0, raw=True)
    assert np.abs(raw).max() < 1e-4            # the vanishing formula, never the default


@pytest.mark.parametrize("beta", [0, -1, 2.0001, 3, float("nan"), float("inf"), "x", None])
def test_bad_beta_rejected(beta):
    with pytest.raises(ValueError, match="beta"):
        check_beta(beta)
    with pytest.raises(ValueError, match="beta"):
        levy(np.random.default_rng(0), 3, beta)
