"""The 10 classical benchmark functions of the paper's Section 4 (f1 sphere .. f10 Griewank).

Reference: Yao, X., Liu, Y., Lin, G. (1999). Evolutionary programming made faster.
IEEE Transactions on Evolutionary Computation 3(2), 82-102 (functions f1-f10 and their
bounds as used throughout the swarm-intelligence literature, and by the IBSO paper's
lost Table 1, reconstructed in ``IBSO-SPEC.md`` section 2).

Every function is vectorized: ``f(X)`` takes ``X`` of shape ``(S, D)`` and returns
``(S,)``.  All optima are ``f* = 0``.  f7 (quartic with noise) adds ``U[0, 1)``
noise to every evaluation; the noise comes from a Generator owned by the
:class:`BenchmarkProblem`, created from ``noise_seed`` (same seed, same noise
sequence), so runs on f7 are reproducible.  Its optimum 0 is the noise-free value
at the origin.

All ten optima sit at the origin, which is also the centre of every box, so an update that
is drawn to the origin or to the centre (STOA's ``S_A x`` term pulls to the origin) looks
better than it is.  :meth:`BenchmarkFunction.shifted_rotated` gives the same function with
its optimum moved to a random point ``o`` (every coordinate 10-40 % of the half-width away
from the centre) and the coordinates rotated, ``f(R (x - o) + x*)``, as COCO's bbob
functions are built (Hansen et al. 2009, Real-parameter black-box optimization
benchmarking 2009: noiseless functions definitions, INRIA RR-6829).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kernel.files import InputError, UnknownNameError
from planner.core.problem import Problem

__all__ = [
    "BenchmarkFunction",
    "BenchmarkProblem",
    "TransformedProblem",
    "random_rotation",
    "FUNCTIONS",
    "get_function",
    "function_names",
    "sphere",
    "schwefel222",
    "schwefel12",
    "schwefel221",
    "rosenbrock",
    "step",
    "quartic",
    "rastrigin",
    "ackley",
    "griewank",
]


def sphere(X: np.ndarray) -> np.ndarray:
    """f1: sum x_i^2."""
    return np.einsum("ij,ij->i", X, X)


def schwefel222(X: np.ndarray) -> np.ndarray:
    """f2 (Schwefel 2.22): sum |x_i| + prod |x_i|."""
    A = np.abs(X)
    return A.sum(axis=1) + A.prod(axis=1)


def schwefel12(X: np.ndarray) -> np.ndarray:
    """f3 (Schwefel 1.2): sum_i (sum_{j <= i} x_j)^2."""
    C = np.cumsum(X, axis=1)
    return np.einsum("ij,ij->i", C, C)


def schwefel221(X: np.ndarray) -> np.ndarray:
    """f4 (Schwefel 2.21): max |x_i|."""
    return np.abs(X).max(axis=1)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    """f5: sum 100 (x_{i+1} - x_i^2)^2 + (x_i - 1)^2; optimum at x = 1."""
    a, b = X[:, :-1], X[:, 1:]
    return (100.0 * (b - a * a) ** 2 + (a - 1.0) ** 2).sum(axis=1)


def step(X: np.ndarray) -> np.ndarray:
    """f6: sum floor(x_i + 0.5)^2; zero on the whole cube [-0.5, 0.5)^D."""
    Fl = np.floor(X + 0.5)
    return np.einsum("ij,ij->i", Fl, Fl)


def quartic(X: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
    """f7: sum i x_i^4 (+ U[0, 1) noise per evaluation when ``rng`` is given)."""
    i = np.arange(1, X.shape[1] + 1, dtype=float)
    F = (i * X**4).sum(axis=1)
    if rng is not None:
        F = F + rng.random(X.shape[0])
    return F


def rastrigin(X: np.ndarray) -> np.ndarray:
    """f8: sum x_i^2 - 10 cos(2 pi x_i) + 10."""
    return (X * X - 10.0 * np.cos(2.0 * np.pi * X) + 10.0).sum(axis=1)


def ackley(X: np.ndarray) -> np.ndarray:
    """f9: -20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos 2 pi x) + 20 + e."""
    d = X.shape[1]
    r = np.sqrt(np.einsum("ij,ij->i", X, X) / d)
    c = np.cos(2.0 * np.pi * X).sum(axis=1) / d
    # clamp the float round-off that makes f(0) = -4e-16 instead of 0
    return np.maximum(-20.0 * np.exp(-0.2 * r) - np.exp(c) + 20.0 + np.e, 0.0)


def griewank(X: np.ndarray) -> np.ndarray:
    """f10: sum x_i^2 / 4000 - prod cos(x_i / sqrt(i)) + 1."""
    i = np.sqrt(np.arange(1, X.shape[1] + 1, dtype=float))
    return np.maximum(np.einsum("ij,ij->i", X, X) / 4000.0 - np.cos(X / i).prod(axis=1) + 1.0, 0.0)


@dataclass(frozen=True)
class BenchmarkFunction:
    """One benchmark function with its box, optimum value and location.

    Attributes
    ----------
    name : str
        ``sphere``, ``schwefel222``, ...
    alias : str
        ``f1`` .. ``f10`` (the paper's numbering).
    func : callable
        ``func(X (S, D)) -> (S,)``; noisy functions take ``rng`` as a second argument.
    lower, upper : float
        The same bounds in every coordinate.
    optimum : float
        ``f*`` (0 for all ten).
    x_opt : float
        The optimum location, the same in every coordinate (0, or 1 for Rosenbrock).
    noisy : bool
        True for f7: every evaluation adds U[0, 1) noise.
    """

    name: str
    alias: str
    func: Callable
    lower: float
    upper: float
    optimum: float = 0.0
    x_opt: float = 0.0
    noisy: bool = False
    min_dim: int = 1

    def location(self, dim: int) -> np.ndarray:
        """Optimum location, shape ``(dim,)``."""
        return np.full(int(dim), self.x_opt)

    def __call__(self, X, rng: np.random.Generator | None = None) -> np.ndarray:
        """Vectorized value, ``X (S, D) -> (S,)`` (noise only for noisy functions given ``rng``)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            X = np.atleast_2d(X)
        return self.func(X, rng) if self.noisy else self.func(X)

    def problem(self, dim: int, noise_seed: int | np.random.SeedSequence | None = 0) -> BenchmarkProblem:
        """The function as a :class:`~planner.core.problem.Problem` in ``dim`` variables.

        Parameters
        ----------
        dim : int
        noise_seed : int, SeedSequence or None
            Seed of the noise stream of noisy functions (f7); ignored otherwise.
        """
        return BenchmarkProblem(self, dim, noise_seed)

    def shifted_rotated(self, dim: int, rng, noise_seed=0, rotate: bool = True) -> TransformedProblem:
        """The function with its optimum moved off the origin and the box centre, and rotated.

        Parameters
        ----------
        dim : int
        rng : int, Generator or SeedSequence
            Draws the optimum location and the rotation (one instance per seed).
        noise_seed : int, SeedSequence or None
            As in :meth:`problem`.
        rotate : bool
            False: shifted only.
        """
        return TransformedProblem(self, dim, rng, noise_seed, rotate)


def random_rotation(dim: int, rng: np.random.Generator) -> np.ndarray:
    """A uniformly random orthogonal matrix ``(dim, dim)`` with determinant +1 (Haar measure:
    QR of a Gaussian matrix with the signs of R's diagonal moved into Q)."""
    Q, R = np.linalg.qr(rng.standard_normal((dim, dim)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


class BenchmarkProblem(Problem):
    """A :class:`BenchmarkFunction` in ``dim`` variables; owns the noise Generator of f7."""

    def __init__(self, function: BenchmarkFunction, dim: int, noise_seed=0):
        if isinstance(dim, bool) or int(dim) != dim or dim < function.min_dim:
            raise InputError(f"{function.name}: dim must be an integer >= {function.min_dim}, got {dim!r}")
        dim = int(dim)
        super().__init__(
            np.full(dim, function.lower),
            np.full(dim, function.upper),
            name=function.name,
            optimum=function.optimum,
        )
        self.function = function
        self.noise_seed = noise_seed
        self.noise_rng = np.random.default_rng(noise_seed) if function.noisy else None

    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        return self.function(X, self.noise_rng)


class TransformedProblem(BenchmarkProblem):
    """``f(R (x - o) + x*)`` in the function's own box: the optimum ``f*`` sits at ``x = o``.

    ``o_i = c_i +- U(0.1, 0.4) h_i`` (centre ``c``, half-width ``h``, random sign), so the
    optimum is neither at the origin nor at the centre of the box and stays well inside it;
    ``R`` is :func:`random_rotation` (the identity when ``rotate`` is False).

    Attributes
    ----------
    x_opt : ndarray, shape (dim,)
        Where the optimum is.
    rotation : ndarray, shape (dim, dim)
    """

    def __init__(self, function: BenchmarkFunction, dim: int, rng, noise_seed=0, rotate: bool = True):
        super().__init__(function, dim, noise_seed)
        rng = np.random.default_rng(rng)
        centre, half = 0.5 * (self.lb + self.ub), 0.5 * self.width
        sign = np.where(rng.random(self.n_var) < 0.5, -1.0, 1.0)
        self.x_opt = centre + sign * rng.uniform(0.1, 0.4, self.n_var) * half
        self.rotation = random_rotation(self.n_var, rng) if rotate else np.eye(self.n_var)
        self._base_opt = function.location(self.n_var)
        self.name = f"{function.name}-{'shifted-rotated' if rotate else 'shifted'}"

    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        Z = (X - self.x_opt) @ self.rotation.T + self._base_opt
        return self.function(Z, self.noise_rng)


FUNCTIONS: tuple[BenchmarkFunction, ...] = (
    BenchmarkFunction("sphere", "f1", sphere, -100.0, 100.0),
    BenchmarkFunction("schwefel222", "f2", schwefel222, -10.0, 10.0),
    BenchmarkFunction("schwefel12", "f3", schwefel12, -100.0, 100.0),
    BenchmarkFunction("schwefel221", "f4", schwefel221, -100.0, 100.0),
    BenchmarkFunction("rosenbrock", "f5", rosenbrock, -30.0, 30.0, x_opt=1.0, min_dim=2),
    BenchmarkFunction("step", "f6", step, -100.0, 100.0),
    BenchmarkFunction("quartic", "f7", quartic, -1.28, 1.28, noisy=True),
    BenchmarkFunction("rastrigin", "f8", rastrigin, -5.12, 5.12),
    BenchmarkFunction("ackley", "f9", ackley, -32.0, 32.0),
    BenchmarkFunction("griewank", "f10", griewank, -600.0, 600.0),
)

_BY_NAME = {f.name: f for f in FUNCTIONS} | {f.alias: f for f in FUNCTIONS}


def function_names() -> list[str]:
    """The ten names in the paper's order (f1 .. f10)."""
    return [f.name for f in FUNCTIONS]


def get_function(name: str) -> BenchmarkFunction:
    """A benchmark function by name (``rastrigin``) or alias (``f8``), case-insensitive."""
    key = str(name).strip().lower()
    try:
        return _BY_NAME[key]
    except KeyError:
        raise UnknownNameError(
            f"unknown function {name!r}; known: {', '.join(f'{f.alias}={f.name}' for f in FUNCTIONS)}"
        ) from None
