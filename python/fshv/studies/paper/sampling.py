"""Sampling effects in the verdicts (MODEL.md §15): the control-amplitude claims for both
command holds and T_s = 10, 5, 2, 1 ms, a subsection of the report's many-seeds verdicts.

The u_c peaks that decide "lower control amplitude" are mostly the zero-order hold of
δ_cmd at T_s: every tick's step of δ_cmd meets the fast loop's high gain (MODEL.md §15).
Here the paper's control-amplitude claims (those of :data:`~fshv.studies.paper.CLAIMS` measured on
u_c alone: max |u_c| and rms u_c) are judged as in :mod:`fshv.studies.paper.statistics` —
per §4 case, proposed − standard on the same sea-phase draws (:func:`fshv.compare`,
bootstrap 95 % CI of the paired mean difference) — once per hold (``"zoh"``, ``"ramp"``)
and T_s in :data:`SLOW_DTS`, at the same T_f = :data:`FAST_DT` (m = T_s / T_f = 20, 10,
4, 2, even as MODEL.md §9 requires). Every row sees the same draws. What the ramp leaves
at every T_s is the controllers' difference; what moves with T_s under the hold is the
hold's.
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .cases import CASES, CLAIMS, Claim
from .result import Study
from .statistics import TITLE, judge_cases, paired_dicts

SUBTITLE = "### Sampling effects: the command hold and T_s (MODEL.md §15)"
#: The holds compared (``Simulator(command_hold=...)``).
HOLDS: Tuple[str, str] = ("zoh", "ramp")
#: The slow sample times T_s compared, s.
SLOW_DTS: Tuple[float, ...] = (0.01, 0.005, 0.002, 0.001)
#: The fast sample time T_f kept for every T_s (the default T_s / m), s.
FAST_DT = 0.0005


def amplitude_claims() -> Tuple[Claim, ...]:
    """The paper's control-amplitude claims: those measured on u_c alone.

    Returns
    -------
    tuple of Claim
        The claims of :data:`~fshv.studies.paper.CLAIMS` whose metrics are all max or rms u_c
        ("lower control amplitude", "less control energy").

    Examples
    --------
    >>> [c.key for c in amplitude_claims()]
    ['amplitude', 'energy']
    """
    return tuple(
        c for c in CLAIMS if all(m.startswith(("max_u_c_", "rms_u_c_")) for m in c.metrics)
    )


def fast_substeps(slow_dt: float, fast_dt: float = FAST_DT) -> int:
    """m = T_s / T_f for a T_s at the given T_f (MODEL.md §9: an even integer ≥ 2).

    Parameters
    ----------
    slow_dt : float
        T_s, s.
    fast_dt : float, optional
        T_f, s.

    Returns
    -------
    int
        m.

    Raises
    ------
    ValueError
        When T_s / T_f is not an even integer ≥ 2 (to 1e-9).

    Examples
    --------
    >>> [fast_substeps(t) for t in SLOW_DTS]
    [20, 10, 4, 2]
    """
    ratio = slow_dt / fast_dt
    m = round(ratio)
    if not (math.isfinite(ratio) and abs(ratio - m) <= 1e-9 * max(1.0, ratio)) or m < 2 or m % 2:
        raise ValueError(
            f"invalid slow_dt = {slow_dt!r} s: T_s / T_f = {ratio:g} with T_f = {fast_dt:g} s "
            "must be an even integer >= 2 (MODEL.md §9)"
        )
    return m


def sampling_over_seeds(
    seeds: int,
    *,
    duration: float = 60.0,
    n_components: int = 50,
    seed: int = 0,
    workers: Optional[int] = None,
    holds: Sequence[str] = HOLDS,
    slow_dts: Sequence[float] = SLOW_DTS,
) -> Dict[str, Any]:
    """Judges the control-amplitude claims per case, hold and T_s over ``seeds`` draws.

    Parameters
    ----------
    seeds : int
        Draws of the wave phases per case and row (> 0), the same for every row.
    duration : float, optional
        Simulated time per run, s.
    n_components : int, optional
        Wave components.
    seed : int, optional
        Seeds the draws and the bootstrap.
    workers : int, optional
        Threads (as in :func:`~fshv.monte_carlo`).
    holds : sequence of str, optional
        Command holds (rows: every hold × every T_s).
    slow_dts : sequence of float, optional
        T_s, s, each at T_f = :data:`FAST_DT`.

    Returns
    -------
    dict
        ``seeds``, ``seed``, ``fast_dt``, ``claims`` (keys), ``rows`` (one dict per hold ×
        T_s: ``hold``, ``slow_dt``, ``fast_substeps``, ``comparisons`` {case key:
        Comparison}, ``verdicts`` {claim key: {case key: verdict}}, ``overall`` {claim
        key: verdict}), ``time_s``.

    Raises
    ------
    ValueError
        ``seeds`` not a positive integer, a T_s that is not an even multiple of T_f, or
        a draw argument out of range.
    """
    from .claims import paper_claims

    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"invalid sampling_seeds = {seeds!r}: must be an integer >= 1 (0 skips)")
    claims = amplitude_claims()
    t0 = time.perf_counter()
    rows = []
    for hold in holds:
        for slow_dt in slow_dts:
            m = fast_substeps(slow_dt)
            per_case = paper_claims(
                seeds,
                duration=duration,
                n_components=n_components,
                seed=seed,
                workers=workers,
                claims=claims,
                simulator_args=dict(slow_dt=slow_dt, fast_substeps=m, command_hold=hold),
            )
            row = {"hold": hold, "slow_dt": float(slow_dt), "fast_substeps": m}
            rows.append(row | judge_cases(per_case, claims))
    return {
        "seeds": seeds,
        "seed": seed,
        "fast_dt": FAST_DT,
        "claims": [c.key for c in claims],
        "rows": rows,
        "time_s": time.perf_counter() - t0,
    }


def _surface(metric: str) -> str:
    return {"r": "rudder", "a": "aileron"}.get(metric.rsplit("_", 1)[-1], metric)


def _cell(comparison: Any, claim: Claim, verdict: str) -> str:
    """``verdict: rudder +0.93 [+0.91, +0.95], aileron …`` (mean difference, 95 % CI)."""
    parts = []
    for m in claim.metrics:
        p = comparison.paired.get(m)
        if p is None or p.n == 0:
            parts.append(f"{_surface(m)} n = 0")
        else:
            parts.append(f"{_surface(m)} {p.mean_diff:+.3g} [{p.ci_low:+.3g}, {p.ci_high:+.3g}]")
    return f"{verdict}: " + ", ".join(parts)


def _row(st: Dict[str, Any], hold: str, slow_dt: float) -> Optional[Dict[str, Any]]:
    for r in st["rows"]:
        if r["hold"] == hold and r["slow_dt"] == slow_dt:
            return r
    return None


def _what_it_shows(st: Dict[str, Any], claim: Claim) -> str:
    """One sentence from the rows: the claim's overall verdict under each hold from the
    largest to the smallest T_s, and how much of each surface's mean difference at the
    largest T_s the ramp removes (the hold's part)."""
    rows = st["rows"]
    dts = sorted({r["slow_dt"] for r in rows}, reverse=True)
    holds = list(dict.fromkeys(r["hold"] for r in rows))
    said = []
    for hold in holds:
        vs = [(_row(st, hold, t) or {}).get("overall", {}).get(claim.key, "") for t in dts]
        if len(set(vs)) == 1:
            said.append(f"with `{hold}` it is “{vs[0]}” at every T_s")
        else:
            said.append(
                f"with `{hold}` it goes from “{vs[0]}” at {dts[0] * 1e3:g} ms to “{vs[-1]}” at "
                f"{dts[-1] * 1e3:g} ms"
            )
    sentence = f"“{claim.text}”: " + "; ".join(said)
    parts = []
    for metric in claim.metrics:
        mean = {}  # hold -> mean over the cases of the paired mean difference at dts[0]
        for hold in holds:
            r = _row(st, hold, dts[0]) or {"comparisons": {}}
            ds = [
                c.paired[metric].mean_diff
                for c in r["comparisons"].values()
                if metric in c.paired and c.paired[metric].n > 0
            ]
            if ds:
                mean[hold] = sum(ds) / len(ds)
        if not mean:
            continue
        said_m = ", ".join(f"{v:+.3g} with `{h}`" for h, v in mean.items())
        z, r_ = mean.get("zoh"), mean.get("ramp")
        if z is not None and r_ is not None and z > 0 and 0 <= r_ <= z:
            said_m += f" (the hold makes {1 - r_ / z:.0%} of it, the controllers the rest)"
        parts.append(f"{_surface(metric)}: {said_m}")
    if parts:
        sentence += (
            f". At T_s = {dts[0] * 1e3:g} ms the mean difference, averaged over the cases, is "
            + "; ".join(parts)
        )
    return sentence + "."


def sampling_section(study: Study) -> List[str]:
    """The subsection (markdown lines); empty when the study ran no sampling seeds.

    Parameters
    ----------
    study : Study
        What :func:`~fshv.studies.paper.reproduce` computed.

    Returns
    -------
    list of str
        The lines (under the many-seeds title, which they repeat when that section was
        skipped).
    """
    st = study.sampling
    if not st:
        return []
    L = [] if study.statistics else [TITLE, ""]
    L += [SUBTITLE, ""]
    L.append(
        "The control-amplitude claims (MODEL.md §15: the u_c peaks are mostly the zero-order "
        "hold of δ_cmd at T_s) judged as above, once per command hold (`zoh`: δ_cmd held over "
        "the tick, §9, the paper's; `ramp`: δ_cmd ramped from the previous tick's over the m "
        f"substeps) and T_s, at the same T_f = {st['fast_dt'] * 1e3:g} ms (m = T_s / T_f). "
        f"Each case over {st['seeds']} draws of the wave phases (seed {st['seed']}; the same "
        f"draws in every row, {study.duration:g} s runs). A cell is the case's verdict with "
        "the mean difference proposed − standard of each surface's metric and its bootstrap "
        "95 % CI (lower is better). What the ramp leaves at every T_s is the controllers' "
        f"difference; what changes with T_s under the hold is the hold's. Computed in "
        f"{st['time_s']:.1f} s."
    )
    L.append("")
    claims = [c for c in amplitude_claims() if c.key in st["claims"]]
    for claim in claims:
        L.append(f"**{claim.text}** ({claim.measure}):")
        L.append("")
        L.append("| hold | T_s (ms) | m | " + " | ".join(c.key for c in CASES) + " | overall |")
        L.append("|---|---|---|" + "---|" * len(CASES) + "---|")
        for r in st["rows"]:
            cells = [
                _cell(r["comparisons"][c.key], claim, r["verdicts"][claim.key][c.key])
                for c in CASES
            ]
            L.append(
                f"| {r['hold']} | {r['slow_dt'] * 1e3:g} | {r['fast_substeps']} | "
                + " | ".join(cells)
                + f" | **{r['overall'][claim.key]}** |"
            )
        L.append("")
        L.append(_what_it_shows(st, claim))
        L.append("")
    return L


def sampling_dict(study: Study) -> Optional[Dict[str, Any]]:
    """The subsection's numbers for ``results.json`` (None without sampling seeds).

    Parameters
    ----------
    study : Study
        What :func:`~fshv.studies.paper.reproduce` computed.

    Returns
    -------
    dict or None
        ``seeds``, ``seed``, ``fast_dt``, ``claims``, ``time_s`` and per row ``hold``,
        ``slow_dt``, ``fast_substeps``, ``verdicts``, ``overall`` and per case the paired
        statistics of the compared metrics and the diverged flags.
    """
    st = study.sampling
    if not st:
        return None
    rows = [
        {k: r[k] for k in ("hold", "slow_dt", "fast_substeps", "verdicts", "overall")}
        | {"paired": paired_dicts(r["comparisons"])}
        for r in st["rows"]
    ]
    return {k: st[k] for k in ("seeds", "seed", "fast_dt", "claims", "time_s")} | {"rows": rows}


__all__ = [
    "sampling_over_seeds",
    "sampling_section",
    "sampling_dict",
    "amplitude_claims",
    "fast_substeps",
    "HOLDS",
    "SLOW_DTS",
    "FAST_DT",
    "SUBTITLE",
]
