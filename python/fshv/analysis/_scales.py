r"""Time-scale analysis of the two-time-scale controller (paper §3, Theorem 5).

:func:`time_scales` linearises the closed loop about straight running and compares the
fast (servo) and slow (vessel) time scales the singular-perturbation design relies on.
The controller model F̄, B̄ and its Jacobians come from the Rust core
(``fshv._core.slow_jacobian``); only the linear algebra is done here.

Derivation (continuous time, MODEL.md §4–5)
-------------------------------------------
Straight running: x_d = [0, ψ_d] constant, ψ̇_d = 0, no waves, no servo disturbance.
Deviation states ξ = [x̃1, x2, w] with x̃1 = [φ, ψ − ψ_d] = −e1, x2 = [p, r cos φ] and
w = u_int − (k1 + 1) e2(0) (the constant −(k1 + 1)e2(0) of eq. (43) is absorbed into the
integrator, which moves the equilibrium, not the poles). With k = k1 + 1 held at k1(0) + 1,

    e2 = −(x2 + α1 x̃1),   v = k e2 + w,   δ_cmd = B̄0⁻¹ v               (43)
    dx̃1/dt = x2
    dx2/dt = F̄_x1 x̃1 + F̄_x2 x2 + B̄ δ                                  (8), linearised
    dw/dt  = k α2 e2                                                    (43), β·sgn dropped

F̄_x1 = ∂F̄/∂x1, F̄_x2 = ∂F̄/∂x2 at φ = 0, x2 = 0 (F̄ does not depend on ψ; its nonlinear
terms K_rφφ φ² r, N_rrφ r φ r and sin φ·p·r vanish to first order). The slow loop takes
an ideal servo, δ = δ_cmd, so with the nominal plant B̄ δ = v and

    A_slow = [[0, I, 0], [F̄_x1 − kα1 I, F̄_x2 − k I, I], [−kα1α2 I, −kα2 I, 0]].

Without F̄ each axis has the characteristic polynomial s³ + k (s + α1)(s + α2), Hurwitz iff
k (α1 + α2) > α1 α2: the paper's α1 = 40, α2 = 28 need k1 > 15.5, and eq. (79) gives no
k1(0) (the preset takes 0). The sign term β·sgn(e2) is discontinuous and has no
linearisation; it is a relay whose describing-function gain 4β/(π|e2|) grows without bound
as e2 → 0, so near the equilibrium it adds chattering, not a pole. k1 adapts (eq. 44):
the poles are also given at k1 = k1_max, the most the gain can drift to.

The fast loop per surface i, with the DOB's estimate exact and the nominal servo (MODEL.md
§5 [fix]): δ̈ = (c1/ε²)(δ_cmd − δ) − (c2/ε) δ̇. In stretched time τ = t/ε and y = [δ − δ_cmd,
ε δ̇] it is dy/dτ = [[0, 1], [−c1, −c2]] y, so the fast poles are that matrix's eigenvalues
over ε. The servo's own a2, b2 cancel from it (the DOB design feeds a2 δ̇ forward and
divides by b2); they appear in ``servo_open_loop_poles`` (0 and −a2) and, when the plant
servo differs from the controller's, in the coupled poles.

Coupled linear loop: ξ, δ, δ̇ and the observer's f̂2 (12 states) with the actual ε,
u_c = b2⁻¹[(c1/ε²)(δ_cmd − δ) − (c2/ε)δ̇ + a2 δ̇ − f̂2], plant δ̈ = −a2ᵖ δ̇ + b2ᵖ u_c and
df̂2/dt = −l f̂2 + l(a2 − a2ᵖ) δ̇ + l(b2ᵖ − b2) u_c (eq. (24) with MODEL.md's fix). Its
eigenvalues are ``coupled_poles``; ``eps_critical`` is the largest ε below which that loop
stays Hurwitz (scanned on a log grid, then bisected), the exact linear answer to the
question Theorem 5 bounds.

ε* of Theorem 5 (eq. 78, Khalil Thm 11.3)
----------------------------------------
In the coordinates above the linearised system is in standard form: ẋ = A0 x + E z1,
ε ż = g with z = [δ, εδ̇], h(x) = [K x, 0], K = B̄0⁻¹[−kα1 I, −k I, I], E = [0; B̄; 0],
A0 + E K = A_slow. With quadratic Lyapunov functions V = xᵀPs x, W = yᵀPf y from
A_slowᵀPs + Ps A_slow = −I and A_fᵀPf + Pf A_f = −I (Q = I), every constant is computed:
ω1 = ω2 = 1 (ψ1 = |x|, ψ2 = |y|), β1 = 2‖Ps E S‖, β2 = 2‖Pf H A_slow‖,
γ = max(0, λmax(−sym(2 Pf H E S))), H = [K; 0], S = [I 0] (y1 = S y), and
ε* = ω1ω2 / (ω1γ + β1β2). This is a sufficient bound for the linearisation (local), not
for the nonlinear loop, and like every Lyapunov bound it is conservative: compare it with
``eps_critical``. It is None when A_slow is not Hurwitz (the theorem's premise fails).

``eps_star_paper`` evaluates (78) with the paper's own constants instead: β1 = β2 = 1 as
eq. (79) states, ω1 = min(α1 − ½, α2 − ½, 1) (Theorem 4's λ, dropping the ρ²/(4k1)
term: an overestimate of c), ω2 = λmin(Q) = 1 with Q = I (eq. 71 without its sign
slip), and γ = 0 since the paper gives none (γ ≥ 0, so this is the largest ε* (78) can
give). Its constants are chosen, not derived from this vessel, so it says little.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional

import numpy as np

from .. import _core
from .._util.checks import real
from ..model.params import Gains, Servo, Vessel

#: Below this min|fast| / max|slow| ratio the time scales are not well separated.
SEPARATION_WARN = 10.0


def _lyap(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """P with aᵀP + P a = −q (Kronecker solve; the matrices here are at most 6×6)."""
    n = a.shape[0]
    eye = np.eye(n)
    m = np.kron(eye, a.T) + np.kron(a.T, eye)
    p = np.linalg.solve(m, -q.reshape(-1, order="F")).reshape((n, n), order="F")
    return 0.5 * (p + p.T)


def _hurwitz(poles: np.ndarray) -> bool:
    return bool(np.all(np.real(poles) < 0.0))


def _sorted(poles: np.ndarray) -> np.ndarray:
    return poles[np.lexsort((np.imag(poles), -np.abs(poles)))][::-1]


#: The two controllers of MODEL.md §4–6, as ``Simulator(controller=...)`` names them.
CONTROLLERS = ("rise_dob", "state_feedback")


class _Linear:
    """The linearised slow loop's matrices for one gain set, vessel pair and controller.

    Slow states ξ: RISE [x̃1, x2, w] (6), baseline [x̃1, x2] (4). The reference
    r = [ψ_d, ψ̇_d, ψ̈_d] enters as δ_cmd = K ξ + K_r r and ξ̇ = A0 ξ + E δ + G_r r (with
    r = 0 this is the straight running of the module docstring).
    """

    def __init__(
        self,
        gains: Gains,
        vessel: Vessel,
        plant_vessel: Vessel,
        k1: float,
        controller: str = "rise_dob",
    ) -> None:
        nom = _core.slow_jacobian(vessel.to_dict())
        pl = _core.slow_jacobian(plant_vessel.to_dict())
        self.controller = controller
        self.b0_inv = np.linalg.inv(nom["b_bar"])
        self.b_plant = pl["b_bar"]
        i2, z2 = np.eye(2), np.zeros((2, 2))
        yaw = np.array([[0.0], [1.0]])  # x_d = [0, ψ_d]: the reference acts on the yaw axis
        plant_rows = np.hstack([pl["f_x1"], pl["f_x2"]])
        if controller == "rise_dob":
            k = k1 + 1.0
            a1, a2 = gains.alpha1, gains.alpha2
            # v = k e2 + w = [−kα1 I, −k I, I] ξ ; dw/dt = kα2 e2
            self.v_of_x = np.hstack([-k * a1 * i2, -k * i2, i2])
            self.k_gain = self.b0_inv @ self.v_of_x  # δ_cmd = K ξ
            self.a0 = np.block(
                [
                    [z2, i2, z2],
                    [pl["f_x1"], pl["f_x2"], z2],
                    [-k * a2 * a1 * i2, -k * a2 * i2, z2],
                ]
            )
            self.e = np.vstack([z2, self.b_plant, z2])  # ∂ξ̇/∂δ
            # e2 gains [0, α1 ψ_d + ψ̇_d] from the reference (eq. 38); v = k e2 + w, dw/dt = kα2 e2
            e2_r = yaw @ np.array([[a1, 1.0, 0.0]])
            self.k_ref = self.b0_inv @ (k * e2_r)
            self.g_ref = np.vstack([np.zeros((4, 3)), k * a2 * e2_r])
            self.states = ["phi", "psi", "p", "r", "u_int_phi", "u_int_psi"]
        elif controller == "state_feedback":
            # δ_cmd = B̄0⁻¹[ẍ_d − F̄0 + k_d(ẋ_d − x2) + k_p e1] (MODEL.md §6), F̄0 linearised
            kp, kd = gains.kp_sf, gains.kd_sf
            self.v_of_x = np.hstack([-nom["f_x1"] - kp * i2, -nom["f_x2"] - kd * i2])
            self.k_gain = self.b0_inv @ self.v_of_x
            self.a0 = np.vstack([np.hstack([z2, i2]), plant_rows])
            self.e = np.vstack([z2, self.b_plant])
            self.k_ref = self.b0_inv @ (yaw @ np.array([[kp, kd, 1.0]]))
            self.g_ref = np.zeros((4, 3))
            self.states = ["phi", "psi", "p", "r"]
        else:
            raise ValueError(
                f"invalid controller = {controller!r}: must be one of {', '.join(CONTROLLERS)}"
            )
        self.a_slow = self.a0 + self.e @ self.k_gain

    @property
    def n(self) -> int:
        """Number of slow states ξ."""
        return self.a0.shape[0]


def _loop_blocks(
    lin: _Linear, gains: Gains, servo: Servo, plant_servo: Servo, eps: float
) -> Dict[str, Any]:
    """The loop broken at both actuator inputs: states [ξ, δ (2), δ̇ (2), f̂2 (2, RISE only)],

        ẋ = A x + B_p u_p + B_r r,   u_ctrl = C_u x + D_ur r,

    u_p the plant servo's input, u_ctrl the fast controller's command (eq. 23), r the
    reference. Closing u_p = u_ctrl gives the coupled loop of :func:`_coupled_matrix`.
    With an injection d at the plant input, u_p = u_ctrl + d; the DOB sees it through δ̇.
    """
    ns, dob = lin.n, lin.controller == "rise_dob"
    n = ns + (6 if dob else 4)
    c1, c2 = np.diag(gains.c1), np.diag(gains.c2)
    a2n, b2n = np.diag(servo.a2), np.diag(servo.b2)
    a2p, b2p = np.diag(plant_servo.a2), np.diag(plant_servo.b2)
    b2n_inv = np.linalg.inv(b2n)
    d_, r_, f_ = slice(ns, ns + 2), slice(ns + 2, ns + 4), slice(ns + 4, ns + 6)
    # u_ctrl = b2⁻¹[(c1/ε²)(δ_cmd − δ) − (c2/ε)δ̇ + a2 δ̇ − f̂2], δ_cmd = K ξ + K_r r
    c_u = np.zeros((2, n))
    c_u[:, :ns] = b2n_inv @ (c1 / eps**2) @ lin.k_gain
    c_u[:, d_] = -b2n_inv @ (c1 / eps**2)
    c_u[:, r_] = b2n_inv @ (-c2 / eps + a2n)
    d_ur = b2n_inv @ (c1 / eps**2) @ lin.k_ref
    a = np.zeros((n, n))
    a[:ns, :ns] = lin.a0
    a[:ns, d_] = lin.e
    a[d_, r_] = np.eye(2)
    a[r_, r_] = -a2p
    b_p = np.zeros((n, 2))
    b_p[r_] = b2p
    b_r = np.zeros((n, 3))
    b_r[:ns] = lin.g_ref
    states = [*lin.states, "delta_r", "delta_a", "delta_rate_r", "delta_rate_a"]
    if dob:
        # df̂2/dt = −l f̂2 + l(a2 − a2ᵖ)δ̇ − l b2 u_ctrl + l b2ᵖ u_p  (eq. 24, MODEL.md §5)
        l = np.diag(gains.l)
        c_u[:, f_] = -b2n_inv
        a[f_, r_] = l @ (a2n - a2p)
        a[f_, f_] = -l
        a[f_] += -l @ b2n @ c_u
        b_p[f_] = l @ b2p
        b_r[f_] = -l @ b2n @ d_ur
        states += ["f2_hat_r", "f2_hat_a"]
    return {"a": a, "b_p": b_p, "b_r": b_r, "c_u": c_u, "d_ur": d_ur, "states": states}


def _slow_poles(gains: Gains, vessel: Vessel, k1: float, controller: str) -> np.ndarray:
    return _sorted(np.linalg.eigvals(_Linear(gains, vessel, vessel, k1, controller).a_slow))


def _fast_matrix(gains: Gains) -> np.ndarray:
    """Boundary layer dy/dτ = A_f y, y = [y1_R, y1_A, y2_R, y2_A]."""
    c1, c2 = np.diag(gains.c1), np.diag(gains.c2)
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-c1, -c2]])


def _coupled_matrix(
    lin: _Linear, gains: Gains, servo: Servo, plant_servo: Servo, eps: float
) -> np.ndarray:
    """12 states [ξ (6), δ (2), δ̇ (2), f̂2 (2)], controller servo ``servo``, plant ``plant_servo``.

    The baseline's (8 states, no observer) is its broken loop of :func:`_loop_blocks`, closed.
    """
    if lin.controller != "rise_dob":
        blk = _loop_blocks(lin, gains, servo, plant_servo, eps)
        return blk["a"] + blk["b_p"] @ blk["c_u"]
    c1, c2, l = np.diag(gains.c1), np.diag(gains.c2), np.diag(gains.l)
    a2n, b2n = np.diag(servo.a2), np.diag(servo.b2)
    a2p, b2p = np.diag(plant_servo.a2), np.diag(plant_servo.b2)
    b2n_inv = np.linalg.inv(b2n)
    # u_c = U_x ξ + U_d δ + U_r δ̇ + U_f f̂2
    u_x = b2n_inv @ (c1 / eps**2) @ lin.k_gain
    u_d = -b2n_inv @ (c1 / eps**2)
    u_r = b2n_inv @ (-c2 / eps + a2n)
    u_f = -b2n_inv
    u_row = np.hstack([u_x, u_d, u_r, u_f])  # 2 × 12
    a = np.zeros((12, 12))
    a[0:6, 0:6] = lin.a0
    a[0:6, 6:8] = lin.e
    a[6:8, 8:10] = np.eye(2)
    a[8:10, :] = b2p @ u_row
    a[8:10, 8:10] += -a2p
    a[10:12, :] = (l @ (b2p - b2n)) @ u_row
    a[10:12, 8:10] += l @ (a2n - a2p)
    a[10:12, 10:12] += -l
    return a


def _eps_critical(lin: _Linear, gains: Gains, servo: Servo, plant_servo: Servo) -> Optional[float]:
    """Largest ε such that the coupled loop is Hurwitz for every smaller ε on the grid."""

    def stable(e):
        return _hurwitz(np.linalg.eigvals(_coupled_matrix(lin, gains, servo, plant_servo, e)))

    grid = np.logspace(-5, 1, 121)
    if not stable(grid[0]):
        return None
    last = grid[0]
    for e in grid[1:]:
        if not stable(e):
            lo, hi = last, e
            for _ in range(50):
                mid = math.sqrt(lo * hi)
                lo, hi = (mid, hi) if stable(mid) else (lo, mid)
            return float(lo)
        last = e
    return math.inf


def _eps_star(lin: _Linear, gains: Gains) -> Dict[str, Any]:
    """Theorem 5's ε* for the linearisation, every constant computed (module docstring)."""
    slow = np.linalg.eigvals(lin.a_slow)
    if not _hurwitz(slow):
        return {
            "eps_star": None,
            "reason": "the linearised slow loop is not Hurwitz at this k1: Theorem 4's premise fails, "
            "so Theorem 5 gives no bound",
            "constants": None,
        }
    af = _fast_matrix(gains)
    ps = _lyap(lin.a_slow, np.eye(lin.n))
    pf = _lyap(af, np.eye(4))
    s = np.hstack([np.eye(2), np.zeros((2, 2))])
    h = np.vstack([lin.k_gain, np.zeros((2, lin.n))])
    beta1 = 2.0 * np.linalg.norm(ps @ lin.e @ s, 2)
    beta2 = 2.0 * np.linalg.norm(pf @ h @ lin.a_slow, 2)
    g = 2.0 * pf @ h @ lin.e @ s
    gamma = max(0.0, float(np.max(np.linalg.eigvalsh(-0.5 * (g + g.T)))))
    w1 = w2 = 1.0
    eps_star = w1 * w2 / (w1 * gamma + beta1 * beta2)
    return {
        "eps_star": float(eps_star),
        "reason": None,
        "constants": {
            "omega1": w1,
            "omega2": w2,
            "beta1": float(beta1),
            "beta2": float(beta2),
            "gamma": gamma,
            "d_star": float(beta1 / (beta1 + beta2)),
        },
    }


def _eps_star_paper(gains: Gains) -> Dict[str, float]:
    """(78) with the paper's constants: β1 = β2 = 1 (79), ω1 = Theorem 4's λ, ω2 = λmin(I), γ = 0."""
    w1 = min(gains.alpha1 - 0.5, gains.alpha2 - 0.5, 1.0)
    w2, b1, b2, gamma = 1.0, 1.0, 1.0, 0.0
    if w1 <= 0:
        return {
            "eps_star": None,
            "omega1": w1,
            "omega2": w2,
            "beta1": b1,
            "beta2": b2,
            "gamma": gamma,
        }  # type: ignore[dict-item]
    return {
        "eps_star": w1 * w2 / (w1 * gamma + b1 * b2),
        "omega1": w1,
        "omega2": w2,
        "beta1": b1,
        "beta2": b2,
        "gamma": gamma,
    }


def _param(obj: Any, cls: type, name: str, default: Any = None) -> Any:
    if obj is None:
        return default if default is not None else cls()
    if not isinstance(obj, cls):
        raise TypeError(f"{name} must be a fshv.{cls.__name__} or None, got {type(obj).__name__}")
    return obj


class _Setup:
    """The controller's and the plant's parameters of one analysis, from a Simulator or
    from parameter objects (never both)."""

    def __init__(
        self,
        simulator: Any = None,
        gains: Optional[Gains] = None,
        vessel: Optional[Vessel] = None,
        servo: Optional[Servo] = None,
        plant_vessel: Optional[Vessel] = None,
        plant_servo: Optional[Servo] = None,
        k1: Optional[float] = None,
        controller: Optional[str] = None,
    ) -> None:
        from ..simulator import Simulator

        self.simulator = simulator
        if simulator is not None:
            if not isinstance(simulator, Simulator):
                raise TypeError(
                    f"simulator must be a fshv.Simulator or None, got {type(simulator).__name__}"
                )
            given = [
                n
                for n, v in (
                    ("gains", gains),
                    ("vessel", vessel),
                    ("servo", servo),
                    ("plant_vessel", plant_vessel),
                    ("plant_servo", plant_servo),
                )
                if v is not None
            ]
            if given:
                raise TypeError(
                    f"pass either simulator= or {', '.join(given)}, not both: "
                    f"use simulator.replace({given[0]}=...)"
                )
            gains, vessel, servo = simulator.gains, simulator.vessel, simulator.servo
            plant_vessel, plant_servo = simulator.plant_vessel, simulator.plant_servo
            controller = simulator.controller if controller is None else controller
        self.gains: Gains = _param(gains, Gains, "gains")
        self.vessel: Vessel = _param(vessel, Vessel, "vessel")
        self.servo: Servo = _param(servo, Servo, "servo")
        self.plant_vessel: Vessel = _param(plant_vessel, Vessel, "plant_vessel", self.vessel)
        self.plant_servo: Servo = _param(plant_servo, Servo, "plant_servo", self.servo)
        controller = "rise_dob" if controller is None else controller
        if not isinstance(controller, str) or controller not in CONTROLLERS:
            raise ValueError(
                f"invalid controller = {controller!r}: must be one of {', '.join(CONTROLLERS)}"
            )
        self.controller = controller
        if k1 is None:
            self.k1 = self.gains.k1_0
        else:
            self.k1 = real("k1", k1)
            if not (math.isfinite(self.k1) and self.k1 >= 0.0):
                raise ValueError(f"invalid k1 = {self.k1}: must be finite and >= 0")

    def linear(self, plant: bool = True) -> _Linear:
        """The slow loop about straight running with the plant (or the nominal) vessel."""
        pv = self.plant_vessel if plant else self.vessel
        return _Linear(self.gains, self.vessel, pv, self.k1, self.controller)


def time_scales(
    gains: Optional[Gains] = None,
    vessel: Optional[Vessel] = None,
    servo: Optional[Servo] = None,
    *,
    k1: Optional[float] = None,
    plant_vessel: Optional[Vessel] = None,
    plant_servo: Optional[Servo] = None,
    simulator: Any = None,
) -> Dict[str, Any]:
    """Fast and slow time scales of the closed loop, linearised about straight running.

    Parameters
    ----------
    gains, vessel, servo : Gains, Vessel, Servo, optional
        The controller's (defaults: MODEL.md's).
    k1 : float, optional
        Overrides k1(0) for the slow loop (RISE only).
    plant_vessel, plant_servo : Vessel, Servo, optional
        The plant's (default: the controller's); they change only the coupled poles and
        ``eps_critical``.
    simulator : Simulator, optional
        Takes all of the above and the controller from it instead (then pass none of
        them). Its ``controller="state_feedback"`` analyses the baseline (MODEL.md §6):
        no observer, ``slow_poles`` (4) of feedback linearisation + PD, ``coupled_poles``
        (8), k1 and Theorem 4's ``eps_star_paper`` do not apply (None).

    Returns
    -------
    dict
        Poles in rad/s, complex arrays sorted by modulus:

        - ``fast_poles`` (4): eig([[0, 1], [−c1, −c2]])/ε, rudder then aileron;
        - ``observer_poles`` (2): −l; ``servo_open_loop_poles`` (4): 0 and −a2 per surface;
        - ``slow_poles`` (6): the RISE slow loop with k1 = k1(0) and an ideal servo;
          ``slow_stable``; ``slow_poles_k1_max`` and ``separation_k1_max`` at k1 = k1_max;
        - ``separation``: min |fast| / max |slow| (0 if the slow loop has a pole at 0);
        - ``coupled_poles`` (12), ``coupled_stable`` at the gains' ε; ``eps_critical`` (s):
          the ε below which the coupled linear loop is stable (None: never; inf: always);
        - ``eps``, ``eps_star`` (s or None), ``eps_star_reason``, ``eps_star_constants``
          (ω1, ω2, β1, β2, γ, d*), ``eps_star_paper`` and ``eps_star_paper_constants``;
        - ``warnings``: list of str (separation under
          :data:`SEPARATION_WARN`, slow loop not Hurwitz, ε above ε* or ``eps_critical``).

    Raises
    ------
    TypeError
        A parameter of the wrong type, or both ``simulator`` and parameter objects.
    ValueError
        A negative or non-finite ``k1``.

    Notes
    -----
    The derivation and every assumption are in this module's docstring (``fshv/analysis/_scales.py``).
    """
    setup = _Setup(simulator, gains, vessel, servo, plant_vessel, plant_servo, k1)
    gains, vessel, servo = setup.gains, setup.vessel, setup.servo
    plant_vessel, plant_servo, k1v = setup.plant_vessel, setup.plant_servo, setup.k1
    controller, rise = setup.controller, setup.controller == "rise_dob"

    fast = np.concatenate(
        [
            np.linalg.eigvals(np.array([[0.0, 1.0], [-gains.c1[i], -gains.c2[i]]])) / gains.eps
            for i in range(2)
        ]
    ).astype(complex)
    observer = -np.asarray(gains.l if rise else (), dtype=float).astype(complex)
    servo_ol = np.array([0.0, -servo.a2[0], 0.0, -servo.a2[1]], dtype=complex)

    lin = setup.linear(plant=False)
    slow = _sorted(np.linalg.eigvals(lin.a_slow))
    slow_max = _slow_poles(gains, vessel, gains.k1_max, controller) if rise else slow
    min_fast = float(np.min(np.abs(fast)))

    def sep(poles: np.ndarray) -> float:
        top = float(np.max(np.abs(poles)))
        return min_fast / top if top > 0 else math.inf

    lin_p = setup.linear()
    coupled = _sorted(
        np.linalg.eigvals(_coupled_matrix(lin_p, gains, servo, plant_servo, gains.eps))
    )
    eps_crit = _eps_critical(lin_p, gains, servo, plant_servo)
    star = _eps_star(lin, gains)
    paper: Dict[str, Any] = _eps_star_paper(gains) if rise else {"eps_star": None}

    out: Dict[str, Any] = {
        "k1": k1v if rise else None,
        "eps": gains.eps,
        "fast_poles": fast,
        "observer_poles": observer,
        "servo_open_loop_poles": servo_ol,
        "slow_poles": slow,
        "slow_stable": _hurwitz(slow),
        "separation": sep(slow),
        "slow_poles_k1_max": slow_max,
        "separation_k1_max": sep(slow_max),
        "coupled_poles": coupled,
        "coupled_stable": _hurwitz(coupled),
        "eps_critical": eps_crit,
        "eps_star": star["eps_star"],
        "eps_star_reason": star["reason"],
        "eps_star_constants": star["constants"],
        "eps_star_paper": paper["eps_star"],
        "eps_star_paper_constants": {k: v for k, v in paper.items() if k != "eps_star"},
    }
    warn: List[str] = []
    if out["separation"] < SEPARATION_WARN:
        warn.append(
            f"time scales poorly separated: min|fast| / max|slow| = {out['separation']:.3g} < {SEPARATION_WARN:g}"
            + (f" (k1 = {k1v:g})" if rise else "")
        )
    if rise and out["separation_k1_max"] < SEPARATION_WARN:
        warn.append(
            f"at k1 = k1_max = {gains.k1_max:g} the separation is {out['separation_k1_max']:.3g} < {SEPARATION_WARN:g}"
        )
    if not out["slow_stable"]:
        name = (
            f"RISE slow loop is unstable at k1 = {k1v:g}"
            if rise
            else "baseline slow loop is unstable"
        )
        warn.append(f"the linearised {name} (ideal servo)")
    if not out["coupled_stable"]:
        warn.append(
            f"the coupled linear loop (servo, {'DOB and ' if rise else ''}slow loop) is unstable at eps = {gains.eps:g} s"
        )
    if out["eps_star"] is not None and gains.eps >= out["eps_star"]:
        warn.append(
            f"eps = {gains.eps:g} s is not below Theorem 5's eps* = {out['eps_star']:.3g} s (a sufficient bound)"
        )
    if eps_crit is not None and gains.eps >= eps_crit:
        warn.append(
            f"eps = {gains.eps:g} s is above the coupled loop's stability limit {eps_crit:.3g} s"
        )
    out["warnings"] = warn
    return out


__all__ = ["time_scales", "SEPARATION_WARN", "CONTROLLERS"]
