r"""The linear models checked against the nonlinear simulator.

:func:`frequency_response` measures the loop broken at one servo input in the simulator
itself. The simulator has no input for an injection at u_c, but its servo disturbance
enters at the same point: δ̈ = −a2ᵖ δ̇ + b2ᵖ u_ctrl + d2 (MODEL.md §3, the core's
``Servo::accel``) is δ̈ = −a2ᵖ δ̇ + b2ᵖ (u_ctrl + d) with d2 = b2ᵖ d, and the controller
sees only δ, δ̇ (the DOB is driven by its own u_ctrl, not by u_p). So with
d2 = b2ᵖ d0 sin(ωt), u_p = u_ctrl + d, and from the fitted complex amplitudes

    L(jω) = −U_ctrl / (U_ctrl + D) = −U_ctrl / U_p,

the negative-feedback loop transfer of ``linearize(...)["loop_<surface>"]`` (its sign
convention is in ``fshv/analysis/_linear.py``). The fast log's u_c is the controller's
command at every substep, held for T_f by the simulator's zero-order hold: the sinusoid
is fitted to the samples by least squares (offset, drift, sin, cos over a whole number of
periods after a settling time), and the held signal's fundamental is that of the samples
times the hold's sinc(ωT_f/2)·e^{−jωT_f/2}, which the plant is what sees.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence

import numpy as np

from .._util.checks import finite, real
from ._linear import SURFACES, _control, _surface


def _fit_sine(t: np.ndarray, y: np.ndarray, omega: float) -> "tuple[complex, float]":
    """Complex amplitude X of y ≈ c0 + c1 (t − t̄) + Re(X e^{jωt}) (least squares), and
    the rms residual."""
    tau = t - t.mean()
    basis = np.column_stack([np.ones_like(t), tau, np.sin(omega * t), np.cos(omega * t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    resid = y - basis @ coef
    # a sin ωt + b cos ωt = Re((b − j a) e^{jωt})
    return complex(coef[3], -coef[2]), float(np.sqrt(np.mean(resid**2)))


def _real(name: str, v: Any, positive: bool = True) -> float:
    x = real(name, v)
    if not (math.isfinite(x) and (x > 0 if positive else x >= 0)):
        raise ValueError(f"invalid {name} = {x}: must be finite and {'>' if positive else '>='} 0")
    return x


@dataclass(frozen=True)
class MeasuredResponse:
    """A broken-loop frequency response measured in the simulator.

    ``omega`` (rad/s), ``response`` L(jω) (complex), ``gain`` |L|, ``phase_deg`` ∠L (deg,
    in (−180, 180]), ``fit_residual`` the rms misfit of the sinusoid relative to its
    amplitude (large when the loop is not linear at this amplitude), ``delta_amplitude``
    (rad) the deflection the injection caused, ``surface`` and ``amplitude`` d0.
    """

    surface: str
    amplitude: float
    omega: np.ndarray
    response: np.ndarray
    fit_residual: np.ndarray
    delta_amplitude: np.ndarray

    @property
    def gain(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.angle(self.response))

    def to_frd(self):
        """As a ``control.FrequencyResponseData`` (needs python-control)."""
        ct = _control()
        s = "r" if self.surface == "rudder" else "a"
        return ct.frd(
            self.response,
            self.omega,
            inputs=[f"u_in_{s}"],
            outputs=[f"u_ret_{s}"],
            name=f"measured_loop_{self.surface}",
        )


def frequency_response(
    simulator: Any,
    surface: str,
    frequencies: Sequence[float],
    *,
    amplitude: float = 0.01,
    settle_s: float = 1.0,
    periods: int = 10,
) -> MeasuredResponse:
    """Loop transfer at one servo input, measured in the nonlinear simulator.

    For each frequency ω, one run from straight running in calm water (course 0°) with
    d2 = b2ᵖ·amplitude·sin(ωt) on ``surface``, the fast log kept; L(jω) = −U_ctrl/U_p
    from a least-squares fit of the sinusoid (module docstring: why this is an injection
    at the servo input, and the sign).

    Parameters
    ----------
    simulator : Simulator
        Any configuration (gains with β > 0, perturbed plant, limits, ...).
    surface : {"rudder", "aileron"}
        Where the loop is broken; the other loop stays closed.
    frequencies : sequence of float
        ω, rad/s, each > 0 and below the fast loop's Nyquist frequency π/T_f.
    amplitude : float, optional
        d0, the injection in u_c's units (default 0.01).
    settle_s : float, optional
        Simulated time before the fit window (s, default 1).
    periods : int, optional
        Whole periods in the fit window (default 10).

    Returns
    -------
    MeasuredResponse

    Raises
    ------
    TypeError, ValueError
        A bad argument, naming it; RuntimeError if a run diverged.
    """
    from ..simulator import Simulator

    if not isinstance(simulator, Simulator):
        raise TypeError(f"simulator must be a fshv.Simulator, got {type(simulator).__name__}")
    i = _surface(surface)
    d0 = _real("amplitude", amplitude)
    settle = _real("settle_s", settle_s, positive=False)
    if isinstance(periods, bool) or not isinstance(periods, numbers.Integral) or periods < 1:
        raise ValueError(f"invalid periods = {periods!r}: must be an integer >= 1")
    if isinstance(frequencies, (str, bytes)) or np.ndim(frequencies) != 1:
        raise TypeError(f"frequencies must be a sequence of numbers, got {frequencies!r}")
    omegas = [_real(f"frequencies[{k}]", w) for k, w in enumerate(frequencies)]
    if not omegas:
        raise ValueError("frequencies must not be empty")
    tf = simulator.fast_dt
    nyq = math.pi / tf
    for k, w in enumerate(omegas):
        if w >= nyq:
            raise ValueError(
                f"invalid frequencies[{k}] = {w}: must be below π/T_f = {nyq:.4g} rad/s"
            )
    b2p = (simulator.plant_servo or simulator.servo).b2[i]
    resp, resid, damp = [], [], []
    for w in omegas:
        window = periods * 2.0 * math.pi / w
        amp = [0.0, 0.0]
        amp[i] = b2p * d0
        tr = simulator.run(
            0.0,
            settle + window + 2 * simulator.slow_dt,
            servo_disturbance={"bias": (0.0, 0.0), "amplitude": tuple(amp), "frequency": (w, w)},
            fast_log=True,
        )
        if tr.diverged:
            raise RuntimeError(
                f"the run at frequency {w:g} rad/s diverged at t = {tr.diverged_at:g} s: "
                f"{tr.diverged_reason}"
            )
        fl = tr.fast
        assert fl is not None
        t = fl.t
        n_win = int(round(window / tf))
        j0 = int(np.searchsorted(t, settle - 1e-12))
        sl = slice(j0, j0 + n_win)
        x_s, r = _fit_sine(t[sl], fl.u_c[sl, i], w)
        # the held signal's fundamental: the zero-order hold's sinc(ωT/2)·e^{−jωT/2}
        x_h = x_s * np.sinc(w * tf / (2 * math.pi)) * np.exp(-0.5j * w * tf)
        d = -1j * d0  # d0 sin ωt = Re(−j d0 e^{jωt})
        resp.append(-x_h / (x_h + d))
        resid.append(r / max(abs(x_s), 1e-300))
        damp.append(abs(_fit_sine(t[sl], fl.delta[sl, i], w)[0]))
    return MeasuredResponse(
        surface=SURFACES[i],
        amplitude=d0,
        omega=np.array(omegas),
        response=np.array(resp),
        fit_residual=np.array(resid),
        delta_amplitude=np.array(damp),
    )


def step_comparison(
    simulator: Any = None,
    course_deg: float = 1.0,
    duration: float = 30.0,
    *,
    model: str = "course",
    k1: Optional[float] = None,
    seed: int = 0,
) -> Dict[str, Any]:
    """A course change in the simulator next to the linear model's response.

    Parameters
    ----------
    simulator : Simulator, optional
        Default ``Simulator()``; calm water, no servo disturbance.
    course_deg : float, optional
        Commanded course change from 0°, deg (default 1).
    duration : float, optional
        Simulated time, s (default 30).
    model : {"course", "coupled"}, optional
        ``"course"``: the slow loop with an ideal servo behind the reference model;
        ``"coupled"``: the whole linear loop behind it.
    k1 : float, optional
        k1 held in the linear model (default ``gains.k1_0``).
    seed : int, optional
        Keys the simulated run's sensor noise (:meth:`Simulator.run`'s ``seed``; no
        effect without sensors).

    Returns
    -------
    dict
        ``t`` (s), ``yaw_sim``, ``yaw_lin``, ``roll_sim``, ``roll_lin`` (rad), and
        ``max_yaw_error_deg``, ``max_roll_error_deg``, ``yaw_error_rel`` (max yaw
        difference over the course change), ``roll_peak_sim_deg``, ``roll_peak_lin_deg``.

    Raises
    ------
    ImportError
        Without python-control. TypeError, ValueError: a bad argument, naming it.
    """
    from ..simulator import Simulator
    from ._linear import REFERENCE, linearize

    ct = _control()
    sim = Simulator() if simulator is None else simulator
    if model not in ("course", "coupled"):
        raise ValueError(f"invalid model = {model!r}: must be 'course' or 'coupled'")
    if isinstance(course_deg, bool) or not isinstance(course_deg, numbers.Real):
        raise TypeError(f"course_deg must be a real number, got {course_deg!r}")
    if course_deg == 0:
        raise ValueError("invalid course_deg = 0: the comparison needs a course change")
    _real("duration", duration)
    models = linearize(sim, k1)
    sys = models["course"]
    if model == "coupled":
        sys = ct.interconnect(
            [models["reference"], models["coupled"]],
            inputs=["psi_c"],
            outputs=["psi", "phi"],
            name="course_coupled",
        )
    assert set(REFERENCE) <= set(models["reference"].output_labels)
    course_deg, duration = finite("course_deg", course_deg, "deg"), real("duration", duration)
    tr = sim.run(course_deg, duration, seed=seed)
    if tr.diverged:
        raise RuntimeError(f"the simulated course change diverged at t = {tr.diverged_at:g} s")
    psi_c = math.radians(course_deg)
    res = ct.forced_response(sys, T=tr.t, U=np.full(len(tr.t), psi_c))
    y = np.asarray(res.outputs)
    yaw_lin, roll_lin = y[0], y[1]
    dy = np.abs(tr.yaw - yaw_lin)
    return {
        "t": tr.t,
        "yaw_sim": tr.yaw,
        "yaw_lin": yaw_lin,
        "roll_sim": tr.roll,
        "roll_lin": roll_lin,
        "course_deg": float(course_deg),
        "max_yaw_error_deg": float(np.degrees(dy.max())),
        "yaw_error_rel": float(dy.max() / abs(psi_c)),
        "max_roll_error_deg": float(np.degrees(np.abs(tr.roll - roll_lin).max())),
        "roll_peak_sim_deg": float(np.degrees(np.abs(tr.roll).max())),
        "roll_peak_lin_deg": float(np.degrees(np.abs(roll_lin).max())),
    }


__all__ = ["frequency_response", "MeasuredResponse", "step_comparison"]
