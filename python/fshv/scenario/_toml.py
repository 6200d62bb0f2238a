"""A :class:`~fshv.Scenario` as TOML data: its tables, written and read (the keys and their
units: :mod:`._keys`)."""

from __future__ import annotations

import re
from typing import Any, Callable, Dict, List, Mapping, Tuple

from ..model.distributions import SeaDistribution, SwellDistribution, Uncertainty
from ..model.params import Estimator, FlapLimits, Servo, Vessel, WaveGeometry
from ..model.sensors import SENSOR_CHANNELS, Sensors
from ._keys import (
    FORMAT,
    PARAMETER_UNITS,
    ScenarioError,
    Table,
    checked,
    kind_of,
    plain,
    put,
)

_SENSOR_KINDS = ("noise", "bias", "quantum")


def _channel_unit(channel: str) -> str:
    """A sensor channel's unit: deg/s for the rates, deg for the angles."""
    return "deg_s" if "rate" in channel else "deg"


# --- parameter objects -----------------------------------------------------------------


def write_params(obj: Any) -> Dict[str, Any]:
    """A parameter object's fields with their units."""
    out: Dict[str, Any] = {}
    for name, value in obj.to_dict().items():
        put(out, name, PARAMETER_UNITS[type(obj)][name], value)
    return out


def read_params(t: Table, cls: type) -> Any:
    """A parameter object from its table, absent fields at their defaults."""
    units = PARAMETER_UNITS[cls]
    fields = {n: t.number(n, u, pair=True) for n, u in units.items()}
    t.done()
    try:
        return cls(**{k: v for k, v in fields.items() if v is not None})
    except (ValueError, TypeError) as e:
        # the object names its field in SI units: say which key of the file it was
        said = [k for n, k in t.keys.items() if re.search(rf"\.{n}\b", str(e))]
        where = f" (from {t.at(said[0])} = {t.data[said[0]]!r})" if said else ""
        raise ScenarioError(f"{t.source}: {t.where}: {e}{where}") from None


# --- sensors ---------------------------------------------------------------------------


def write_sensors(s: Sensors) -> Dict[str, Any]:
    """One table per channel that has anything: noise, bias, quantum, delay, faults."""
    out: Dict[str, Any] = {}
    for ch in SENSOR_CHANNELS:
        unit = _channel_unit(ch)
        t: Dict[str, Any] = {}
        for kind in _SENSOR_KINDS:
            put(t, kind, unit, getattr(s, kind).get(ch))
        if ch in s.delay:
            t["delay_samples"] = s.delay[ch]
        faults = []
        for f in s.faults.get(ch, ()):
            item: Dict[str, Any] = {"kind": f[0], "t0_s": f[1], "t1_s": f[2]}
            if len(f) > 3:
                put(item, "offset", unit, f[3])
            faults.append(item)
        if faults:
            t["faults"] = faults
        if t:
            out[ch] = t
    return out


def read_sensors(t: Table) -> Sensors:
    """:class:`Sensors` from its channels' tables."""
    kw: Dict[str, Dict[str, Any]] = {k: {} for k in (*_SENSOR_KINDS, "delay", "faults")}
    for ch in SENSOR_CHANNELS:
        c = t.table(ch)
        if c is None:
            continue
        unit = _channel_unit(ch)
        for kind in _SENSOR_KINDS:
            v = c.number(kind, unit)
            if v is not None:
                kw[kind][ch] = v
        delay = c.value("delay_samples", int)
        if delay is not None:
            kw["delay"][ch] = delay
        faults = c.raw("faults")
        if faults is not None:
            kw["faults"][ch] = _read_faults(c, faults, unit)
        c.done()
    t.done()
    return checked(t.source, t.where, lambda: Sensors(**kw))


def _read_faults(c: Table, items: Any, unit: str) -> List[tuple]:
    if not isinstance(items, list):
        raise c.error("faults", f"must be an array of tables, got {kind_of(items)}")
    out = []
    for i, item in enumerate(items):
        f = Table(item, c.at(f"faults[{i}]"), c.source)
        kind = f.value("kind", str)
        times = [f.number("t0", "s"), f.number("t1", "s")]
        offset = f.number("offset", unit)
        f.done()
        if kind is None or None in times:
            raise f.error("kind", "a fault is {kind, t0_s, t1_s} (a spike also its offset)")
        out.append((kind, *times) + (() if offset is None else (offset,)))
    return out


# --- the drawn sea and plant -------------------------------------------------------------


def _write_spreading(out: Dict[str, Any], spreading: Any) -> None:
    if spreading is None:
        return
    if isinstance(spreading, str):
        out["spreading"] = spreading
        return
    name, s = spreading
    out["spreading"] = name
    out["spreading_s"] = plain(s)


def _read_spreading(t: Table) -> Any:
    name = t.value("spreading", str)
    s = t.number("spreading_s", pair=True)
    if name is None:
        if s is not None:
            raise t.error("spreading_s", 'goes with spreading = "cos2s"')
        return None
    return name if s is None else (name, s)


def _range(value: Tuple[float, float]) -> Any:
    """A (low, high) range as written: one number when it is fixed."""
    return value[0] if value[0] == value[1] else list(value)


def write_sea(sea: SeaDistribution) -> Dict[str, Any]:
    """The ``[sea]`` table (``[sea.swell]`` in it)."""
    out: Dict[str, Any] = {
        "hs_m": _range(sea.hs),
        "direction_deg": _range(sea.direction_deg),
        "spectrum": sea.spectrum,
        "n_components": sea.n_components,
    }
    put(out, "tp", "s", sea.tp)
    put(out, "gamma", "", sea.gamma)
    out["scale_to_hs"] = sea.scale_to_hs
    _write_spreading(out, sea.spreading)
    w = sea.swell
    if w is not None:
        swell: Dict[str, Any] = {
            "hs_m": _range(w.hs),
            "tp_s": _range(w.tp),
            "direction_deg": _range(w.direction_deg),
            "relative": w.relative,
            "gamma": w.gamma,
            "n_components": w.n_components,
        }
        _write_spreading(swell, w.spreading)
        out["swell"] = swell
    return out


def _given(**kw: Any) -> Dict[str, Any]:
    return {k: v for k, v in kw.items() if v is not None}


def read_sea(t: Table) -> SeaDistribution:
    """:class:`SeaDistribution` from ``[sea]``."""
    kw = _given(
        hs=t.number("hs", "m", pair=True),
        direction_deg=t.number("direction_deg", pair=True),
        spectrum=t.value("spectrum", str),
        n_components=t.value("n_components", int),
        tp=t.number("tp", "s"),
        gamma=t.number("gamma"),
        scale_to_hs=t.value("scale_to_hs", bool),
        spreading=_read_spreading(t),
    )
    s = t.table("swell")
    if s is not None:
        swell = _given(
            hs=s.number("hs", "m", pair=True),
            tp=s.number("tp", "s", pair=True),
            direction_deg=s.number("direction_deg", pair=True),
            relative=s.value("relative", bool),
            gamma=s.number("gamma"),
            n_components=s.value("n_components", int),
            spreading=_read_spreading(s),
        )
        s.done()
        if "hs" not in swell or "tp" not in swell:
            raise s.error("hs_m", "a swell needs hs_m and tp_s")
        kw["swell"] = checked(s.source, s.where, lambda: SwellDistribution(**swell))
    t.done()
    return checked(t.source, t.where, lambda: SeaDistribution(**kw))


def write_uncertainty(u: Uncertainty) -> Dict[str, Any]:
    """The ``[uncertainty]`` table."""
    out: Dict[str, Any] = {"vessel": u.vessel, "servo": u.servo, "distribution": u.distribution}
    put(out, "servo_disturbance", "rad_s2", u.servo_disturbance)
    if u.fields:
        out["fields"] = dict(u.fields)
    return out


def read_uncertainty(t: Table) -> Uncertainty:
    """:class:`Uncertainty` from ``[uncertainty]``."""
    kw = _given(
        vessel=t.number("vessel"),
        servo=t.number("servo"),
        distribution=t.value("distribution", str),
        servo_disturbance=t.number("servo_disturbance", "rad_s2", pair=True),
    )
    f = t.table("fields")
    if f is not None:
        kw["fields"] = {k: f.number(k) for k in list(f.data)}
        f.done()
    t.done()
    return checked(t.source, t.where, lambda: Uncertainty(**kw))


#: The parts of a servo disturbance d2 (MODEL.md §3) and their units.
DISTURBANCE_UNITS = {"bias": "rad_s2", "amplitude": "rad_s2", "frequency": "rad_s"}


def write_disturbance(d: Any) -> Dict[str, Any]:
    """``[plant.servo_disturbance]``: the bias alone, or its parts."""
    parts = d if isinstance(d, Mapping) else {"bias": d}
    out: Dict[str, Any] = {}
    for name, unit in DISTURBANCE_UNITS.items():
        put(out, name, unit, parts.get(name))
    return out


def read_disturbance(t: Table) -> Any:
    """The servo disturbance of ``[plant.servo_disturbance]`` (its parts as a dict)."""
    parts = _given(**{n: t.number(n, u, pair=True) for n, u in DISTURBANCE_UNITS.items()})
    t.done()
    return parts


# --- the whole file ------------------------------------------------------------------


#: Where in the file each field the scenario checks as a whole is (its errors name the
#: field, :func:`build` the table and key).
FIELD_KEYS = {
    "slow_dt": "sampling.slow_dt_s",
    "fast_substeps": "sampling.fast_substeps",
    "command_hold": "sampling.command_hold",
    "reference_wn": "controllers.reference.wn_rad_s",
    "reference_zeta": "controllers.reference.zeta",
    "reference_r_max": "controllers.reference.r_max_deg_s",
    "reference_a_max": "controllers.reference.a_max_deg_s2",
    "delta_max": "controllers.delta_max_deg",
    "u_max": "controllers.u_max",
    "estimator": "controllers.estimator",
    "sensors": "plant.sensors",
    "servo_disturbance": "plant.servo_disturbance",
}
_FIELD = re.compile(r"\b(" + "|".join(sorted(FIELD_KEYS, key=len, reverse=True)) + r")\b")


def build(source: str, make: Callable[[], Any]) -> Any:
    """``make()``, the scenario of a file: an error as a :class:`ScenarioError` naming
    the file and the key of the field it is about."""
    try:
        return make()
    except (ValueError, TypeError) as e:
        m = _FIELD.search(str(e))
        raise ScenarioError(
            f"{source}: {FIELD_KEYS[m.group(1)] if m else 'scenario'}: {e}"
        ) from None


def to_data(sc: Any) -> Dict[str, Any]:
    """A scenario's TOML data: every table, optional parts only when set."""
    plant: Dict[str, Any] = {
        "vessel": write_params(sc.plant_vessel or sc.vessel),
        "servo": write_params(sc.plant_servo or sc.servo),
        "wave_geometry": write_params(sc.wave_geometry),
    }
    if sc.plant_limits is not None:
        plant["flap_limits"] = write_params(sc.plant_limits)
    if sc.sensors is not None:
        plant["sensors"] = write_sensors(sc.sensors)
    if sc.servo_disturbance is not None:
        plant["servo_disturbance"] = write_disturbance(sc.servo_disturbance)
    controllers: Dict[str, Any] = {}
    put(controllers, "delta_max", "deg", sc.delta_max)
    put(controllers, "u_max", "", sc.u_max)
    controllers["vessel"] = write_params(sc.vessel)
    controllers["servo"] = write_params(sc.servo)
    if sc.estimator is not None:
        controllers["estimator"] = write_params(sc.estimator)
    reference: Dict[str, Any] = {"wn_rad_s": sc.reference_wn, "zeta": sc.reference_zeta}
    put(reference, "r_max", "deg_s", sc.reference_r_max)
    put(reference, "a_max", "deg_s2", sc.reference_a_max)
    controllers["reference"] = reference
    data: Dict[str, Any] = {
        "scenario": {"format": FORMAT, "name": sc.name, "description": sc.description},
        "plant": plant,
        "controllers": controllers,
        "sampling": {
            "slow_dt_s": sc.slow_dt,
            "fast_substeps": sc.fast_substeps,
            "command_hold": sc.command_hold,
        },
    }
    if sc.sea is not None:
        data["sea"] = write_sea(sc.sea)
    if sc.uncertainty is not None:
        data["uncertainty"] = write_uncertainty(sc.uncertainty)
    return data


def _params(cls: type) -> Callable[[Table], Any]:
    return lambda t: read_params(t, cls)


def _read_parts(t: Table, parts: Any, kw: Dict[str, Any]) -> None:
    """Each of ``parts`` (table name, argument, reader) that ``t`` has, read into ``kw``."""
    for name, key, read in parts:
        sub = t.table(name)
        if sub is not None:
            kw[key] = read(sub)


def from_data(data: Any, source: str) -> Dict[str, Any]:
    """The :class:`~fshv.Scenario` arguments of TOML data (each table checked as read)."""
    top = Table(data, "", source)
    kw: Dict[str, Any] = {}
    head = top.table("scenario")
    if head is not None:
        fmt = head.value("format", int)
        if fmt not in (None, FORMAT):
            raise head.error("format", f"is {fmt}: this fshv reads format {FORMAT}")
        kw.update(_given(name=head.value("name", str), description=head.value("description", str)))
        head.done()
    plant = top.table("plant")
    if plant is not None:
        parts = (
            ("vessel", "plant_vessel", _params(Vessel)),
            ("servo", "plant_servo", _params(Servo)),
            ("wave_geometry", "wave_geometry", _params(WaveGeometry)),
            ("flap_limits", "plant_limits", _params(FlapLimits)),
            ("sensors", "sensors", read_sensors),
            ("servo_disturbance", "servo_disturbance", read_disturbance),
        )
        _read_parts(plant, parts, kw)
        plant.done()
    ctl = top.table("controllers")
    if ctl is not None:
        kw.update(
            _given(
                delta_max=ctl.number("delta_max", "deg", pair=True),
                u_max=ctl.number("u_max", pair=True),
            )
        )
        parts = (
            ("vessel", "vessel", _params(Vessel)),
            ("servo", "servo", _params(Servo)),
            ("estimator", "estimator", _params(Estimator)),
        )
        _read_parts(ctl, parts, kw)
        ref = ctl.table("reference")
        if ref is not None:
            kw.update(
                _given(
                    reference_wn=ref.number("wn", "rad_s"),
                    reference_zeta=ref.number("zeta"),
                    reference_r_max=ref.number("r_max", "deg_s"),
                    reference_a_max=ref.number("a_max", "deg_s2"),
                )
            )
            ref.done()
        ctl.done()
    sampling = top.table("sampling")
    if sampling is not None:
        kw.update(
            _given(
                slow_dt=sampling.number("slow_dt", "s"),
                fast_substeps=sampling.value("fast_substeps", int),
                command_hold=sampling.value("command_hold", str),
            )
        )
        sampling.done()
    _read_parts(
        top, (("sea", "sea", read_sea), ("uncertainty", "uncertainty", read_uncertainty)), kw
    )
    top.done()
    return kw


__all__ = ["to_data", "from_data", "build", "FIELD_KEYS"]
