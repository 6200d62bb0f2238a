r"""The loops as python-control models (``fshv.analysis.linearize``).

Every model is the continuous-time linearisation about straight running in calm water
(φ = ψ = p = r = 0, δ = 0, x_d = 0) of ``fshv/analysis/_scales.py``, built from the same
matrices ``time_scales`` uses (``fshv._core.slow_jacobian`` for F̄ and B̄). What is left out:

- sampling: the slow controller runs at T_s and the fast one at T_f with zero-order holds
  (MODEL.md §9); the models are continuous, so a digital loop lags them by about
  ω(T_s/2) in the slow path and ω(T_f/2) in the fast one;
- the RISE sign term β·sgn(e2) of eq. (43): a relay, with no linearisation; it is dropped
  and the rest of u_int's integral, (k1 + 1)α2 e2, kept. Its effect is measured with
  :func:`fshv.analysis.frequency_response` (``docs/analysis.md``);
- the adaptation of k1 (eq. 44): k1 − k1(0) is quadratic in e2, so to first order k1 is
  held (at k1(0), or the ``k1`` given);
- flap and command limits (``delta_max``, ``u_max``) and the DOB's clamp: none;
- the e2(0) of eq. (43): zero from rest, which is where the models start;
- the sensors (MODEL.md §13), delay included, unless the simulator has a slow estimator
  (§17): then its steady-state filter, with the sensors' delay inside it, is put between
  the states and the slow controller, as its Tustin equivalent
  (``fshv/analysis/_estimator.py``); its gating (§18) is left out.

Sign convention of the broken loops: the loop is cut at the servo's input. u_p is what the
plant servo receives (δ̈ = −a2ᵖ δ̇ + b2ᵖ u_p), u_ctrl what the fast controller commands
(eq. 23); in the real loop u_p = u_ctrl. The loop transfer is **L = −(u_p → u_ctrl)** with
the loop open there, i.e. the usual negative-feedback convention: the closed loop is
``control.feedback(L, 1)``, its characteristic equation 1 + L = 0, and
``control.stability_margins(L)`` reads off the margins. The outputs of the loop models
are named ``u_ret_*`` (the returned signal −u_ctrl).
"""

from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np

from . import _estimator
from ._scales import _loop_blocks, _Setup

#: Input, output and state names of the reference r = [ψ_d, ψ̇_d, ψ̈_d] (rad, rad/s, rad/s²).
REFERENCE = ["psi_d", "psi_d_dot", "psi_d_ddot"]
SURFACES = ("rudder", "aileron")
_SUFFIX = {"rudder": "r", "aileron": "a"}


def _control():
    """python-control, or an ImportError saying how to install it."""
    try:
        import control
    except ImportError as e:
        raise ImportError(
            "fshv.analysis.linearize and margins need python-control: pip install fshv[analysis]"
        ) from e
    return control


def _surface(surface: Any) -> int:
    """Index 0 (rudder) or 1 (aileron) of a surface name."""
    if surface not in SURFACES:
        raise ValueError(f"invalid surface = {surface!r}: must be 'rudder' or 'aileron'")
    return SURFACES.index(surface)


def _fast_one(setup: _Setup, i: int):
    """Fast closed loop of surface i: δ_cmd,i → [δ_i, u_c,i], states [δ, δ̇(, f̂2)]."""
    g, sn, sp = setup.gains, setup.servo, setup.plant_servo
    c1, c2, eps = g.c1[i], g.c2[i], g.eps
    a2n, b2n, a2p, b2p = sn.a2[i], sn.b2[i], sp.a2[i], sp.b2[i]
    s = _SUFFIX[SURFACES[i]]
    # u_c = b2⁻¹[(c1/ε²)(δ_cmd − δ) + (a2 − c2/ε)δ̇ − f̂2] (eq. 23)
    c_u = np.array([-c1 / eps**2, a2n - c2 / eps]) / b2n
    d_u = c1 / eps**2 / b2n
    states = [f"delta_{s}", f"delta_rate_{s}"]
    if setup.controller == "rise_dob":
        c_u = np.append(c_u, -1.0 / b2n)
        states.append(f"f2_hat_{s}")
    n = len(states)
    a = np.zeros((n, n))
    a[0, 1] = 1.0
    a[1] = b2p * c_u
    a[1, 1] -= a2p
    b = np.zeros((n, 1))
    b[1, 0] = b2p * d_u
    if n == 3:
        # df̂2/dt = −l f̂2 + l(a2 − a2ᵖ)δ̇ + l(b2ᵖ − b2) u_c (eq. 24)
        l = g.l[i]
        a[2] = l * (b2p - b2n) * c_u
        a[2, 1] += l * (a2n - a2p)
        a[2, 2] -= l
        b[2, 0] = l * (b2p - b2n) * d_u
    c = np.vstack([np.eye(1, n), c_u])
    d = np.array([[0.0], [d_u]])
    return a, b, c, d, states, f"delta_cmd_{s}", [f"delta_{s}", f"u_c_{s}"]


def linearize(
    simulator: Any = None,
    k1: Optional[float] = None,
    *,
    controller: Optional[str] = None,
) -> Dict[str, Any]:
    """The closed loop's linear models about straight running, as python-control systems.

    Parameters
    ----------
    simulator : Simulator, optional
        Gains, the controllers' vessel and servo, the plant's (``plant_vessel``,
        ``plant_servo``) and the reference model (``reference_wn``, ``reference_zeta``)
        come from it (default: ``Simulator()``). Its sampling and limits are not modelled
        (see the module docstring). With an ``estimator``, the loop models below put its
        filter between the states and the slow controller.
    k1 : float, optional
        RISE gain k1 held in the linearisation (default: ``gains.k1_0``).
    controller : {"rise_dob", "state_feedback"}, optional
        Default: the simulator's.

    Returns
    -------
    dict of str to control.StateSpace
        Named inputs, outputs and states (suffix ``_r`` rudder, ``_a`` aileron):

        - ``"vessel"``: [delta_r, delta_a] → [phi, psi, p, r] (the plant vessel);
        - ``"servo_rudder"``, ``"servo_aileron"``: u_c → [delta, delta_rate] (plant servo);
        - ``"reference"``: psi_c → [psi_d, psi_d_dot, psi_d_ddot] (MODEL.md §7);
        - ``"slow"``: the slow closed loop with an ideal servo (δ = δ_cmd),
          [psi_d, psi_d_dot, psi_d_ddot] → [psi, phi, delta_cmd_r, delta_cmd_a];
          a set-point ψ_d uses the first input alone (use ``reference * slow`` or
          ``"course"`` for what the simulator does with a commanded course);
        - ``"course"``: ``reference`` then ``slow``, psi_c → [psi, phi, ...];
        - ``"fast_rudder"``, ``"fast_aileron"``: the fast closed loop (servo with the DOB
          or, for the baseline, without), delta_cmd → [delta, u_c];
        - ``"coupled"``: the whole loop (slow states, δ, δ̇ and, for RISE, f̂2: 12 states;
          the baseline 8), [psi_d, psi_d_dot, psi_d_ddot] → [psi, phi, delta_r, delta_a,
          u_c_r, u_c_a]; its poles are ``time_scales(...)["coupled_poles"]``;
        - ``"loop_rudder"``, ``"loop_aileron"``: L = −(u_p → u_ctrl) broken at one servo
          input, the other loop closed; u_in_* → u_ret_*;
        - ``"loop_mimo"``: broken at both, [u_in_r, u_in_a] → [u_ret_r, u_ret_a];
        - with an estimator only, ``"estimator"`` (continuous, Tustin) and
          ``"estimator_discrete"`` (dt = T_s): [phi, psi, p, r, delta_r, delta_a] →
          [phi_hat, psi_hat, p_hat, r_hat, b_p_hat, b_r_hat], 6 + 6d states (d the slow
          sensors' delay), which ``slow``, ``course``, ``coupled`` and ``loop_*`` then
          also carry (24 states for RISE's ``coupled`` at d = 1, 20 for the baseline).

    Raises
    ------
    ImportError
        python-control is not installed (``pip install fshv[analysis]``).
    TypeError, ValueError
        A bad ``simulator``, ``k1`` or ``controller``, naming it.
    """
    ct = _control()
    from ..simulator import Simulator

    setup = _Setup(Simulator() if simulator is None else simulator, k1=k1, controller=controller)
    sim = setup.simulator
    lin = setup.linear()
    ns = lin.n
    x1x2 = ["phi", "psi", "p", "r"]
    z2, i2 = np.zeros((2, 2)), np.eye(2)
    out: Dict[str, Any] = {}
    est = None
    if sim.estimator is not None:
        out.update(_estimator.models(sim, ct))
        est = out["estimator"]
    out["vessel"] = ct.ss(
        lin.a0[:4, :4],
        lin.e[:4],
        np.eye(4),
        np.zeros((4, 2)),
        inputs=["delta_r", "delta_a"],
        outputs=x1x2,
        states=x1x2,
        name="vessel",
    )
    for i, surf in enumerate(SURFACES):
        s = _SUFFIX[surf]
        a2p, b2p = setup.plant_servo.a2[i], setup.plant_servo.b2[i]
        out[f"servo_{surf}"] = ct.ss(
            [[0.0, 1.0], [0.0, -a2p]],
            [[0.0], [b2p]],
            np.eye(2),
            np.zeros((2, 1)),
            inputs=[f"u_c_{s}"],
            outputs=[f"delta_{s}", f"delta_rate_{s}"],
            states=[f"delta_{s}", f"delta_rate_{s}"],
            name=f"servo_{surf}",
        )
        a, b, c, d, st, inp, outp = _fast_one(setup, i)
        out[f"fast_{surf}"] = ct.ss(
            a, b, c, d, inputs=[inp], outputs=outp, states=st, name=f"fast_{surf}"
        )
    # reference model ω³/((s + ω)(s² + 2ζωs + ω²)), states [ψ_d, ψ̇_d, ψ̈_d] (MODEL.md §7)
    wn, kz = sim.reference_wn, 2.0 * sim.reference_zeta + 1.0
    out["reference"] = ct.ss(
        [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-(wn**3), -kz * wn**2, -kz * wn]],
        [[0.0], [0.0], [wn**3]],
        np.eye(3),
        np.zeros((3, 1)),
        inputs=["psi_c"],
        outputs=REFERENCE,
        states=REFERENCE,
        name="reference",
    )
    # slow loop, ideal servo: ξ̇ = A_slow ξ + (E K_r + G_r) r, outputs ψ, φ, δ_cmd
    c_slow = np.vstack([np.eye(1, ns, 1), np.eye(1, ns, 0), lin.k_gain])
    d_slow = np.vstack([np.zeros((2, 3)), lin.k_ref])
    slow_out = ["psi", "phi", "delta_cmd_r", "delta_cmd_a"]
    if est is None:
        out["slow"] = ct.ss(
            lin.a_slow,
            lin.e @ lin.k_ref + lin.g_ref,
            c_slow,
            d_slow,
            inputs=REFERENCE,
            outputs=slow_out,
            states=lin.states,
            name="slow",
        )
    else:
        aug = _estimator.augment_slow(lin, est)
        c_slow = np.vstack([np.eye(2, aug["n"])[::-1], aug["k_gain"]])
        out["slow"] = ct.ss(
            aug["a"],
            aug["b"],
            c_slow,
            np.vstack([np.zeros((2, 3)), aug["k_ref"]]),
            inputs=REFERENCE,
            outputs=slow_out,
            states=aug["states"],
            name="slow",
        )
    out["course"] = ct.interconnect(
        [out["reference"], out["slow"]], inputs=["psi_c"], outputs=slow_out, name="course"
    )
    blk = _loop_blocks(lin, setup.gains, setup.servo, setup.plant_servo, setup.gains.eps)
    if est is not None:
        blk = _estimator.augment_loop(blk, lin, est, setup.gains, setup.servo)
    a, b_p, b_r, c_u, d_ur = blk["a"], blk["b_p"], blk["b_r"], blk["c_u"], blk["d_ur"]
    n = a.shape[0]
    sel = np.zeros((4, n))
    sel[0, 1], sel[1, 0] = 1.0, 1.0
    sel[2:, ns : ns + 2] = i2
    out["coupled"] = ct.ss(
        a + b_p @ c_u,
        b_r + b_p @ d_ur,
        np.vstack([sel, c_u]),
        np.vstack([np.zeros((4, 3)), d_ur]),
        inputs=REFERENCE,
        outputs=["psi", "phi", "delta_r", "delta_a", "u_c_r", "u_c_a"],
        states=blk["states"],
        name="coupled",
    )
    out["loop_mimo"] = ct.ss(
        a,
        b_p,
        -c_u,
        z2,
        inputs=["u_in_r", "u_in_a"],
        outputs=["u_ret_r", "u_ret_a"],
        states=blk["states"],
        name="loop_mimo",
    )
    for i, surf in enumerate(SURFACES):
        j, s = 1 - i, _SUFFIX[surf]
        # the other surface's loop closed: u_p,j = u_ctrl,j
        out[f"loop_{surf}"] = ct.ss(
            a + np.outer(b_p[:, j], c_u[j]),
            b_p[:, [i]],
            -c_u[[i]],
            np.zeros((1, 1)),
            inputs=[f"u_in_{s}"],
            outputs=[f"u_ret_{s}"],
            states=blk["states"],
            name=f"loop_{surf}",
        )
    return out


__all__ = ["linearize", "REFERENCE", "SURFACES"]
