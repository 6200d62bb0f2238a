//! The std side of MODEL.md §17: A_c, A_d, Q_d, R and the prior DARE solution P∞,
//! computed in `f64` at construction (firmware gets them as constants instead).
use super::{EstimatorMatrices, EstimatorParams, SlowEstimator};
use crate::error::{Error, Result};
use crate::model::{Vessel, VesselModel, GRAVITY};
use crate::real::Real;
use nalgebra::{Matrix4, Matrix6, Vector2};

/// Most doubling steps of the DARE; each squares the error's contraction, so a
/// stabilising solution is reached in far fewer (≈ 15 for the defaults).
const SDA_MAX_STEPS: usize = 64;

/// A_c = ∂f/∂x at x = 0, δ = 0 (MODEL.md §17), analytic. At φ = 0 the passive moment
/// −Cν − Dν − G is exactly linear in ν (its φ² r and r φ r terms vanish) and its φ
/// derivative is −m g GM_T (from −m g GM_T sin φ), so the model's own `nu_dot` gives
/// the columns: M⁻¹ e_i from a unit τ_w, the ν columns from unit rates.
pub fn continuous_jacobian(model: &VesselModel<f64>, tau_b: f64) -> Matrix6<f64> {
    let z = Vector2::zeros();
    let nu_dot = |nu: Vector2<f64>, tau: Vector2<f64>| model.nu_dot(0.0, &nu, &z, &tau);
    let m_inv_e0 = nu_dot(z, Vector2::new(1.0, 0.0));
    let p = &model.p;
    let d_phi = m_inv_e0 * (-p.m * GRAVITY * p.gm_t);
    let d_p = nu_dot(Vector2::new(1.0, 0.0), z);
    let d_r = nu_dot(Vector2::new(0.0, 1.0), z);
    let mut a = Matrix6::zeros();
    a[(0, 2)] = 1.0; // φ̇ = p
    a[(1, 3)] = 1.0; // ψ̇ = r cos φ, ∂/∂φ = −r sin φ = 0 at rest
    for i in 0..2 {
        a[(2 + i, 0)] = d_phi[i];
        a[(2 + i, 2)] = d_p[i];
        a[(2 + i, 3)] = d_r[i];
        a[(2 + i, 4 + i)] = 1.0; // + b
        a[(4 + i, 4 + i)] = -1.0 / tau_b;
    }
    a
}

/// The prior covariance of the DARE P = A P Aᵀ − A P Hᵀ(H P Hᵀ + R)⁻¹ H P Aᵀ + Q,
/// H = [I_4 0] (scipy's `solve_discrete_are(Aᵀ, Hᵀ, Q, R)`), by the structure-preserving
/// doubling algorithm (Chu, Fan, Lin 2005) on the dual control-form DARE with a = Aᵀ,
/// G = Hᵀ R⁻¹ H: W = I + G_k H_k, a ← a W⁻¹ a, G ← G + a W⁻¹ G aᵀ, H ← H + aᵀ H W⁻¹ a,
/// H_k → P quadratically. Stops when an update changes H by ≤ 1e-15 of its norm.
pub fn dare(a_d: &Matrix6<f64>, q: &Matrix6<f64>, r: &Matrix4<f64>) -> Result<Matrix6<f64>> {
    let r_inv = r
        .try_inverse()
        .ok_or_else(|| Error::singular("estimator.r", r.determinant()))?;
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<4, 4>(0, 0).copy_from(&r_inv);
    let (mut a, mut h) = (a_d.transpose(), *q);
    for _ in 0..SDA_MAX_STEPS {
        let w = Matrix6::identity() + g * h;
        let lu = w.lu();
        let solve = |b: &Matrix6<f64>| {
            lu.solve(b).ok_or_else(|| {
                Error::singular("I + G H (estimator DARE doubling)", w.determinant())
            })
        };
        let w_inv_a = solve(&a)?;
        let w_inv_g = solve(&g)?;
        let h_next = h + a.transpose() * h * w_inv_a;
        g += a * w_inv_g * a.transpose();
        a *= w_inv_a;
        let step = (h_next - h).norm();
        h = (h_next + h_next.transpose()) * 0.5;
        if !h.iter().all(|v| v.is_finite()) {
            break;
        }
        if step <= 1e-15 * h.norm() {
            return Ok(h);
        }
    }
    Err(Error::invalid(
        "estimator DARE (doubling steps)",
        SDA_MAX_STEPS as f64,
        "converging: (A_d, H) detectable and (A_d, Q_d) without uncontrollable modes on the unit circle",
    ))
}

impl EstimatorMatrices<f64> {
    /// A_d = e^{A_c T_s} (nalgebra's scaling-and-squaring Padé), Q_d = T_s · diag(0, 0,
    /// 0, 0, 2σ_bp²/τ_b, 2σ_br²/τ_b), R = diag([`EstimatorParams::r_diag`]) and P∞
    /// ([`dare`]) for the nominal vessel (MODEL.md §17).
    pub fn compute(par: &EstimatorParams<f64>, nominal: &Vessel<f64>) -> Result<Self> {
        par.validate()?;
        let model = VesselModel::new(*nominal)?;
        let a_d = (continuous_jacobian(&model, par.tau_b) * par.ts).exp();
        let mut q_d = Matrix6::zeros();
        for i in 0..2 {
            q_d[(4 + i, 4 + i)] = par.ts * 2.0 * par.sigma_b[i] * par.sigma_b[i] / par.tau_b;
        }
        let r = Matrix4::from_diagonal(&par.r_diag().into());
        let p_inf = dare(&a_d, &q_d, &r)?;
        let m = Self { a_d, q_d, r, p_inf };
        m.validate()?;
        Ok(m)
    }
}

impl<T: Real> SlowEstimator<T> {
    /// Builds the estimator for the controller's `nominal` vessel, computing its matrices
    /// ([`EstimatorMatrices::compute`]) in `f64` and casting them to `T`.
    pub fn new(par: &EstimatorParams<T>, nominal: Vessel<T>) -> Result<Self> {
        par.validate()?;
        let m = EstimatorMatrices::compute(&par.cast(), &nominal.cast())?;
        Self::from_matrices(par, nominal, &m.cast())
    }
}
