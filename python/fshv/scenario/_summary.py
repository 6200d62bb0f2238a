"""A :class:`~fshv.Scenario` in words: the lines ``Scenario.summary`` joins."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, List, Optional, Tuple

from ..model.params import Estimator, FlapLimits
from ..model.sensors import Sensors


def _deg(values: Any) -> str:
    """Radians as degrees, ``25/15`` for a pair."""
    items = values if isinstance(values, (tuple, list)) else (values,)
    return "/".join(f"{math.degrees(v):.4g}" for v in items)


def _num(values: Any) -> str:
    items = values if isinstance(values, (tuple, list)) else (values,)
    return "/".join(f"{v:g}" for v in items)


def _span(r: Tuple[float, float], unit: str = "") -> str:
    """A drawn (low, high) range, or its one value, and its unit (``°`` unspaced)."""
    unit = unit if unit in ("", "°") else f" {unit}"
    return (f"{r[0]:g}" if r[0] == r[1] else f"{r[0]:g}–{r[1]:g}") + unit


def _differs(plant: Optional[Any], model: Any) -> str:
    """``"= model"`` or the fields in which the plant differs from the model."""
    if plant is None:
        return "= model"
    fields = [
        f.name
        for f in dataclasses.fields(plant)
        if getattr(plant, f.name) != getattr(model, f.name)
    ]
    return "≠ model in " + ", ".join(fields)


def _limits(lim: Optional[FlapLimits]) -> str:
    if lim is None:
        return "none"
    parts = []
    if lim.delta_max is not None:
        parts.append(f"stops {_deg(lim.delta_max)}°")
    if lim.rate_max is not None:
        parts.append(f"rates {_deg(lim.rate_max)}°/s")
    typical = " (typical)" if lim == FlapLimits.typical() else ""
    return (", ".join(parts) or "no limit") + typical


def _sensors(s: Optional[Sensors]) -> str:
    if s is None:
        return "exact"
    if s.replace(faults={}) == Sensors.typical():
        text = "typical"
    else:
        kinds = [
            f"{k} on {', '.join(getattr(s, k))}"
            for k in ("noise", "bias", "quantum", "delay")
            if getattr(s, k)
        ]
        text = "; ".join(kinds) or "exact"
    if s.faults:
        text += f", faults on {', '.join(s.faults)}"
    return text


def _estimator(e: Optional[Estimator]) -> str:
    if e is None:
        return "none"
    text = f"τ_b {e.tau_b:g} s, σ_b {_num(e.sigma_b)} rad/s², gate {e.gate:g}"
    return text + (" (typical)" if e == Estimator.typical() else "")


def _disturbance(d: Any) -> str:
    if d is None:
        return "none"
    if isinstance(d, dict):
        return ", ".join(f"{k} {_num(v)}" for k, v in d.items()) + " (rad/s², rad/s)"
    return f"{_num(d)} rad/s²"


def _sea(sc: Any) -> str:
    s = sc.sea
    if s is None:
        return "calm water"
    text = (
        f"Hs {_span(s.hs, 'm')} towards {_span(s.direction_deg, '°')}, {s.spectrum}, "
        f"{s.n_components} components, "
    )
    if s.spreading is None:
        text += "long-crested"
    elif isinstance(s.spreading, str):
        text += f"{s.spreading} spreading"
    else:
        name, spread = s.spreading
        text += f"{name} spreading, s " + (
            _span(spread) if isinstance(spread, tuple) else f"{spread:g}"
        )
    w = s.swell
    if w is None:
        return text + ", no swell"
    where = "off the wind sea" if w.relative else "absolute"
    swell = f"Hs {_span(w.hs, 'm')}, Tp {_span(w.tp, 's')}, {_span(w.direction_deg, '°')}"
    return f"{text}; swell {swell} {where}"


def _uncertainty(sc: Any) -> str:
    u = sc.uncertainty
    if u is None:
        return "none (the plant as given)"
    text = f"vessel ±{u.vessel:g}, servo ±{u.servo:g} relative ({u.distribution})"
    if u.fields:
        text += ", " + ", ".join(f"{k} ±{v:g}" for k, v in u.fields.items())
    if u.servo_disturbance is not None:
        text += f", d2 bias ±{_num(u.servo_disturbance)} rad/s²"
    return text


def _or_none(value: Any, text: Callable[[Any], str]) -> str:
    return "none" if value is None else text(value)


def summary_lines(sc: Any) -> List[str]:
    """The lines of :meth:`Scenario.summary`."""
    head = f"scenario {sc.name or '(unnamed)'}" + (f": {sc.description}" if sc.description else "")
    turn = "none"
    if sc.reference_r_max is not None or sc.reference_a_max is not None:
        r = _or_none(sc.reference_r_max, lambda v: f"{_deg(v)}°/s")
        a = _or_none(sc.reference_a_max, lambda v: f"{_deg(v)}°/s²")
        turn = f"r_max {r}, a_max {a}"
    plant = [
        f"vessel {_differs(sc.plant_vessel, sc.vessel)}",
        f"servo {_differs(sc.plant_servo, sc.servo)}",
        f"flap limits {_limits(sc.plant_limits)}",
        f"sensors {_sensors(sc.sensors)}",
        f"servo disturbance {_disturbance(sc.servo_disturbance)}",
    ]
    controllers = [
        f"delta_max {_or_none(sc.delta_max, lambda v: _deg(v) + '°')}, "
        f"u_max {_or_none(sc.u_max, _num)}",
        f"estimator {_estimator(sc.estimator)}",
        f"reference ω {sc.reference_wn:g} rad/s, ζ {sc.reference_zeta:g}, turn limits {turn}",
    ]
    return [
        head,
        "  plant: " + "; ".join(plant),
        "  controllers: " + "; ".join(controllers),
        f"  sampling: T_s {sc.slow_dt:g} s, {sc.fast_substeps} substeps, "
        f"command hold {sc.command_hold}",
        f"  sea: {_sea(sc)}",
        f"  plant uncertainty: {_uncertainty(sc)}",
    ]
