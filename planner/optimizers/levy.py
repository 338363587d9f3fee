"""Levy-stable step lengths by Mantegna's algorithm.

Reference: Mantegna, R. N. (1994). Fast, accurate algorithm for numerical simulation of
Levy stable stochastic processes. Physical Review E 49(5), 4677-4683; as used for Levy
flights by Yang, X.-S. & Deb, S. (2009), Cuckoo search via Levy flights.

A step is ``L = u / |v|^(1/beta)`` with ``u ~ N(0, sigma_u^2)``, ``v ~ N(0, 1)`` and

    sigma_u = [Gamma(1 + beta) sin(pi beta / 2) / (Gamma((1 + beta) / 2) beta 2^((beta - 1) / 2))]^(1/beta).

Its tails fall like ``|L|^-(1 + beta)``, so the power-law exponent is ``lambda = beta + 1``
(the IBSO paper's "1 < beta < 3" is this lambda).  Valid stability indices are
``0 < beta <= 2``.  **beta = 2 is the Gaussian limit** of the stable family, but
Mantegna's formula degenerates there: ``sin(pi) = 0`` makes ``sigma_u`` about ``1e-8``
in floating point, so the raw formula gives steps that vanish (the paper's ``beta = 2``
silently switches its Levy term off).  :func:`levy` therefore returns standard normal
steps at ``beta = 2`` and never evaluates the vanishing formula;
:func:`mantegna_sigma` with ``raw=True`` shows what the raw formula would give.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from kernel.files import InputError

__all__ = ["levy", "levy_sampler", "mantegna_sigma", "check_beta"]


def check_beta(beta) -> float:
    """Validate a stability index: a finite float in ``(0, 2]``."""
    try:
        b = float(beta)
    except (TypeError, ValueError):
        raise InputError(f"levy: beta must be a number in (0, 2], got {beta!r}") from None
    if not (math.isfinite(b) and 0.0 < b <= 2.0):
        raise InputError(
            f"levy: beta must be in (0, 2] (beta = 2 is the Gaussian limit; the "
            f"power-law exponent is beta + 1), got {beta!r}"
        )
    return b


@functools.lru_cache(maxsize=32)
def mantegna_sigma(beta: float, raw: bool = False) -> float:
    """Mantegna's ``sigma_u`` for stability index ``beta``.

    Parameters
    ----------
    beta : float
        In ``(0, 2]``.
    raw : bool
        At ``beta = 2`` return the raw formula's value (about 1e-8, the degeneracy)
        instead of raising.

    Returns
    -------
    float
    """
    b = check_beta(beta)
    if b == 2.0 and not raw:
        raise InputError(
            "levy: Mantegna's sigma_u vanishes at beta = 2 (sin(pi) = 0); "
            "levy() uses the Gaussian limit there"
        )
    num = math.gamma(1.0 + b) * math.sin(math.pi * b / 2.0)
    den = math.gamma((1.0 + b) / 2.0) * b * 2.0 ** ((b - 1.0) / 2.0)
    return abs(num / den) ** (1.0 / b)


def levy(rng: np.random.Generator, size, beta: float = 1.5, raw: bool = False) -> np.ndarray:
    """Levy-stable steps of stability index ``beta`` (Mantegna), any ``size``.

    Parameters
    ----------
    rng : numpy.random.Generator
    size : int or tuple of int
        Output shape, e.g. ``(N, D)``.
    beta : float
        ``0 < beta <= 2``; ``beta = 2`` gives standard normal steps (the Gaussian limit).
    raw : bool
        Use Mantegna's formula even at ``beta = 2`` (steps of about 1e-8: only to
        demonstrate the degeneracy, e.g. in the ablation).

    Returns
    -------
    ndarray of shape ``size``
        Finite steps.
    """
    shape = (size,) if np.ndim(size) == 0 else tuple(size)
    return levy_sampler(beta, raw)(rng, shape)


@functools.lru_cache(maxsize=32)
def levy_sampler(beta: float, raw: bool = False) -> Callable[[np.random.Generator, tuple], np.ndarray]:
    """``sample(rng, shape)``: :func:`levy` with ``beta`` checked and ``sigma_u`` computed once
    (an optimizer draws a Levy matrix every iteration; the same numbers as :func:`levy`)."""
    b = check_beta(beta)
    if b == 2.0 and not raw:
        return lambda rng, shape: rng.standard_normal(shape)
    sigma, expo = mantegna_sigma(b, raw), -1.0 / b

    def sample(rng: np.random.Generator, shape: tuple) -> np.ndarray:
        u, v = rng.standard_normal((2,) + shape)  # one draw for both
        # |v|^(-1/beta) with |v| floored at 1e-300 (v == 0 has probability 0): at most
        # 1e300^(1/beta) times a normal draw, finite for beta >= 1; the clip keeps smaller betas finite
        np.abs(v, out=v)
        np.maximum(v, 1e-300, out=v)
        np.power(v, expo, out=v)
        u *= sigma
        u *= v
        if b < 1.0:
            np.clip(u, -1e300, 1e300, out=u)
        return u

    return sample
