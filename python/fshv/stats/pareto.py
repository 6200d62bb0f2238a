"""Pareto-front indicators for comparing two tuned fronts (the fair study, issue 22).

Every objective is minimised. A front is an ``(n, m)`` array: ``n`` members (e.g. the
tuned gain sets), ``m`` objectives (e.g. the 95th percentiles of the Koyama cost, the
roll and the flap effort over the draws).

- :func:`nondominated`: which rows no other row dominates;
- :func:`hypervolume`: the exact volume a front dominates up to a reference point, and
  :func:`reference_point`, one reference for several fronts;
- :func:`coverage`: Zitzler's C(A, B), the fraction of B that A weakly dominates;
- :func:`knee`: the member nearest the utopia point once the objectives are scaled;
- :func:`hypervolume_difference_ci`: the paired bootstrap interval of HV(A) − HV(B) over
  the draws both fronts were measured on (:class:`HypervolumeDifference`).

Only numpy: no optional library.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Callable, Dict, Iterator, Optional, Sequence

import numpy as np

#: The most booleans one broadcast comparison holds (``rows × columns × objectives``)
#: before the rows are split into blocks.
_BLOCK = 1 << 20


#: Bootstrap replicates of :func:`hypervolume_difference_ci` by default.
N_BOOT = 2000


def _show(x: Any) -> str:
    """``x`` for an error message, on one line: past a dozen numbers, its shape."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return repr(x)
    if a.size > 12:
        return f"an array of shape {a.shape}"
    return " ".join(np.array2string(a, separator=", ").split())


def _array(x: Any, name: str, ndim: int, what: str) -> np.ndarray:
    """``x`` as a float array of ``ndim`` dimensions without NaN, or ValueError."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name} = {x!r}: must be {what} of numbers") from None
    if a.ndim != ndim:
        raise ValueError(f"invalid {name} = {_show(x)}: must be {what}, got shape {a.shape}")
    if a.shape[-1] == 0:
        raise ValueError(f"invalid {name} = {_show(x)}: must have at least one objective")
    if np.isnan(a).any():
        raise ValueError(f"invalid {name} = {_show(x)}: contains NaN")
    return a


def _points(x: Any, name: str) -> np.ndarray:
    """An ``(n, m)`` array of objective vectors (``n`` may be 0; ±inf allowed)."""
    return _array(x, name, 2, "an (n, m) array")


def _finite(a: np.ndarray, x: Any, name: str) -> np.ndarray:
    if not np.isfinite(a).all():
        raise ValueError(f"invalid {name} = {_show(x)}: must be finite")
    return a


def _same_objectives(m: int, a: np.ndarray, x: Any, name: str) -> np.ndarray:
    if a.shape[-1] != m:
        raise ValueError(f"invalid {name} = {_show(x)}: has {a.shape[-1]} objectives, expected {m}")
    return a


def _reference(reference: Any, m: int) -> np.ndarray:
    r = _finite(_array(reference, "reference", 1, "a 1-D array"), reference, "reference")
    return _same_objectives(m, r, reference, "reference")


def _blocks(n_rows: int, n_cols: int, m: int) -> Iterator[slice]:
    """Row slices of at most :data:`_BLOCK` booleans in an ``(rows, n_cols, m)`` broadcast."""
    step = max(1, _BLOCK // max(1, n_cols * m))
    for start in range(0, n_rows, step):
        yield slice(start, min(n_rows, start + step))


def _nondominated(p: np.ndarray) -> np.ndarray:
    """:func:`nondominated` of a checked array: row i is out when some row j ≤ it in
    every objective and either < in one or an equal row earlier (j < i)."""
    n = len(p)
    keep = np.ones(n, dtype=bool)
    index = np.arange(n)
    for rows in _blocks(n, n, p.shape[1]):
        le = np.all(p[None, :, :] <= p[rows, None, :], axis=2)  # [i, j]: p[j] <= p[i]
        lt = np.any(p[None, :, :] < p[rows, None, :], axis=2)
        earlier = index[None, :] < index[rows, None]
        keep[rows] = ~np.any(le & (lt | earlier), axis=1)
    return keep


def nondominated(points: Any) -> np.ndarray:
    """Which rows of ``points`` no other row dominates (objectives minimised).

    Row ``q`` is dominated when some row ``p`` is ≤ it in every objective and < in at
    least one. Of equal rows, only the first is kept.

    Parameters
    ----------
    points : array_like, shape (n, m)
        Objective vectors, one a row (``n`` may be 0; ±inf is allowed).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True for the non-dominated rows.

    Raises
    ------
    ValueError
        ``points`` is not 2-D, has no objective, or holds NaN.

    Examples
    --------
    >>> nondominated([[1, 3], [2, 2], [2, 3], [3, 1], [2, 2]])
    array([ True,  True, False,  True, False])
    """
    return _nondominated(_points(points, "points"))


def _hv2(p: np.ndarray, r: np.ndarray) -> float:
    """2-D hypervolume of points all strictly below ``r`` (dominated ones allowed): sweep
    in the first objective, the strips' heights from the running minimum of the second."""
    order = np.lexsort((p[:, 1], p[:, 0]))
    x, y = p[order, 0], p[order, 1]
    widths = np.diff(np.append(x, r[0]))
    return float(np.sum(widths * (r[1] - np.minimum.accumulate(y))))


def _hv3(p: np.ndarray, r: np.ndarray) -> float:
    """3-D hypervolume of points all strictly below ``r``: slices between consecutive
    values of the third objective, each the exact 2-D sweep of the points below it
    (:func:`_hv2`, every slice at once on one order of the first objective). O(n²)."""
    n = len(p)
    by_z = np.argsort(p[:, 2], kind="stable")
    rank = np.empty(n, dtype=np.intp)
    rank[by_z] = np.arange(n)  # slice s holds the points of rank <= s
    heights = np.diff(np.append(p[by_z, 2], r[2]))
    order = np.lexsort((p[:, 1], p[:, 0]))
    y, rank = p[order, 1], rank[order]
    widths = np.diff(np.append(p[order, 0], r[0]))
    slices = np.flatnonzero(heights > 0)  # ties in z make empty slices
    total = 0.0
    for part in _blocks(len(slices), n, 1):
        s = slices[part]
        ys = np.where(rank[None, :] <= s[:, None], y[None, :], r[1])
        areas = np.sum(widths * (r[1] - np.minimum.accumulate(ys, axis=1)), axis=1)
        total += float(np.sum(heights[s] * areas))
    return total


def _hv(p: np.ndarray, r: np.ndarray) -> float:
    """The hypervolume of points all strictly below ``r``, exactly (up to rounding)."""
    m = p.shape[1]
    if len(p) == 0:
        return 0.0
    if m == 1:
        return float(r[0] - p[:, 0].min())
    if m == 2:
        return _hv2(p, r)
    if m == 3:
        return _hv3(p, r)
    # more objectives: slice along the last one (HSO), each slice one objective fewer
    p = p[_nondominated(p)]
    p = p[np.argsort(p[:, -1], kind="stable")]
    heights = np.diff(np.append(p[:, -1], r[-1]))
    total = 0.0
    for s in np.flatnonzero(heights > 0):
        below = p[: s + 1, :-1]
        total += float(heights[s]) * _hv(below[_nondominated(below)], r[:-1])
    return total


def hypervolume(front: Any, reference: Any) -> float:
    """The exact hypervolume a front dominates, bounded by a reference point.

    The volume of the union of the boxes ``[p, reference]`` over the members ``p``
    (objectives minimised). A member not strictly better than ``reference`` in every
    objective adds nothing; dominated and repeated members add nothing either.
    Exact, up to floating-point rounding: one objective is a minimum, two a sort and
    sweep (O(n log n)), three slices along the third objective each swept exactly in
    the other two (O(n²): fine for fronts of some thousand members), more objectives
    recursive slicing (HSO; for small fronts).

    Parameters
    ----------
    front : array_like, shape (n, m)
        The members' objective vectors (``n`` may be 0; +inf is allowed and adds
        nothing).
    reference : array_like, shape (m,)
        The reference point, finite (:func:`reference_point` for several fronts).

    Returns
    -------
    float
        The hypervolume, >= 0 (0 when no member is strictly better than the reference).

    Raises
    ------
    ValueError
        ``front`` is not 2-D, holds NaN or -inf; ``reference`` is not 1-D, not finite, or
        not of length m.

    Examples
    --------
    >>> hypervolume([[1, 3], [2, 2], [3, 1]], [4, 4])
    6.0
    >>> hypervolume([[1, 1, 2], [2, 2, 1]], [3, 3, 3])  # two boxes of 4 and 2, overlapping by 1
    5.0
    >>> hypervolume([[1, 5], [5, 1]], [4, 4])  # no member better than the reference everywhere
    0.0
    """
    p = _points(front, "front")
    if np.isneginf(p).any():
        raise ValueError(f"invalid front = {_show(front)}: contains -inf")
    r = _reference(reference, p.shape[1])
    return _hv(p[np.all(p < r, axis=1)], r)


def reference_point(*fronts: Any, factor: float = 1.1) -> np.ndarray:
    """One reference point for several fronts: each objective's worst value over all
    of them together, made worse by ``factor``.

    For an objective whose worst (largest) value ``w`` is positive the reference is
    ``factor * w``. For ``w`` ≤ 0 it is ``w + (factor - 1) * s`` with ``s = |w|``
    (``w`` < 0), else (``w`` = 0) ``s`` = the objective's range over the fronts, or 1 if
    that is 0 too. So the reference is always strictly worse than every member, and
    every member adds to :func:`hypervolume`.

    Parameters
    ----------
    *fronts : array_like, shape (n_i, m)
        One or more fronts with the same m objectives, finite, not all empty.
    factor : float, optional
        How much worse than the worst value, > 1.

    Returns
    -------
    numpy.ndarray, shape (m,)
        The reference point.

    Raises
    ------
    ValueError
        No front, no member, fronts of different m, non-finite values, or ``factor`` not
        a finite number > 1.

    Examples
    --------
    >>> reference_point([[1, 3], [2, 2]], [[4, 0.5]])
    array([4.4, 3.3])
    >>> reference_point([[-2.0, 0.0], [-1.0, -3.0]])  # worst -1 and 0
    array([-0.9,  0.3])
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, float, np.number)):
        raise ValueError(f"invalid factor = {factor!r}: must be a number > 1")
    if not (np.isfinite(factor) and factor > 1):
        raise ValueError(f"invalid factor = {factor!r}: must be a finite number > 1")
    if not fronts:
        raise ValueError("reference_point needs at least one front")
    names = [f"fronts[{i}]" for i in range(len(fronts))]
    arrays = [_finite(_points(f, n), f, n) for f, n in zip(fronts, names)]
    for a, f, n in zip(arrays, fronts, names):
        _same_objectives(arrays[0].shape[1], a, f, n)
    every = np.concatenate(arrays)
    if len(every) == 0:
        raise ValueError("invalid fronts: every front is empty")
    worst, best = every.max(axis=0), every.min(axis=0)
    span = np.where(worst != 0, np.abs(worst), np.where(worst > best, worst - best, 1.0))
    return np.where(worst > 0, factor * worst, worst + (factor - 1) * span)


def _weakly_covered(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each row of ``b``: is some row of ``a`` ≤ it in every objective?"""
    out = np.zeros(len(b), dtype=bool)
    for rows in _blocks(len(b), len(a), b.shape[1]):
        out[rows] = np.any(np.all(a[None, :, :] <= b[rows, None, :], axis=2), axis=1)
    return out


def coverage(a: Any, b: Any) -> float:
    """Zitzler's set coverage C(A, B): the fraction of B's members that some member of
    A weakly dominates (≤ in every objective).

    Not symmetric: C(A, B) = 1 and C(B, A) < 1 say A is better; both small say the
    fronts are incomparable. C(A, A) = 1.

    Parameters
    ----------
    a, b : array_like, shape (n_a, m) and (n_b, m)
        The two fronts (``a`` may be empty: 0; ±inf allowed).

    Returns
    -------
    float
        C(A, B), in [0, 1].

    Raises
    ------
    ValueError
        Either is not 2-D or holds NaN, ``b`` is empty, or they differ in m.

    Examples
    --------
    >>> a, b = [[1, 3], [3, 1]], [[2, 4], [2, 2], [4, 1]]
    >>> coverage(a, b), coverage(b, a)
    (0.6666666666666666, 0.0)
    """
    pa, pb = _points(a, "a"), _points(b, "b")
    _same_objectives(pa.shape[1], pb, b, "b")
    if len(pb) == 0:
        raise ValueError(f"invalid b = {_show(b)}: C(A, B) needs at least one member of B")
    return float(np.mean(_weakly_covered(pa, pb)))


def knee(front: Any, scale_with: Sequence[Any] = ()) -> int:
    """The knee of a front: the member nearest the utopia point, each objective scaled.

    Each objective is scaled to [0, 1] by its minimum and maximum over ``front`` and
    the fronts of ``scale_with`` together (an objective that is the same everywhere
    scales to 0); the utopia point is then the origin, and the knee is the member of
    smallest Euclidean distance to it, the lowest index of equal ones.

    Parameters
    ----------
    front : array_like, shape (n, m)
        The members, finite, at least one.
    scale_with : sequence of array_like, shape (n_i, m), optional
        Further fronts whose values share the scaling (to compare the knees of two
        fronts on one scale, pass each the other). Default: ``front`` alone.

    Returns
    -------
    int
        The knee's row index in ``front``.

    Raises
    ------
    ValueError
        ``front`` is empty, or a front is not 2-D, not finite, or of another m.

    Examples
    --------
    >>> front = [[0.0, 10.0], [4.0, 3.0], [10.0, 0.0]]
    >>> knee(front)
    1
    >>> knee(front, scale_with=[[[0.0, 40.0]]])  # the second objective now spans 0..40
    0
    """
    f = _finite(_points(front, "front"), front, "front")
    if len(f) == 0:
        raise ValueError(f"invalid front = {_show(front)}: has no member")
    every = [f]
    for i, s in enumerate(scale_with):
        name = f"scale_with[{i}]"
        every.append(_same_objectives(f.shape[1], _finite(_points(s, name), s, name), s, name))
    both = np.concatenate(every)
    low, span = both.min(axis=0), np.ptp(both, axis=0)
    scaled = (f - low) / np.where(span > 0, span, 1.0)
    return int(np.argmin(np.sqrt(np.sum(scaled**2, axis=1))))


def _percentile95(values: np.ndarray, axis: int) -> np.ndarray:
    return np.percentile(values, 95, axis=axis)


@dataclass(frozen=True)
class HypervolumeDifference:
    """The bootstrap of HV(A) − HV(B) (:func:`hypervolume_difference_ci`).

    ``estimate``: the difference of the fronts' hypervolumes ``hypervolume_a`` and
    ``hypervolume_b`` on all draws; ``mean``: the mean of the ``n_boot`` bootstrap
    replicates; ``ci_low``, ``ci_high``: their percentile interval of ``level``;
    ``n_draws``: the draws resampled. Positive: A dominates more.
    """

    estimate: float
    mean: float
    ci_low: float
    ci_high: float
    hypervolume_a: float
    hypervolume_b: float
    n_boot: int
    level: float
    n_draws: int

    @property
    def relative_to_b(self) -> float:
        """``estimate / hypervolume_b``: the difference as a fraction of B's hypervolume
        (NaN when B's is 0)."""
        return self.estimate / self.hypervolume_b if self.hypervolume_b > 0 else float("nan")

    def to_dict(self) -> Dict[str, Any]:
        """The fields by name.

        Returns
        -------
        dict
            ``{field: value}``, plain floats and ints.
        """
        return asdict(self)


def _draws(x: Any, name: str) -> np.ndarray:
    v = _finite(_array(x, name, 3, "a (members, draws, objectives) array"), x, name)
    if v.shape[0] == 0:
        raise ValueError(f"invalid {name} = {_show(x)}: has no member")
    return v


def _summarised(
    statistic: Callable[..., Any], values: np.ndarray, draws: np.ndarray, name: str
) -> np.ndarray:
    """The front of per-member statistics over the draws ``draws`` of ``values``."""
    front = np.asarray(statistic(values[:, draws, :], axis=1), dtype=float)
    expected = (values.shape[0], values.shape[2])
    if front.shape != expected or not np.isfinite(front).all():
        raise ValueError(
            f"invalid statistic = {statistic!r}: on {name} it gave {_show(front)}, not a "
            f"finite {expected} array (members, objectives)"
        )
    return front


def hypervolume_difference_ci(
    values_a: Any,
    values_b: Any,
    reference: Any,
    *,
    statistic: Optional[Callable[..., Any]] = None,
    n_boot: int = N_BOOT,
    level: float = 0.95,
    seed: Any = 0,
) -> HypervolumeDifference:
    """The paired bootstrap confidence interval of HV(A) − HV(B) over fresh draws.

    Both fronts' members were evaluated on the SAME draws (common random numbers):
    ``values_a[i, k]`` is member i of front A's objective vector in draw k. A member's
    objective vector is ``statistic`` over the draws (by default the 95th percentile,
    as the tuner scores), and a front's hypervolume is taken against the fixed
    ``reference``. Each bootstrap replicate draws the draw indices with replacement,
    the same indices for both fronts (paired), recomputes every member's statistic and
    both hypervolumes, and keeps the difference; the interval is the replicates'
    percentile interval. Deterministic for a ``seed``.

    Parameters
    ----------
    values_a, values_b : array_like, shape (members, draws, objectives)
        The per-draw objective values of each front's members, finite, on the same
        draws (the members may differ in number).
    reference : array_like, shape (objectives,)
        The reference point, fixed over the replicates (:func:`reference_point` of the
        fronts on all draws, say).
    statistic : callable, optional
        ``statistic(values, axis=1)`` reduces a (members, draws, objectives) array over
        the draws to (members, objectives). None: ``np.percentile(values, 95, axis=1)``.
    n_boot : int, optional
        Bootstrap replicates, >= 100.
    level : float, optional
        The interval's confidence level, in (0, 1).
    seed : int, optional
        Seeds the resampling (:func:`numpy.random.default_rng`).

    Returns
    -------
    HypervolumeDifference
        ``estimate`` (on all draws), ``mean`` (of the replicates), ``ci_low``,
        ``ci_high``, each front's hypervolume on all draws, ``n_boot``, ``level``,
        ``n_draws``. :func:`fshv.stats.verdict` ``(r.ci_low, r.ci_high, "a_higher")``
        judges "A dominates more".

    Raises
    ------
    ValueError
        A values array not 3-D, empty or not finite; the two with different numbers of
        draws (fewer than 2) or objectives; a bad ``reference``; a statistic that does
        not give finite (members, objectives) values; ``n_boot`` < 100; ``level``
        outside (0, 1).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> base = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]])[:, None, :]
    >>> noise = rng.lognormal(0.0, 0.2, size=(3, 200, 2))
    >>> a, b = base * noise * 0.8, base * noise  # A: the same members, 20 % lower
    >>> ref = reference_point(np.percentile(a, 95, axis=1), np.percentile(b, 95, axis=1))
    >>> r = hypervolume_difference_ci(a, b, ref, n_boot=200)
    >>> from fshv.stats import verdict
    >>> r.estimate > 0, r.ci_low > 0, verdict(r.ci_low, r.ci_high, "a_higher")
    (True, True, 'holds')
    """
    va, vb = _draws(values_a, "values_a"), _draws(values_b, "values_b")
    if vb.shape[1:] != va.shape[1:]:
        raise ValueError(
            f"invalid values_b = {_show(values_b)}: has {vb.shape[1]} draws of "
            f"{vb.shape[2]} objectives, values_a {va.shape[1]} of {va.shape[2]}: "
            "both fronts must be measured on the same draws"
        )
    n_draws = va.shape[1]
    if n_draws < 2:
        raise ValueError(f"invalid values_a = {_show(values_a)}: needs at least 2 draws")
    r = _reference(reference, va.shape[2])
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 100:
        raise ValueError(f"invalid n_boot = {n_boot!r}: must be an integer >= 100")
    if isinstance(level, bool) or not isinstance(level, (int, float, np.number)):
        raise ValueError(f"invalid level = {level!r}: must be a number in (0, 1)")
    if not 0 < level < 1:
        raise ValueError(f"invalid level = {level!r}: must be in (0, 1)")
    stat = _percentile95 if statistic is None else statistic

    def hv(values: np.ndarray, draws: np.ndarray, name: str) -> float:
        front = _summarised(stat, values, draws, name)
        return _hv(front[np.all(front < r, axis=1)], r)

    every = np.arange(n_draws)
    hv_a, hv_b = hv(va, every, "values_a"), hv(vb, every, "values_b")
    rng = np.random.default_rng(seed)
    replicates = np.empty(int(n_boot))
    for i in range(int(n_boot)):
        draws = rng.integers(0, n_draws, size=n_draws)
        replicates[i] = hv(va, draws, "values_a") - hv(vb, draws, "values_b")
    tail = (1.0 - float(level)) / 2.0
    low, high = np.quantile(replicates, [tail, 1.0 - tail])
    return HypervolumeDifference(
        estimate=hv_a - hv_b,
        mean=float(np.mean(replicates)),
        ci_low=float(low),
        ci_high=float(high),
        hypervolume_a=hv_a,
        hypervolume_b=hv_b,
        n_boot=int(n_boot),
        level=float(level),
        n_draws=int(n_draws),
    )
