"""The Pareto-front indicators of fshv.stats.pareto (issue 22): the exact hypervolume
against pymoo's and hand-computed volumes, non-dominance, set coverage, the knee, and the
paired bootstrap of the hypervolume difference."""

from __future__ import annotations

import numpy as np
import pytest

from fshv.stats import (
    HypervolumeDifference,
    coverage,
    hypervolume,
    hypervolume_difference_ci,
    knee,
    nondominated,
    reference_point,
)


def _random_front(rng, n, m):
    """Random points in [0, 1)^m: some dominated, some beyond the reference (0.9 each),
    a few repeated, and (every third) coordinates rounded so values tie."""
    f = rng.random((n, m))
    f[: n // 4] += 0.3  # beyond the reference in some objectives
    f = np.concatenate([f, f[: n // 10]])
    return np.round(f, 1) if n % 3 == 0 else f


@pytest.mark.parametrize("m", [2, 3, 4])
def test_hypervolume_equals_pymoos(m):
    HV = pytest.importorskip(
        "pymoo.indicators.hv", reason="pymoo (the test extra) gives the reference hypervolume"
    ).HV
    rng = np.random.default_rng(m)
    reference = np.full(m, 0.9)
    cases = 25 if m == 3 else 10
    for _ in range(cases):
        front = _random_front(rng, int(rng.integers(1, 120 if m < 4 else 30)), m)
        expected = HV(ref_point=reference)(front)
        assert hypervolume(front, reference) == pytest.approx(expected, rel=1e-12, abs=0)


def test_hypervolume_known_cases_exactly():
    # three unit-wide strips of heights 1, 2, 3
    assert hypervolume([[1, 3], [2, 2], [3, 1]], [4, 4]) == 6.0
    # dominated and repeated members add nothing
    assert hypervolume([[1, 3], [2, 2], [3, 1], [3, 3], [2, 2]], [4, 4]) == 6.0
    assert hypervolume([[1, 2, 3]], [4, 4, 4]) == 6.0  # one box 3 × 2 × 1
    # two boxes of 2·2·1 = 4 and 1·1·2 = 2 whose intersection is the unit box at (2, 2, 2)
    assert hypervolume([[1, 1, 2], [2, 2, 1]], [3, 3, 3]) == 5.0
    # a box and one the first contains: the first alone
    assert hypervolume([[0, 0, 0], [1, 1, 1]], [2, 2, 2]) == 8.0
    # four objectives: the two 4-D boxes 2·2·2·1 and 1·1·1·2, sharing 1·1·1·1
    assert hypervolume([[1, 1, 1, 2], [2, 2, 2, 1]], [3, 3, 3, 3]) == 9.0
    assert hypervolume([[2.0], [0.5]], [3.0]) == 2.5


def test_hypervolume_ignores_members_not_strictly_better_than_the_reference():
    # on the reference's boundary, beyond it in one objective, +inf: nothing
    assert hypervolume([[4, 1], [1, 5], [np.inf, 0]], [4, 4]) == 0.0
    assert hypervolume([[1, 3], [4, 0], [0, np.inf]], [4, 4]) == 3.0
    assert hypervolume(np.empty((0, 3)), [1, 1, 1]) == 0.0


def test_nondominated():
    points = [[1, 3], [2, 2], [2, 3], [3, 1], [2, 2], [0, 5], [3, 1]]
    mask = nondominated(points)
    assert mask.dtype == bool
    # (2, 3) is dominated by (2, 2); the repeats of (2, 2) and (3, 1) lose to the first
    assert mask.tolist() == [True, True, False, True, False, True, False]
    assert nondominated(np.empty((0, 2))).tolist() == []
    assert nondominated([[1.0, np.inf], [1.0, 2.0]]).tolist() == [False, True]
    # every non-dominated row's hypervolume is the front's
    rng = np.random.default_rng(3)
    f = rng.random((200, 3))
    assert hypervolume(f[nondominated(f)], [1, 1, 1]) == pytest.approx(
        hypervolume(f, [1, 1, 1]), rel=1e-13
    )
    assert not nondominated(f).all() and nondominated(f).any()


def test_coverage():
    a = [[1, 3], [3, 1]]
    b = [[2, 4], [2, 2], [4, 1]]
    assert coverage(a, b) == pytest.approx(2 / 3)  # (2, 4) and (4, 1); (2, 2) is not
    assert coverage(b, a) == 0.0
    assert coverage(a, a) == 1.0 and coverage(b, b) == 1.0  # weak dominance: equal covers
    incomparable_a, incomparable_b = [[1, 4], [2, 3]], [[3, 2], [4, 1]]
    assert coverage(incomparable_a, incomparable_b) == 0.0
    assert coverage(incomparable_b, incomparable_a) == 0.0
    assert coverage(np.empty((0, 2)), b) == 0.0
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(20):
        # coarse grids, so that ties (weak dominance) occur; against the definition
        x, y = rng.integers(0, 4, (8, 3)), rng.integers(0, 4, (5, 3))
        covered = [any(np.all(a <= b) for a in x) for b in y]
        assert coverage(x, y) == pytest.approx(np.mean(covered))
        seen.add(coverage(x, y))
    assert len(seen) > 2, "the draws should give several coverages"


def test_knee():
    front = [[0.0, 10.0], [4.0, 3.0], [10.0, 0.0]]
    assert knee(front) == 1
    # scaled over both fronts: the second objective spans 0..100, so the members are
    # nearly level on it and the first objective decides
    assert knee([[0.0, 10.0], [4.0, 3.0], [6.0, 0.0]], scale_with=[[[0.0, 100.0]]]) == 0
    assert knee([[0.0, 10.0], [4.0, 3.0], [6.0, 0.0]]) == 1
    # a tie (symmetric front) goes to the lowest index
    assert knee([[0.0, 1.0], [1.0, 0.0]]) == 0
    assert knee([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]]) == 0
    # an objective equal everywhere scales to 0: the other decides
    assert knee([[5.0, 3.0], [5.0, 1.0], [5.0, 2.0]]) == 1
    assert isinstance(knee([[1.0, 2.0]]), int)


def test_reference_point():
    a, b = [[1.0, 3.0], [2.0, 2.0]], [[4.0, 0.5]]
    np.testing.assert_array_equal(reference_point(a, b), [1.1 * 4.0, 1.1 * 3.0])
    np.testing.assert_array_equal(reference_point(a, b, factor=2), [8.0, 6.0])
    # worst -1: -1 + 0.1·1; worst 0 with range 3: 0 + 0.1·3; all 0: 0 + 0.1·1
    r = reference_point([[-2.0, 0.0, 0.0], [-1.0, -3.0, 0.0]])
    np.testing.assert_allclose(r, [-0.9, 0.3, 0.1], rtol=1e-14)
    # always strictly worse than every member: every member adds volume
    rng = np.random.default_rng(1)
    for shift in (-5.0, 0.0, 5.0):
        f = rng.normal(shift, 1.0, size=(20, 3))
        assert (f < reference_point(f)).all()


def test_bad_input_raises_naming_the_argument():
    with pytest.raises(ValueError, match=r"front = \[\[ 1., nan\]\]: contains NaN"):
        hypervolume([[1.0, np.nan]], [2, 2])
    with pytest.raises(ValueError, match=r"front = .*must be an \(n, m\) array, got shape \(2,\)"):
        hypervolume([1.0, 2.0], [2, 2])
    with pytest.raises(
        ValueError, match=r"reference = \[2., 2., 2.\]: has 3 objectives, expected 2"
    ):
        hypervolume([[1.0, 1.0]], [2, 2, 2])
    with pytest.raises(ValueError, match=r"reference = \[ 2., inf\]: must be finite"):
        hypervolume([[1.0, 1.0]], [2, np.inf])
    with pytest.raises(ValueError, match=r"reference = \[\[2., 2.\]\]"):
        hypervolume([[1.0, 1.0]], [[2, 2]])
    with pytest.raises(ValueError, match="front = .*-inf"):
        hypervolume([[1.0, -np.inf]], [2, 2])
    with pytest.raises(ValueError, match="front = 'ab'"):
        hypervolume("ab", [2, 2])
    with pytest.raises(ValueError, match="points = .*NaN"):
        nondominated([[np.nan, 1.0]])
    with pytest.raises(ValueError, match="at least one objective"):
        nondominated(np.empty((3, 0)))
    with pytest.raises(ValueError, match=r"b = \[\[1., 2., 3.\]\]: has 3 objectives, expected 2"):
        coverage([[1.0, 2.0]], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="b = .*needs at least one member"):
        coverage([[1.0, 2.0]], np.empty((0, 2)))
    with pytest.raises(ValueError, match="front = .*has no member"):
        knee(np.empty((0, 2)))
    with pytest.raises(ValueError, match=r"scale_with\[0\] = .*has 3 objectives"):
        knee([[1.0, 2.0]], scale_with=[[[1.0, 2.0, 3.0]]])
    with pytest.raises(ValueError, match="front = .*must be finite"):
        knee([[1.0, np.inf]])
    with pytest.raises(ValueError, match="factor = 1.0"):
        reference_point([[1.0, 2.0]], factor=1.0)
    with pytest.raises(ValueError, match=r"fronts\[1\] = .*has 3 objectives, expected 2"):
        reference_point([[1.0, 2.0]], [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="at least one front"):
        reference_point()
    with pytest.raises(ValueError, match="every front is empty"):
        reference_point(np.empty((0, 2)))


# the bootstrap of the hypervolume difference, on simulated per-draw values: a front of
# members on a curved surface, each draw scaling every objective by a lognormal factor
MEMBERS, OBJECTIVES = 12, 3


def _base(rng):
    d = rng.dirichlet(np.ones(OBJECTIVES), size=MEMBERS)
    return 0.2 + d / np.linalg.norm(d, axis=1, keepdims=True)


def _draws(rng, base, n_draws):
    return base[:, None, :] * rng.lognormal(0.0, 0.3, size=(MEMBERS, n_draws, OBJECTIVES))


def _p95(values):
    return np.percentile(values, 95, axis=1)


def test_the_same_front_on_other_draws_of_the_same_sea_is_no_different():
    rng = np.random.default_rng(7)
    base = _base(rng)
    a, b = _draws(rng, base, 150), _draws(rng, base, 150)  # disjoint draws
    ref = reference_point(_p95(a), _p95(b))
    r = hypervolume_difference_ci(a, b, ref, n_boot=500, seed=1)
    assert isinstance(r, HypervolumeDifference)
    assert r.ci_low < 0.0 < r.ci_high
    assert r.hypervolume_a == hypervolume(_p95(a), ref)
    assert r.estimate == r.hypervolume_a - r.hypervolume_b
    assert (r.n_boot, r.level, r.n_draws) == (500, 0.95, 150)
    assert r.ci_low <= r.mean <= r.ci_high


def test_a_clearly_better_front_excludes_zero():
    rng = np.random.default_rng(8)
    base = _base(rng)
    noise = rng.lognormal(0.0, 0.3, size=(MEMBERS, 150, OBJECTIVES))
    a = base[:, None, :] * noise
    b = a * 1.15  # every member 15 % worse on the same draws
    ref = reference_point(_p95(a), _p95(b))
    r = hypervolume_difference_ci(a, b, ref, n_boot=500)
    assert r.ci_low > 0.0 and r.estimate > 0.0
    flipped = hypervolume_difference_ci(b, a, ref, n_boot=500)
    assert flipped.ci_high < 0.0
    assert flipped.estimate == -r.estimate
    # the members may differ in number: half of A's against all of B
    assert hypervolume_difference_ci(a[::2], b, ref, n_boot=200).ci_low > 0.0


def test_the_bootstrap_is_deterministic_for_a_seed():
    rng = np.random.default_rng(9)
    base = _base(rng)
    a, b = _draws(rng, base, 60), _draws(rng, base * 0.95, 60)
    ref = reference_point(_p95(a), _p95(b))
    first = hypervolume_difference_ci(a, b, ref, n_boot=200, seed=3)
    assert first == hypervolume_difference_ci(a.copy(), b.copy(), ref, n_boot=200, seed=3)
    other = hypervolume_difference_ci(a, b, ref, n_boot=200, seed=4)
    assert other.estimate == first.estimate and other.ci_low != first.ci_low
    d = first.to_dict()
    assert d == {
        "estimate": first.estimate,
        "mean": first.mean,
        "ci_low": first.ci_low,
        "ci_high": first.ci_high,
        "hypervolume_a": first.hypervolume_a,
        "hypervolume_b": first.hypervolume_b,
        "n_boot": 200,
        "level": 0.95,
        "n_draws": 60,
    }
    # a wider level, a wider interval, from the same replicates
    wide = hypervolume_difference_ci(a, b, ref, n_boot=200, seed=3, level=0.99)
    assert wide.ci_low <= first.ci_low and wide.ci_high >= first.ci_high
    assert wide.mean == first.mean


def test_the_bootstrap_statistic_can_be_chosen():
    rng = np.random.default_rng(10)
    base = _base(rng)
    a, b = _draws(rng, base, 40), _draws(rng, base, 40)
    ref = reference_point(a.max(axis=1), b.max(axis=1))
    r = hypervolume_difference_ci(a, b, ref, statistic=np.mean, n_boot=100)
    assert r.hypervolume_a == hypervolume(a.mean(axis=1), ref)
    with pytest.raises(ValueError, match="statistic = .*not a finite \\(12, 3\\) array"):
        hypervolume_difference_ci(a, b, ref, statistic=lambda v, axis: v.sum(), n_boot=100)


def test_the_bootstrap_rejects_bad_input_naming_it():
    a = np.ones((3, 10, 2))
    ref = [2.0, 2.0]
    with pytest.raises(ValueError, match=r"values_a = .*\(members, draws, objectives\)"):
        hypervolume_difference_ci(np.ones((3, 10)), a, ref)
    with pytest.raises(ValueError, match="values_b = .*11 draws of 2 objectives, values_a 10 of 2"):
        hypervolume_difference_ci(a, np.ones((3, 11, 2)), ref)
    with pytest.raises(ValueError, match="values_b = .*must be finite"):
        hypervolume_difference_ci(a, np.full((3, 10, 2), np.inf), ref)
    with pytest.raises(ValueError, match="values_a = .*NaN"):
        hypervolume_difference_ci(np.full((3, 10, 2), np.nan), a, ref)
    with pytest.raises(ValueError, match="values_a = .*at least 2 draws"):
        hypervolume_difference_ci(a[:, :1], a[:, :1], ref)
    with pytest.raises(ValueError, match="values_a = .*has no member"):
        hypervolume_difference_ci(a[:0], a, ref)
    with pytest.raises(ValueError, match="reference = .*has 3 objectives, expected 2"):
        hypervolume_difference_ci(a, a, [2.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="n_boot = 50"):
        hypervolume_difference_ci(a, a, ref, n_boot=50)
    with pytest.raises(ValueError, match="n_boot = True"):
        hypervolume_difference_ci(a, a, ref, n_boot=True)
    with pytest.raises(ValueError, match="level = 95"):
        hypervolume_difference_ci(a, a, ref, level=95)
