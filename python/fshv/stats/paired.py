"""Paired statistics of two controllers' per-run metrics on common draws (see
:mod:`fshv.stats.comparison`, which runs the batches): which way is better per metric, bootstrap
confidence intervals of the mean and median difference, the p-value, and the verdict of
a claimed direction."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import numpy as np

#: Which way is better, per metric name: first matching rule wins (exact name, then
#: prefix, then suffix). ``"lower"``: smaller is better; ``"abs"``: smaller magnitude is
#: better (the differences are of |value|); None: no direction (``frac_a_better`` NaN).
BETTER_RULES: Tuple[Tuple[str, str, Optional[str]], ...] = (
    ("exact", "final_heading_error_deg", "abs"),
    ("exact", "duration_s", None),
    ("exact", "diverged", "lower"),
    ("exact", "settling_time_s", "lower"),
    ("exact", "koyama_cost", "lower"),
    ("prefix", "rms_", "lower"),
    ("prefix", "max_", "lower"),
    ("prefix", "steady_", "lower"),
    ("suffix", "_cost", "lower"),
    ("prefix", "stop_fraction_", "lower"),  # saturation fractions of the flap limits
    ("prefix", "rate_limit_fraction_", "lower"),
    ("suffix", "_frac", "lower"),
)
#: Fewest non-zero differences for Wilcoxon's test; fewer use the exact sign test.
WILCOXON_MIN = 10
#: Bootstrap resamples by default.
N_BOOT = 9999
#: Verdict words.
HOLDS, DOES_NOT_HOLD, UNDECIDED = "holds", "does not hold", "undecided"


def better(metric: str) -> Optional[str]:
    """Which way ``metric`` is better, from :data:`BETTER_RULES`.

    Parameters
    ----------
    metric : str
        A metric name.

    Returns
    -------
    {"lower", "abs"} or None
        ``"lower"``: smaller is better; ``"abs"``: smaller magnitude; None: no direction.

    Examples
    --------
    >>> better("rms_roll_deg"), better("final_heading_error_deg"), better("duration_s")
    ('lower', 'abs', None)
    """
    for kind, text, way in BETTER_RULES:
        if (
            (kind == "exact" and metric == text)
            or (kind == "prefix" and metric.startswith(text))
            or (kind == "suffix" and metric.endswith(text))
        ):
            return way
    return None


def _scipy_stats():
    try:
        from scipy import stats
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("fshv.compare needs scipy: pip install scipy") from None
    return stats


def _bootstrap_ci(stats, d: np.ndarray, fn, method: str, n_boot: int, seed: int):
    if len(d) < 2:
        return math.nan, math.nan
    if np.ptp(d) == 0.0:  # every resample has the same statistic
        return float(d[0]), float(d[0])
    res = stats.bootstrap(
        (d,),
        fn,
        n_resamples=n_boot,
        vectorized=True,
        method=method,
        rng=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _p_value(stats, d: np.ndarray) -> float:
    nz = d[d != 0.0]
    if len(d) == 0:
        return math.nan
    if len(nz) == 0:
        return 1.0
    if len(nz) < WILCOXON_MIN:
        return float(stats.binomtest(int(np.sum(nz > 0)), len(nz), 0.5).pvalue)
    return float(stats.wilcoxon(nz, zero_method="wilcox").pvalue)


@dataclass(frozen=True)
class Paired:
    """The paired statistics of one metric (module docstring): differences are a − b."""

    metric: str
    better: Optional[str]
    n: int
    n_excluded: int
    mean_diff: float
    ci_low: float
    ci_high: float
    median_diff: float
    median_ci_low: float
    median_ci_high: float
    p_value: float
    frac_a_better: float
    frac_tied: float
    n_diverged_a: int
    n_diverged_b: int
    mean_a: float
    mean_b: float

    def verdict(self, claim: str = "a_better") -> str:
        """:func:`verdict` of this metric's mean-difference interval.

        Parameters
        ----------
        claim : {"a_better", "a_lower", "a_higher"}, optional
            The claimed direction; ``"a_better"`` uses :func:`better` of the metric.

        Returns
        -------
        str
            ``"holds"``, ``"does not hold"`` or ``"undecided"``.
        """
        return verdict(self.ci_low, self.ci_high, _direction(claim, self.metric))


def _direction(claim: str, metric: str) -> str:
    if claim == "a_better":
        way = better(metric)
        if way is None:
            raise ValueError(
                f"metric {metric!r} has no better direction (BETTER_RULES): claim 'a_lower' or 'a_higher'"
            )
        return "a_lower"
    if claim not in ("a_lower", "a_higher"):
        raise ValueError(f"invalid claim = {claim!r}: must be 'a_better', 'a_lower' or 'a_higher'")
    return claim


def verdict(ci_low: float, ci_high: float, claim: str = "a_lower") -> str:
    """A claim judged by the 95 % confidence interval of the mean difference a − b.

    Parameters
    ----------
    ci_low, ci_high : float
        The interval.
    claim : {"a_lower", "a_higher"}, optional
        The claimed sign of a − b.

    Returns
    -------
    str
        ``"holds"`` (the interval excludes 0 in the claimed direction), ``"does not
        hold"`` (it excludes 0 the other way) or ``"undecided"`` (it contains 0, or is NaN).

    Raises
    ------
    ValueError
        An unknown ``claim``.

    Examples
    --------
    >>> verdict(-0.3, -0.1), verdict(0.1, 0.3), verdict(-0.1, 0.2), verdict(0.1, 0.3, "a_higher")
    ('holds', 'does not hold', 'undecided', 'holds')
    """
    if claim not in ("a_lower", "a_higher"):
        raise ValueError(f"invalid claim = {claim!r}: must be 'a_lower' or 'a_higher'")
    if not (math.isfinite(ci_low) and math.isfinite(ci_high)):
        return UNDECIDED
    below, above = ci_high < 0.0, ci_low > 0.0
    if claim == "a_higher":
        below, above = above, below
    return HOLDS if below else DOES_NOT_HOLD if above else UNDECIDED


def combine(verdicts: Sequence[str]) -> str:
    """One verdict of a claim measured by several metrics (e.g. both surfaces): holds if
    every one holds, does not hold if any does not, else undecided.

    Parameters
    ----------
    verdicts : sequence of str
        Verdicts of :func:`verdict`.

    Returns
    -------
    str
        The combined verdict.
    """
    if verdicts and all(v == HOLDS for v in verdicts):
        return HOLDS
    return DOES_NOT_HOLD if DOES_NOT_HOLD in verdicts else UNDECIDED


def paired(
    metric: str,
    a: Any,
    b: Any,
    *,
    diverged_a: Any = None,
    diverged_b: Any = None,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> Paired:
    """The paired statistics (module docstring) of one metric's values on the same draws.

    Parameters
    ----------
    metric : str
        Its name (decides :func:`better`).
    a, b : array_like
        Per-draw values of the two controllers, same length.
    diverged_a, diverged_b : array_like of bool, optional
        Which runs diverged (default none).
    n_boot : int, optional
        Bootstrap resamples.
    seed : int, optional
        Seeds the bootstrap's generator.

    Returns
    -------
    Paired
        The statistics.

    Raises
    ------
    ValueError
        Different lengths, or ``n_boot`` < 100.
    """
    stats = _scipy_stats()
    va, vb = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if va.shape != vb.shape:
        raise ValueError(f"{metric}: a has {len(va)} values, b has {len(vb)}: they must pair up")
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 100:
        raise ValueError(f"invalid n_boot = {n_boot!r}: must be an integer >= 100")
    da = np.zeros(len(va), bool) if diverged_a is None else np.asarray(diverged_a, bool).ravel()
    db = np.zeros(len(vb), bool) if diverged_b is None else np.asarray(diverged_b, bool).ravel()
    if da.shape != va.shape or db.shape != vb.shape:
        raise ValueError(f"{metric}: the diverged flags must have one entry per draw")
    way = better(metric)
    if way == "abs":
        va, vb = np.abs(va), np.abs(vb)
    ok = np.isfinite(va) & np.isfinite(vb) & ~da & ~db
    d = va[ok] - vb[ok]
    lo, hi = _bootstrap_ci(stats, d, np.mean, "BCa", int(n_boot), seed)
    mlo, mhi = _bootstrap_ci(stats, d, np.median, "percentile", int(n_boot), seed)
    # who is better, per pair: divergence first, then the metric (NaN pairs unknown)
    full = np.where(ok, va - vb, np.nan)
    a_wins = (db & ~da) | (ok & (full < 0))
    b_wins = (da & ~db) | (ok & (full > 0))
    tied = (da & db) | (ok & (full == 0))
    known = int(np.sum(a_wins | b_wins | tied))
    frac_a = float(np.sum(a_wins)) / known if known and way is not None else math.nan
    frac_t = float(np.sum(tied)) / known if known and way is not None else math.nan
    return Paired(
        metric=metric,
        better=way,
        n=len(d),
        n_excluded=int(len(va) - len(d)),
        mean_diff=float(np.mean(d)) if len(d) else math.nan,
        ci_low=lo,
        ci_high=hi,
        median_diff=float(np.median(d)) if len(d) else math.nan,
        median_ci_low=mlo,
        median_ci_high=mhi,
        p_value=_p_value(stats, d),
        frac_a_better=frac_a,
        frac_tied=frac_t,
        n_diverged_a=int(np.sum(da)),
        n_diverged_b=int(np.sum(db)),
        mean_a=float(np.mean(va[ok])) if len(d) else math.nan,
        mean_b=float(np.mean(vb[ok])) if len(d) else math.nan,
    )


#: Columns of :meth:`Comparison.table`.
