r"""The slow estimator of MODEL.md §17 in the linear loop (``linearize`` with an estimator).

The filter is discrete at T_s; the rest of the linear loop is continuous
(``fshv/analysis/_linear.py`` leaves the controllers' sampling out). So the filter is
built exactly as the discrete system it is in steady state, and then given the
continuous equivalent its frequency response is exact for (Tustin, below).

The discrete filter at T_s (MODEL.md §17, steady state, every channel kept)
--------------------------------------------------------------------------
Inputs: the true slow states x_k = [φ, ψ, p, r] at t_k (the sensor delay is inside the
filter's model, so that the loop's plant stays as it was) and δ̂_k = δ(t_k) (the fast
loop's z1 at substep 0; in the continuous loop simply δ). Output: the estimate x̂_k of
[φ, ψ, p, r, b_p, b_r] handed to the slow controller. States: the kept prior x⁻ (6) of
tick k − d, the stored δ̂_{k−d} … δ̂_{k−1} (2d) and the sensors' delay line
x_{k−d} … x_{k−1} (4d, MODEL.md §13: y_k reads x_{k−d}). At each tick

    x⁺   = x⁻ + L∞ (y_k − H x⁻),   y_k = x_{k−d},  H = [I_4 0]
    x̂_k  = Φ^d x⁺ + Σ_{i=0}^{d−1} Φ^{d−1−i} Γ δ̂_{k−d+i}         (x⁺ itself for d = 0)
    x⁻  ← Φ x⁺ + Γ δ̂_{k−d},

L∞ = P∞Hᵀ(HP∞Hᵀ + R)⁻¹ from the core (``estimator_design``). Φ and Γ are the exact
linearisation of the filter's prediction (one classical RK4 step of T_s of the nominal
vessel + b, δ̂ held) about straight running: RK4 applied to ẋ = A_c x + B_c δ̂ is
x ← T4(hA_c) x + h S4(hA_c) B_c δ̂ with T4(M) = I + M + M²/2 + M³/6 + M⁴/24 and
S4(M) = I + M/2 + M²/6 + M³/24. (The core's covariance uses A_d = e^{A_c T_s}, which T4
equals to (|A_c| T_s)⁵/120 ≈ 1e−9 at the defaults; tested.) With an exact nominal plant
and no noise the estimate is the state (x̂_k = x_k, tested): the filter's error dynamics
Φ(I − L∞H) are then neither driven by δ nor seen in the loop; a plant that differs from
the nominal one, and the continuous δ the vessel really sees against the held δ̂ the
filter assumes, are what bring them into the loop.

Continuous equivalent: Tustin
-----------------------------
With z = (1 + sT_s/2)/(1 − sT_s/2) the continuous system has, at ω, exactly the discrete
filter's response at Ω = (2/T_s) atan(ωT_s/2) (≈ ω for ωT_s ≪ 2), maps the unit disc onto
the left half-plane (stable filter, stable model) and turns each tick of delay into
(1 − sT_s/2)/(1 + sT_s/2), the (1, 1) Padé approximant of e^{−sT_s}. The zero-order-hold
inverse (the matrix logarithm of the state matrix) does not exist here: the delay lines
have eigenvalues 0. What no continuous model can hold is the filter's periodicity in ω:
above the slow Nyquist frequency π/T_s the sampled loop aliases; Tustin compresses that
band into (0, π/T_s) of the filter. It is the same kind of approximation as the rest of
the continuous loop (whose slow controller has no hold).
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .. import _core

#: The estimate's components (MODEL.md §17), as the outputs of ``linearize(...)["estimator"]``.
ESTIMATE = ["phi_hat", "psi_hat", "p_hat", "r_hat", "b_p_hat", "b_r_hat"]
_X = ["phi", "psi", "p", "r"]


def continuous_jacobian(vessel: Any, tau_b: float) -> Tuple[np.ndarray, np.ndarray]:
    """A_c (6×6) and B_c (6×2) of the filter's model about straight running (MODEL.md §17):
    φ̇ = p, ψ̇ = r cos φ, ν̇ = F̄ + B̄ δ̂ + b, ḃ = −b/τ_b, F̄ and B̄ of the nominal vessel from
    ``fshv._core.slow_jacobian`` (as ``_scales.py``), x2 = [p, r cos φ] = [p, r] at φ = 0."""
    jac = _core.slow_jacobian(vessel.to_dict())
    a = np.zeros((6, 6))
    a[0, 2] = a[1, 3] = 1.0
    a[2:4, 0:2] = jac["f_x1"]
    a[2:4, 2:4] = jac["f_x2"]
    a[2:4, 4:6] = np.eye(2)
    a[4:6, 4:6] = -np.eye(2) / tau_b
    b = np.zeros((6, 2))
    b[2:4] = jac["b_bar"]
    return a, b


def rk4_step(a_c: np.ndarray, b_c: np.ndarray, ts: float) -> Tuple[np.ndarray, np.ndarray]:
    """Φ = T4(T_s A_c), Γ = T_s S4(T_s A_c) B_c: one RK4 step of ẋ = A_c x + B_c δ̂, δ̂ held."""
    m, eye = ts * a_c, np.eye(a_c.shape[0])
    m2 = m @ m
    m3 = m2 @ m
    phi = eye + m + m2 / 2 + m3 / 6 + m3 @ m / 24
    gam = ts * (eye + m / 2 + m2 / 6 + m3 / 24) @ b_c
    return phi, gam


def discrete_filter(simulator: Any) -> Dict[str, Any]:
    """The steady-state filter at T_s as (A, B, C, D) with inputs [φ, ψ, p, r, δ_R, δ_A]
    (true states, undelayed; δ̂) and outputs x̂ (module docstring), plus its states' names,
    Φ, Γ, the core's design and T_s."""
    design = simulator._core.estimator_design()
    d, ts = int(design["delay"]), float(simulator.slow_dt)
    phi, gam = rk4_step(*continuous_jacobian(simulator.vessel, simulator.estimator.tau_b), ts)
    l_inf = np.asarray(design["l_inf"], dtype=float)
    h = np.hstack([np.eye(4), np.zeros((4, 2))])
    n = 6 + 6 * d
    # columns of v = [state (n), input (6)]; slices into it
    xm = slice(0, 6)

    def hist(i: int) -> slice:  # δ̂_{k−d+i}, i = 0 … d−1
        return slice(6 + 2 * i, 8 + 2 * i)

    def line(i: int) -> slice:  # x_{k−d+i}
        return slice(6 + 2 * d + 4 * i, 10 + 2 * d + 4 * i)

    u_y, u_d = slice(n, n + 4), slice(n + 4, n + 6)

    def sel(rows: int, cols: slice) -> np.ndarray:
        e = np.zeros((rows, n + 6))
        e[:, cols] = np.eye(rows)
        return e

    y_meas = sel(4, line(0) if d else u_y)
    x_post = sel(6, xm) + l_inf @ (y_meas - h @ sel(6, xm))
    x_hat = np.linalg.matrix_power(phi, d) @ x_post
    for i in range(d):
        x_hat += np.linalg.matrix_power(phi, d - 1 - i) @ gam @ sel(2, hist(i))
    nxt = np.zeros((n, n + 6))
    nxt[xm] = phi @ x_post + gam @ sel(2, hist(0) if d else u_d)
    for i in range(d):
        nxt[hist(i)] = sel(2, hist(i + 1) if i + 1 < d else u_d)
        nxt[line(i)] = sel(4, line(i + 1) if i + 1 < d else u_y)
    states = [f"est_{s}" for s in ("phi", "psi", "p", "r", "b_p", "b_r")]
    for i in range(d):
        states += [f"est_delta_hat_{s}_{d - i}" for s in ("r", "a")]
    for i in range(d):
        states += [f"est_y_{s}_{d - i}" for s in _X]
    return {
        "a": nxt[:, :n],
        "b": nxt[:, n:],
        "c": x_hat[:, :n],
        "d": x_hat[:, n:],
        "states": states,
        "phi": phi,
        "gamma": gam,
        "design": design,
        "ts": ts,
    }


def tustin_d2c(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, ts: float
) -> Tuple[np.ndarray, ...]:
    """The continuous system whose transfer function at s is the discrete one's at
    z = (1 + s ts/2)/(1 − s ts/2): with w = 2/ts and N = (I + A)⁻¹ (I + A invertible, i.e.
    no discrete pole at −1), A_c = w N (A − I), B_c = 2w N² B, C_c = C, D_c = D − C N B.
    (From zI − A = (I + A)(sI − A_c)/(w − s) and w I − A_c = 2w N.)"""
    w = 2.0 / ts
    n_inv = np.linalg.inv(np.eye(a.shape[0]) + a)
    return w * n_inv @ (a - np.eye(a.shape[0])), 2 * w * n_inv @ n_inv @ b, c, d - c @ n_inv @ b


def models(simulator: Any, ct: Any) -> Dict[str, Any]:
    """``linearize``'s ``"estimator"`` (continuous, Tustin) and ``"estimator_discrete"``
    (dt = T_s) systems, [phi, psi, p, r, delta_r, delta_a] → ESTIMATE."""
    f = discrete_filter(simulator)
    names = dict(inputs=[*_X, "delta_r", "delta_a"], outputs=ESTIMATE, states=f["states"])
    disc = ct.ss(f["a"], f["b"], f["c"], f["d"], f["ts"], name="estimator_discrete", **names)
    cont = ct.ss(*tustin_d2c(f["a"], f["b"], f["c"], f["d"], f["ts"]), name="estimator", **names)
    return {"estimator": cont, "estimator_discrete": disc}


def _read_map(
    est: Any, ns: int, cols: int, delta: Optional[slice], z: slice
) -> Tuple[np.ndarray, np.ndarray]:
    """The controller's view of ξ = [x, w] in the augmented states: x̂ = C z + D_x x + D_δ δ
    (the controllers use x̂'s first four components), w itself. Returns it with D_δ (left
    out of the map when δ is no state, ``delta`` None)."""
    c, d = est.C[:4], est.D[:4]
    r = np.zeros((ns, cols))
    r[:4, :4] = d[:, :4]
    r[:4, z] = c
    r[4:ns, 4:ns] = np.eye(ns - 4)
    if delta is not None:
        r[:4, delta] = d[:, 4:]
    return r, d[:, 4:]


def augment_loop(blk: Dict[str, Any], lin: Any, est: Any, gains: Any, servo: Any) -> Dict[str, Any]:
    """``_loop_blocks``' broken loop with the estimator between x and the slow controller.

    Added states z: ż = A_e z + B_x x + B_δ δ. The plant rows keep the true x; the
    controller's — δ_cmd = K ξ in u_ctrl (eq. 23) and RISE's dw/dt (eq. 43) — read the
    estimate instead (:func:`_read_map`), and so does the DOB's row, which carries
    −l b2 u_ctrl (eq. 24)."""
    ns, n, ne = lin.n, blk["a"].shape[0], est.nstates
    m, z, dl = n + ne, slice(n, n + ne), slice(ns, ns + 2)
    r, _ = _read_map(est, ns, m, dl, z)
    true = np.eye(ns, m)
    a = np.zeros((m, m))
    a[:n, :n] = blk["a"]
    a[4:ns] = lin.a0[4:ns] @ r
    a[z, :4], a[z, dl], a[z, z] = est.B[:, :4], est.B[:, 4:], est.A
    b2n_inv = np.linalg.inv(np.diag(servo.b2))
    dc = b2n_inv @ (np.diag(gains.c1) / gains.eps**2) @ lin.k_gain @ (r - true)
    c_u = np.hstack([blk["c_u"], np.zeros((2, ne))]) + dc
    if lin.controller == "rise_dob":
        f_ = slice(ns + 4, ns + 6)
        a[f_] -= np.diag(gains.l) @ np.diag(servo.b2) @ dc
    pad = np.zeros((ne, 2))
    return {
        "a": a,
        "b_p": np.vstack([blk["b_p"], pad]),
        "b_r": np.vstack([blk["b_r"], np.zeros((ne, 3))]),
        "c_u": c_u,
        "d_ur": blk["d_ur"],
        "states": [*blk["states"], *est.state_labels],
    }


def augment_slow(lin: Any, est: Any) -> Dict[str, Any]:
    """The slow loop with an ideal servo (δ = δ_cmd) and the estimator: states [ξ, z].

    δ̂ = δ_cmd closes an algebraic loop through the Tustin filter's feedthrough D_δ:
    δ_cmd = K (R ξ' + [D_δ δ_cmd; 0]) + K_r r, so δ_cmd = (I − F)⁻¹(K R ξ' + K_r r) with
    F = K_x D_δ (small: O(T_s))."""
    ns, ne = lin.n, est.nstates
    m, z = ns + ne, slice(ns, ns + ne)
    r, d_delta = _read_map(est, ns, m, None, z)
    k_x = lin.k_gain[:, :4]
    mix = np.linalg.inv(np.eye(2) - k_x @ d_delta)
    k_gain, k_ref = mix @ lin.k_gain @ r, mix @ lin.k_ref
    a0 = np.zeros((m, m))
    a0[:4, :ns] = lin.a0[:4]
    a0[4:ns] = lin.a0[4:ns] @ r
    a0[z, :4], a0[z, z] = est.B[:, :4], est.A
    e = np.zeros((m, 2))
    e[:4] = lin.e[:4]
    e[4:ns] = lin.a0[4:ns, :4] @ d_delta
    e[z] = est.B[:, 4:]
    g_ref = np.vstack([lin.g_ref, np.zeros((ne, 3))])
    return {
        "a": a0 + e @ k_gain,
        "b": e @ k_ref + g_ref,
        "k_gain": k_gain,
        "k_ref": k_ref,
        "n": m,
        "states": [*lin.states, *est.state_labels],
    }


__all__: List[str] = []
