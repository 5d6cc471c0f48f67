"""The design load of a turbulence condition: a Gumbel fit of the per-seed maxima.

Each seed of a condition is one realisation of the same stationary random process; the largest top
tension of each run is one draw of the distribution of the one-run maximum. As offshore mooring
practice does for the line tension of time-domain simulations (DNV-OS-E301 *Position mooring*,
Ch. 2 Sec. 2: the characteristic ULS tension is the most probable maximum, estimable from a Gumbel
fit of the maxima of independent realisations; DNV-RP-C205 on fitting sample maxima; API RP 2SK:
a statistical fit of the extremes of several simulations; Bai, *Marine Structural Design*, 2003,
ch. 3: the SNAME procedure, ten 3-hour maxima fitted by maximum likelihood, moments as the simpler
alternative. The standards' texts were not at hand: docs/cli.md says what is and is not checked
against them), that distribution is taken as a Gumbel (Type I largest) distribution,

    F(x) = exp(-exp(-(x - a) / b)),   location a (N), scale b > 0 (N),

fitted to the maxima. Its mode ``a`` is the **most probable maximum** (MPM) of one run, and its
p-quantile ``x_p = a - b ln(-ln p)`` (e.g. p = 0.9) a design value with a stated chance of not
being exceeded in one run of that length.

Two estimators (Gumbel 1958; Bury, *Statistical Distributions in Engineering*, 1999, ch. 15):

- :func:`fit_gumbel_mle`, **maximum likelihood** (the one the design load uses): the scale solves
  ``b = mean(x) - sum(x e^{-x/b}) / sum(e^{-x/b})`` (one root, bracketed, by Brent's method), then
  ``a = -b ln(mean(e^{-x/b}))``. Asymptotic standard errors (Fisher information):
  ``se(a) = b sqrt((1 + 6 (1 - gamma)^2 / pi^2) / n) = 1.0529 b / sqrt(n)``,
  ``se(b) = b sqrt(6 / (pi^2 n)) = 0.7797 b / sqrt(n)``.
- :func:`fit_gumbel_moments`, the **method of moments**: ``b = sqrt(6) s / pi`` (s the sample
  standard deviation, n - 1), ``a = mean(x) - gamma b``, gamma = 0.5772... (Euler's constant). Less
  efficient (se(b) = 1.049 b / sqrt(n) to first order) but closed-form; reported alongside.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .roots import brentq

__all__ = ["EULER_GAMMA", "GumbelFit", "fit_gumbel_mle", "fit_gumbel_moments", "gringorten_positions"]

EULER_GAMMA = 0.5772156649015329
"""Euler-Mascheroni constant: the mean of the standard Gumbel distribution."""

_GUMBEL_SKEWNESS = 12.0 * math.sqrt(6.0) * 1.2020569031595942 / math.pi**3  # 12 sqrt(6) zeta(3) / pi^3
_GUMBEL_KURTOSIS = 5.4  # not the excess: 3 + 12/5


@dataclass(frozen=True)
class GumbelFit:
    """A Gumbel (Type I largest) distribution fitted to ``n`` maxima by ``method``.

    ``location`` and ``scale`` carry the unit of the data (N for tensions).
    """

    location: float
    scale: float
    method: str  # "mle" or "moments"
    n: int

    @property
    def most_probable(self) -> float:
        """The mode: the most probable value of the maximum (MPM)."""
        return self.location

    def quantile(self, p: float) -> float:
        """The value not exceeded with probability ``p`` (0 < p < 1): ``a - b ln(-ln p)``."""
        if not 0.0 < p < 1.0:
            raise ValueError(f"p = {p!r}: expected a probability in (0, 1)")
        return self.location - self.scale * math.log(-math.log(p))

    def cdf(self, x: float | np.ndarray) -> float | np.ndarray:
        """Probability that the maximum is at most ``x``."""
        return np.exp(-np.exp(-(np.asarray(x, float) - self.location) / self.scale))

    def covariance(self) -> tuple[float, float, float]:
        """Asymptotic (large-n) variances of the estimates and their covariance:
        ``(var(location), var(scale), cov(location, scale))``, in the data's unit squared."""
        b2n = self.scale**2 / self.n
        if self.method == "mle":
            # inverse Fisher information of (a, b) per observation, times b^2 / n
            c = 6.0 / math.pi**2
            return b2n * (1.0 + c * (1.0 - EULER_GAMMA) ** 2), b2n * c, b2n * c * (1.0 - EULER_GAMMA)
        # moments: b = k s, a = mean - gamma b, k = sqrt(6)/pi; delta method on (mean, s) with the
        # Gumbel's own skewness and kurtosis (var s = sigma^2 (kurt - 1) / 4n, cov(mean, s) = mu3 / 2 sigma n)
        k = math.sqrt(6.0) / math.pi
        sigma2 = (math.pi**2 / 6.0) * self.scale**2
        var_mean = sigma2 / self.n
        var_s = sigma2 * (_GUMBEL_KURTOSIS - 1.0) / (4.0 * self.n)
        cov_mean_s = _GUMBEL_SKEWNESS * sigma2 / (2.0 * self.n)
        var_b = k**2 * var_s
        cov_mean_b = k * cov_mean_s
        var_a = var_mean + EULER_GAMMA**2 * var_b - 2.0 * EULER_GAMMA * cov_mean_b
        cov_ab = cov_mean_b - EULER_GAMMA * var_b
        return var_a, var_b, cov_ab

    def quantile_standard_error(self, p: float) -> float:
        """Asymptotic standard error of :meth:`quantile` (same unit as the data)."""
        var_a, var_b, cov_ab = self.covariance()
        y = -math.log(-math.log(p))
        return math.sqrt(max(var_a + y * y * var_b + 2.0 * y * cov_ab, 0.0))


def _sample(maxima: Sequence[float]) -> np.ndarray:
    x = np.asarray(maxima, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"a Gumbel fit needs at least 2 maxima, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ValueError("a Gumbel fit needs finite maxima")
    if float(np.ptp(x)) <= 1e-12 * max(1.0, float(np.max(np.abs(x)))):
        raise ValueError("the maxima are all equal: no spread to fit a Gumbel scale to")
    return x


def fit_gumbel_moments(maxima: Sequence[float]) -> GumbelFit:
    """Method of moments: ``scale = sqrt(6) s / pi``, ``location = mean - 0.5772 scale``."""
    x = _sample(maxima)
    scale = math.sqrt(6.0) * float(np.std(x, ddof=1)) / math.pi
    return GumbelFit(float(np.mean(x)) - EULER_GAMMA * scale, scale, "moments", int(x.size))


def fit_gumbel_mle(maxima: Sequence[float]) -> GumbelFit:
    """Maximum likelihood (the likelihood equations reduced to one equation in the scale)."""
    x = _sample(maxima)
    lowest = float(np.min(x))
    d = x - lowest  # shifted: the weights e^{-d/b} stay in (0, 1], no overflow
    mean_d = float(np.mean(d))

    def equation(b: float) -> float:
        w = np.exp(-d / b)
        return mean_d - float(np.dot(d, w) / np.sum(w)) - b

    # equation > 0 as b -> 0 (the weighted mean tends to the smallest, 0) and < 0 at b = mean(d)
    lo, hi = mean_d * 1e-6, mean_d
    while equation(lo) <= 0.0:  # pragma: no cover - a sample that extreme is not a set of maxima
        lo *= 1e-3
    scale = float(brentq(equation, lo, hi, xtol=1e-13 * mean_d, rtol=4 * np.finfo(float).eps, maxiter=200))
    location = lowest - scale * math.log(float(np.mean(np.exp(-d / scale))))
    return GumbelFit(location, scale, "mle", int(x.size))


def gringorten_positions(n: int) -> np.ndarray:
    """Plotting positions ``(i - 0.44) / (n + 0.12)``, i = 1..n, of sorted maxima on Gumbel paper
    (Gringorten 1963: nearly unbiased for the Gumbel distribution)."""
    i = np.arange(1, n + 1, dtype=float)
    return (i - 0.44) / (n + 0.12)
