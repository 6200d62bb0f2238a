"""The paper's claims judged over many sea seeds: the statistical section of ``report.md``.

The single-seed runs of :func:`~fshv.studies.paper.reproduce` are the paper's reproduction; this
section asks whether each claim survives the sea's randomness. Per §4 case (same Hs,
wave direction, course, plants and servo bias) both controllers run on the same
``seeds`` draws of the wave phases (common random numbers, :func:`fshv.compare`), and
each claim's metric is judged by the bootstrap 95 % CI of the paired difference
proposed − standard (:func:`fshv.stats.verdict`, lower is better): "holds" when the CI
lies below 0, "does not hold" when above, "undecided" when it contains 0. A claim
measured on both surfaces holds when both do (:func:`fshv.stats.combine`), and does not
hold when the proposed controller diverges significantly more often. A claim whose
metric the Monte Carlo does not compute (not in ``fshv.METRIC_NAMES``) is "not measured
(needs metric X)", never judged on a stand-in.
"""

from __future__ import annotations

import time
from typing import Any, Dict, List, Optional, Sequence

from ...simulator import METRIC_NAMES
from ...stats.comparison import DOES_NOT_HOLD, HOLDS, UNDECIDED
from ._format import fmt
from .cases import CASES, CLAIMS, Claim
from .result import Study

TITLE = "## Verdicts over many sea seeds"


def missing_metrics(claim: Claim) -> List[str]:
    """The claim's metrics that the Monte Carlo does not compute.

    Parameters
    ----------
    claim : Claim
        One of :data:`fshv.studies.paper.CLAIMS`.

    Returns
    -------
    list of str
        Names not in ``fshv.METRIC_NAMES`` (empty when the claim can be judged).

    Examples
    --------
    >>> from fshv.studies.paper import CLAIMS
    >>> missing_metrics(CLAIMS[2])
    []
    """
    return [m for m in claim.metrics if m not in METRIC_NAMES]


def claim_verdict(comparison: Any, claim: Claim) -> str:
    """One case's verdict of a claim (:meth:`fshv.Comparison.verdict`, proposed better).

    Parameters
    ----------
    comparison : Comparison
        Proposed (a) against standard (b) on the case's draws.
    claim : Claim
        The claim.

    Returns
    -------
    str
        ``"holds"``, ``"does not hold"``, ``"undecided"``, or ``"not measured (needs
        metric X)"``.
    """
    missing = missing_metrics(claim)
    if missing:
        return f"not measured (needs metric {', '.join(missing)})"
    return comparison.verdict(list(claim.metrics))


def overall_verdict(verdicts: Sequence[str]) -> str:
    """A claim's verdict over the cases.

    Parameters
    ----------
    verdicts : sequence of str
        :func:`claim_verdict` per case.

    Returns
    -------
    str
        The common verdict when every case agrees (including "not measured …"), else
        e.g. ``"holds in 2, does not hold in 1, undecided in 1 of 4 cases"``.

    Examples
    --------
    >>> overall_verdict(["holds"] * 4), overall_verdict(["holds", "undecided"])
    ('holds', 'holds in 1, undecided in 1 of 2 cases')
    """
    if len(set(verdicts)) == 1:
        return verdicts[0]
    parts = [
        f"{w} in {sum(v == w for v in verdicts)}"
        for w in (HOLDS, DOES_NOT_HOLD, UNDECIDED)
        if w in verdicts
    ]
    return ", ".join(parts) + f" of {len(verdicts)} cases"


def claims_over_seeds(
    seeds: int,
    *,
    duration: float = 60.0,
    n_components: int = 50,
    seed: int = 0,
    workers: Optional[int] = None,
) -> Dict[str, Any]:
    """Judges every claim per case over ``seeds`` sea-phase draws.

    Parameters
    ----------
    seeds : int
        Draws per case (> 0).
    duration : float, optional
        Simulated time per run, s.
    n_components : int, optional
        Wave components.
    seed : int, optional
        Seeds the draws and the bootstrap.
    workers : int, optional
        Threads (as in :func:`~fshv.monte_carlo`).

    Returns
    -------
    dict
        ``seeds``, ``seed``, ``comparisons`` ({case key: Comparison}), ``verdicts``
        ({claim key: {case key: verdict}}), ``overall`` ({claim key: verdict}),
        ``time_s``.

    Raises
    ------
    ValueError
        ``seeds`` not a positive integer, or a draw argument out of range.
    """
    from .claims import paper_claims

    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"invalid seeds = {seeds!r}: must be an integer >= 1 (0 skips)")
    t0 = time.perf_counter()
    per_case = paper_claims(
        seeds, duration=duration, n_components=n_components, seed=seed, workers=workers
    )
    return (
        {"seeds": seeds, "seed": seed}
        | judge_cases(per_case, CLAIMS)
        | {"time_s": time.perf_counter() - t0}
    )


def judge_cases(per_case: Dict[str, Dict[str, Any]], claims: Sequence[Claim]) -> Dict[str, Any]:
    """Each claim's verdict per case and over the cases.

    Parameters
    ----------
    per_case : dict
        :func:`fshv.studies.paper.paper_claims`'s result.
    claims : sequence of Claim
        The claims judged.

    Returns
    -------
    dict
        ``comparisons`` ({case key: Comparison}), ``verdicts`` ({claim key: {case key:
        verdict}}) by :func:`claim_verdict`, ``overall`` ({claim key: verdict}) by
        :func:`overall_verdict`.
    """
    comparisons = {k: v["comparison"] for k, v in per_case.items()}
    verdicts = {
        cl.key: {c.key: claim_verdict(comparisons[c.key], cl) for c in CASES} for cl in claims
    }
    return {
        "comparisons": comparisons,
        "verdicts": verdicts,
        "overall": {k: overall_verdict(list(v.values())) for k, v in verdicts.items()},
    }


def paired_dicts(comparisons: Dict[str, Any]) -> Dict[str, Dict[str, Any]]:
    """Per case, every compared metric's :class:`~fshv.stats.Paired` and the paired
    diverged flags as plain dicts (for ``results.json``).

    Parameters
    ----------
    comparisons : dict
        ``{case key: Comparison}``.

    Returns
    -------
    dict
        ``{case key: {metric or "diverged": dict of the Paired fields}}``.
    """
    from dataclasses import asdict

    return {
        k: {m: asdict(p) for m, p in c.paired.items()} | {"diverged": asdict(c.divergence)}
        for k, c in comparisons.items()
    }


def _num(x: float) -> str:

    return fmt(x)


def statistics_section(study: Study) -> List[str]:
    """The report's section (markdown lines); empty when the study ran no seeds.

    Parameters
    ----------
    study : Study
        What :func:`~fshv.studies.paper.reproduce` computed.

    Returns
    -------
    list of str
        The lines.
    """
    st = study.statistics
    if not st:
        return []
    n = st["seeds"]
    L = [TITLE, ""]
    L.append(
        f"Each case over {n} draws of the wave phases (seed {st['seed']}; Hs, wave direction, "
        f"course, plants and servo bias as above, {study.duration:g} s runs), both controllers on "
        "the same draws (`fshv.compare`). Differences are proposed − standard (lower is better); "
        "a claim holds when the bootstrap 95 % CI of the mean difference lies below 0, does not "
        "hold when it lies above, and is undecided otherwise; on both surfaces it holds when "
        "both do. Pairs with a diverged run are left out of n; a run that never settled counts "
        "as settling at the end of its run (a lower bound of its settling time). "
        f"Computed in {st['time_s']:.1f} s."
    )
    L.append("")
    L.append("| claim | " + " | ".join(c.key for c in CASES) + " | overall |")
    L.append("|---|" + "---|" * len(CASES) + "---|")
    for claim in CLAIMS:
        v = st["verdicts"][claim.key]
        L.append(
            f"| {claim.text} | "
            + " | ".join(v[c.key] for c in CASES)
            + f" | **{st['overall'][claim.key]}** |"
        )
    L.append("")
    L.append("| case | metric | n | mean diff | 95 % CI | verdict |")
    L.append("|---|---|---|---|---|---|")
    for case in CASES:
        comp = st["comparisons"][case.key]
        names = [m for cl in CLAIMS for m in cl.metrics if m in comp.paired]
        for m in dict.fromkeys(names):
            p = comp.paired[m]
            L.append(
                f"| {case.key} | `{m}` | {p.n} | {_num(p.mean_diff)} | "
                f"[{_num(p.ci_low)}, {_num(p.ci_high)}] | {p.verdict()} |"
            )
        d = comp.divergence
        L.append(
            f"| {case.key} | `diverged` | {d.n} | {_num(d.mean_diff)} | "
            f"[{_num(d.ci_low)}, {_num(d.ci_high)}] | {d.verdict('a_lower')} |"
        )
    L.append("")
    L.append(
        "(`diverged`: the paired 0/1 flags; when its CI lies above 0 the proposed controller "
        "diverges more often and none of its claims holds in that case.)"
    )
    L.append("")
    return L


def statistics_dict(study: Study) -> Optional[Dict[str, Any]]:
    """The section's numbers for ``results.json`` (None without seeds).

    Parameters
    ----------
    study : Study
        What :func:`~fshv.studies.paper.reproduce` computed.

    Returns
    -------
    dict or None
        ``seeds``, ``seed``, ``verdicts``, ``overall`` and per case the paired statistics
        of every compared metric.
    """
    st = study.statistics
    if not st:
        return None
    return {
        "seeds": st["seeds"],
        "seed": st["seed"],
        "verdicts": st["verdicts"],
        "overall": st["overall"],
        "paired": paired_dicts(st["comparisons"]),
        "time_s": st["time_s"],
    }


__all__ = [
    "claims_over_seeds",
    "claim_verdict",
    "overall_verdict",
    "judge_cases",
    "paired_dicts",
    "missing_metrics",
    "statistics_section",
    "statistics_dict",
    "TITLE",
]
