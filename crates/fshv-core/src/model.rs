//! The plant: the roll/yaw vessel, eqs. (1)–(8), and the hydrofoil-flap servo,
//! eqs. (11)–(12), as pure functions of state and input (MODEL.md §2–3).
//!
//! Vessel, body frame at the CG, ν = [p, r], η = [φ, ψ]:
//!
//! ```text
//! φ̇ = p,  ψ̇ = r cos φ,  Ẋ = u0 cos ψ,  Ẏ = u0 sin ψ
//! M ν̇ = B δ + τ_w − C ν − D ν − G
//! ```
//!
//! and in the controller's coordinates x1 = [φ, ψ], x2 = [p, r cos φ]:
//! `ẍ = F̄(x1, x2) + B̄(x1) δ + f1`, `B̄ = J M⁻¹ B`, `J = diag(1, cos φ)` (eq. 8).
//!
//! Servo, per surface (rudder R, aileron A): `δ̈ = −a2 δ̇ + b2 u_c + d2(t)` with a2 > 0
//! (MODEL.md §3 \[fix\]: Table 1's negative a2 would make (11) unstable).
use crate::error::{check, Error, Result};
use crate::real::{c, to_f64, Real};
use nalgebra::{Matrix2, SVector, Vector2};

/// Gravity, m/s².
pub const GRAVITY: f64 = 9.81;
/// Sea water density, kg/m³ (MODEL.md §2). The model never multiplies by it: Table 1's
/// hydrodynamic coefficients already hold ρ. Public as the stated assumption behind them,
/// for whoever rescales those coefficients to another water (ρ'/ρ).
pub const RHO: f64 = 1025.0;

/// Lowest forward speed u0 (m/s) a vessel may have. The strut and foil incidence of
/// MODEL.md §8 is the orbital velocity over u0 (a small-angle model of a craft under
/// way, the paper's 23.15 m/s); a proptest found that a subnormal u0 makes it infinite.
/// 0.1 m/s keeps it finite for every accepted sea while refusing a vessel at rest.
pub const MIN_U0: f64 = 0.1;

/// Rudder (column/row 0) and aileron (1) indices of the per-surface vectors.
pub const RUDDER: usize = 0;
/// See [`RUDDER`].
pub const AILERON: usize = 1;

/// Checks a per-surface pair entry by entry: `names` are `[rudder, aileron]`'s field
/// names (`"a2[0] (rudder)"`), `ok` the domain, `expected` what it says.
pub(crate) fn check_pair<T: Real>(
    names: [&'static str; 2],
    v: &[T; 2],
    ok: impl Fn(T) -> bool,
    expected: &'static str,
) -> Result<()> {
    for i in [RUDDER, AILERON] {
        check(names[i], to_f64(v[i]), ok(v[i]), expected)?;
    }
    Ok(())
}

macro_rules! param_struct {
    ($(#[$m:meta])* $name:ident, $n:literal, { $($(#[$fm:meta])* $f:ident),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name<T = f64> { $($(#[$fm])* pub $f: T,)* }
        impl<T: $crate::real::Real> $name<T> {
            /// Field names, in declaration order (the Python keyword names).
            pub const NAMES: [&'static str; $n] = [$(stringify!($f)),*];
            /// The fields in declaration order.
            pub fn to_array(&self) -> [T; $n] { [$(self.$f),*] }
            /// Builds from fields in declaration order (unchecked).
            pub fn from_array(a: [T; $n]) -> Self {
                let [$($f),*] = a;
                Self { $($f),* }
            }
            /// The same parameters in another scalar type.
            pub fn cast<U: $crate::real::Real>(&self) -> $name<U> {
                $name { $($f: $crate::real::c::<U>($crate::real::to_f64(self.$f))),* }
            }
        }
        $crate::impl_fields!($name<f64> { $($f),* });
    };
}
#[cfg(feature = "std")] // used by `sea` only
pub(crate) use param_struct;

param_struct!(
    /// Vessel parameters (Table 1 and MODEL.md §2), SI units: m/s, kg, kg·m², N·m·s/rad, N·m/rad.
    Vessel, 20, {
        /// Surge speed, m/s.
        u0,
        /// Mass, kg.
        m,
        /// Roll inertia, kg·m².
        ix,
        /// Yaw inertia, kg·m².
        iz,
        /// Transverse metacentric height, m.
        gm_t,
        /// Roll damping K_p, N·m·s/rad.
        k_p,
        /// Roll moment due to yaw rate K_r.
        k_r,
        /// Nonlinear roll moment K_rφφ (times φ² r).
        k_rphiphi,
        /// Yaw moment due to roll rate N_p.
        n_p,
        /// Yaw damping N_r.
        n_r,
        /// Nonlinear yaw moment N_rrφ (times r φ r).
        n_rrphi,
        /// Added roll inertia K_ṗ, kg·m².
        k_pdot,
        /// Added inertia K_ṙ, kg·m².
        k_rdot,
        /// Added inertia N_ṗ, kg·m².
        n_pdot,
        /// Added yaw inertia N_ṙ, kg·m².
        n_rdot,
        /// Longitudinal CG position, m (0 by the body-frame convention).
        x_g,
        /// Roll moment per rad of rudder, N·m/rad.
        k_delta_r,
        /// Roll moment per rad of aileron, N·m/rad.
        k_delta_a,
        /// Yaw moment per rad of rudder, N·m/rad.
        n_delta_r,
        /// Yaw moment per rad of aileron, N·m/rad.
        n_delta_a,
    }
);

impl Vessel<f64> {
    /// Table 1 of the paper with MODEL.md §2's assumed added inertias and control derivatives.
    pub const TABLE1: Vessel<f64> = Vessel {
        u0: 23.15,
        m: 2.62e5,
        ix: 2.59e5,
        iz: 1.47e7,
        gm_t: 0.025,
        k_p: -13.0354e5,
        k_r: -2.4864e5,
        k_rphiphi: 12.5615e5,
        n_p: -0.2182e7,
        n_r: -1.3818e7,
        n_rrphi: 0.9261e7,
        k_pdot: -3.0e4,
        k_rdot: 0.0,
        n_pdot: 0.0,
        n_rdot: -1.5e6,
        x_g: 0.0,
        k_delta_r: -3.6e6,
        k_delta_a: 5.0e6,
        n_delta_r: -1.44e7,
        n_delta_a: -3.0e5,
    };
}

impl Default for Vessel<f64> {
    fn default() -> Self {
        Self::TABLE1
    }
}

/// Relative size below which a determinant counts as singular: |det| ≤ 1e-12 of the
/// product of the rows' 1-norms, i.e. the rows are parallel to about 1e-12 rad. Rounding
/// alone leaves |det| ~ 1e-16 of that scale, so 1e-12 keeps four digits of margin above
/// it, while a genuinely invertible M or B of a vessel (Table 1: ≈ 0.6 of the scale for
/// B) is many orders above; the inverse of a matrix below it would amplify rounding by
/// more than 1e12.
const SINGULAR_REL: f64 = 1e-12;

/// Inverse of a 2×2 matrix, refusing (near-)singular ones relative to the entries' scale.
pub fn inverse2<T: Real>(a: &Matrix2<T>, what: &'static str) -> Result<Matrix2<T>> {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let scale = (a[(0, 0)].abs() + a[(0, 1)].abs()) * (a[(1, 0)].abs() + a[(1, 1)].abs());
    if !det.is_finite() || det.abs() <= c::<T>(SINGULAR_REL) * scale || det == T::zero() {
        return Err(Error::singular(what, to_f64(det)));
    }
    let inv_det = T::one() / det;
    Ok(Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]) * inv_det)
}

/// A validated vessel with its constant matrices precomputed (M⁻¹, B, M⁻¹B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesselModel<T: Real = f64> {
    /// The parameters.
    pub p: Vessel<T>,
    m_inv: Matrix2<T>,
    b: Matrix2<T>,
    m_inv_b: Matrix2<T>,
    mgz: T,
    mxg: T,
}

impl<T: Real> VesselModel<T> {
    /// Validates `p` (finite; u0, m, Ix, Iz > 0; M and B invertible) and precomputes;
    /// an error names the field as `vessel.<name>`.
    pub fn new(p: Vessel<T>) -> Result<Self> {
        Self::new_in(p, "vessel")
    }

    /// [`new`](Self::new), the error's fields in the parameter set `scope` (e.g.
    /// `"plant_vessel"`: `plant_vessel.u0`).
    pub fn new_in(p: Vessel<T>, scope: &'static str) -> Result<Self> {
        Self::build(p).map_err(|e| e.in_scope(scope))
    }

    fn build(p: Vessel<T>) -> Result<Self> {
        for (name, v) in Vessel::<T>::NAMES.iter().zip(p.to_array()) {
            check(name, to_f64(v), true, "finite")?;
        }
        check(
            "u0",
            to_f64(p.u0),
            to_f64(p.u0) >= MIN_U0,
            "finite and >= 0.1 (m/s): the wave incidence of MODEL.md §8 divides by u0",
        )?;
        for (field, v) in [("m", p.m), ("ix", p.ix), ("iz", p.iz)] {
            check(field, to_f64(v), v > T::zero(), "finite and > 0")?;
        }
        let mxg = p.m * p.x_g;
        let m = Matrix2::new(
            p.ix - p.k_pdot,
            mxg - p.k_rdot,
            mxg - p.n_pdot,
            p.iz - p.n_rdot,
        );
        let m_inv = inverse2(&m, "M (inertia with added mass)")?;
        let b = Matrix2::new(p.k_delta_r, p.k_delta_a, p.n_delta_r, p.n_delta_a);
        inverse2(&b, "B (control moments)")?;
        Ok(Self {
            p,
            m_inv,
            b,
            m_inv_b: m_inv * b,
            mgz: p.m * c::<T>(GRAVITY) * p.gm_t,
            mxg,
        })
    }

    /// The control-moment matrix B, eq. (6), N·m/rad.
    #[inline]
    pub fn b(&self) -> &Matrix2<T> {
        &self.b
    }

    /// −Cν − Dν − G, eqs. (4)–(5) and MODEL.md's G = [m g GM_T sin φ, 0] \[fix\].
    #[inline(always)]
    pub fn passive_moment(&self, phi: T, nu: &Vector2<T>) -> Vector2<T> {
        self.passive_moment_sin(phi, phi.sin(), nu)
    }

    /// [`passive_moment`](Self::passive_moment) with sin φ already at hand.
    #[inline(always)]
    pub fn passive_moment_sin(&self, phi: T, sin_phi: T, nu: &Vector2<T>) -> Vector2<T> {
        let p = &self.p;
        let (rp, rr) = (nu[0], nu[1]);
        // D ν
        let d0 = -p.k_p * rp + (-p.k_r - p.k_rphiphi * phi * phi) * rr;
        let d1 = -p.n_p * rp + (-p.n_r - p.n_rrphi * rr * phi) * rr;
        let c1 = self.mxg * p.u0 * rr;
        Vector2::new(-d0 - self.mgz * sin_phi, -c1 - d1)
    }

    /// ν̇ = M⁻¹(B δ + τ_w − C ν − D ν − G), eq. (1).
    #[inline(always)]
    pub fn nu_dot(
        &self,
        phi: T,
        nu: &Vector2<T>,
        delta: &Vector2<T>,
        tau_w: &Vector2<T>,
    ) -> Vector2<T> {
        self.nu_dot_sin(phi, phi.sin(), nu, delta, tau_w)
    }

    /// [`nu_dot`](Self::nu_dot) with sin φ already at hand.
    #[inline(always)]
    pub fn nu_dot_sin(
        &self,
        phi: T,
        sin_phi: T,
        nu: &Vector2<T>,
        delta: &Vector2<T>,
        tau_w: &Vector2<T>,
    ) -> Vector2<T> {
        self.m_inv * (self.b * delta + tau_w + self.passive_moment_sin(phi, sin_phi, nu))
    }

    /// Time derivative of the vessel state `[φ, ψ, p, r, X, Y]` (rad, rad/s, m).
    #[inline(always)]
    pub fn derivative(
        &self,
        x: &SVector<T, 6>,
        delta: &Vector2<T>,
        tau_w: &Vector2<T>,
    ) -> SVector<T, 6> {
        self.derivative_sc(x, delta, tau_w, x[1].sin_cos())
    }

    /// [`derivative`](Self::derivative) with (sin ψ, cos ψ) of the state already at hand.
    #[inline(always)]
    pub fn derivative_sc(
        &self,
        x: &SVector<T, 6>,
        delta: &Vector2<T>,
        tau_w: &Vector2<T>,
        (spsi, cpsi): (T, T),
    ) -> SVector<T, 6> {
        let phi = x[0];
        let nu = Vector2::new(x[2], x[3]);
        let nd = self.nu_dot(phi, &nu, delta, tau_w);
        SVector::<T, 6>::from([
            x[2],
            x[3] * phi.cos(),
            nd[0],
            nd[1],
            self.p.u0 * cpsi,
            self.p.u0 * spsi,
        ])
    }

    /// B̄(x1) = J M⁻¹ B, eq. (8): depends on φ only.
    #[inline(always)]
    pub fn b_bar(&self, phi: T) -> Matrix2<T> {
        let cphi = phi.cos();
        let mb = &self.m_inv_b;
        Matrix2::new(mb[(0, 0)], mb[(0, 1)], cphi * mb[(1, 0)], cphi * mb[(1, 1)])
    }

    /// F̄(x1, x2) = J M⁻¹(−Cν − Dν − G) + [0, −sin φ · p · r], ν = [x2₁, x2₂ / cos φ] (eq. 8).
    #[inline(always)]
    pub fn f_bar(&self, phi: T, x2: &Vector2<T>) -> Vector2<T> {
        let (s, cphi) = (phi.sin(), phi.cos());
        let r = x2[1] / cphi;
        let w = self.m_inv * self.passive_moment(phi, &Vector2::new(x2[0], r));
        Vector2::new(w[0], cphi * w[1] - s * x2[0] * r)
    }
}

/// Step of the central differences of [`VesselModel::slow_jacobian`]. Their error is
/// truncation ~h²·|F̄ₓₓₓ|/6 plus rounding ~ε·|F̄|/h (ε = 2.2e-16); the two balance near
/// h = ε^{1/3} ≈ 6e-6 for arguments of unit scale (φ in rad, x2 in rad/s, O(0.01–1)
/// here), and h = 1e-6 sits within that factor of it: both terms ≈ 1e-10 of |F̄| or
/// below, far under what the linear analysis (poles to 3 digits) reads.
pub const JACOBIAN_STEP: f64 = 1e-6;

#[cfg(feature = "std")] // an analysis tool (std's cos), not firmware
impl VesselModel<f64> {
    /// The slow model linearised about (φ, x2): F̄, ∂F̄/∂x1 and ∂F̄/∂x2 by central
    /// differences of [`f_bar`](Self::f_bar) with step [`JACOBIAN_STEP`] (F̄ does not
    /// depend on ψ: the ψ column of ∂F̄/∂x1 is zero). Refuses a non-finite state or
    /// |φ| at 90° (cos φ ≤ 1e-6, where x2 = [p, r cos φ] loses r).
    #[allow(clippy::type_complexity)]
    pub fn slow_jacobian(
        &self,
        phi: f64,
        x2: &Vector2<f64>,
    ) -> Result<(Vector2<f64>, Matrix2<f64>, Matrix2<f64>)> {
        check(
            "roll",
            phi,
            phi.cos() > 1e-6,
            "finite and within ±90° (rad)",
        )?;
        check("x2[0]", x2[0], true, "finite (rad/s)")?;
        check("x2[1]", x2[1], true, "finite (rad/s)")?;
        let h = JACOBIAN_STEP;
        let dphi = (self.f_bar(phi + h, x2) - self.f_bar(phi - h, x2)) / (2.0 * h);
        let mut f_x2 = Matrix2::zeros();
        for j in 0..2 {
            let mut e = Vector2::zeros();
            e[j] = h;
            f_x2.set_column(
                j,
                &((self.f_bar(phi, &(x2 + e)) - self.f_bar(phi, &(x2 - e))) / (2.0 * h)),
            );
        }
        let f_x1 = Matrix2::from_columns(&[dphi, Vector2::zeros()]);
        Ok((self.f_bar(phi, x2), f_x1, f_x2))
    }
}

/// Servo parameters per surface `[rudder, aileron]`, eq. (11): a2 in 1/s, b2 in rad/s² per unit command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo<T = f64> {
    /// Speed factor a2 > 0 (MODEL.md §3 \[fix\]), 1/s.
    pub a2: [T; 2],
    /// Amplifier gain b2 > 0.
    pub b2: [T; 2],
}

crate::impl_fields!(Servo<f64> { a2, b2 });

impl Servo<f64> {
    /// Table 1 with MODEL.md §3's sign fix of a2.
    pub const TABLE1: Servo<f64> = Servo {
        a2: [15.27, 38.27],
        b2: [22.18, 32.45],
    };
}

impl Default for Servo<f64> {
    fn default() -> Self {
        Self::TABLE1
    }
}

impl<T: Real> Servo<T> {
    /// Checks a2, b2 finite and > 0; an error names the field as `servo.a2[0] (rudder)`.
    pub fn validate(&self) -> Result<()> {
        self.validate_in("servo")
    }

    /// [`validate`](Self::validate), the error's fields in the parameter set `scope`.
    pub fn validate_in(&self, scope: &'static str) -> Result<()> {
        self.check_fields().map_err(|e| e.in_scope(scope))
    }

    fn check_fields(&self) -> Result<()> {
        let pos = |x: T| x > T::zero();
        check_pair(
            ["a2[0] (rudder)", "a2[1] (aileron)"],
            &self.a2,
            pos,
            "finite and > 0",
        )?;
        check_pair(
            ["b2[0] (rudder)", "b2[1] (aileron)"],
            &self.b2,
            pos,
            "finite and > 0",
        )
    }

    /// δ̈ = −a2 δ̇ + b2 u_c + d2, eq. (11), per surface.
    #[inline(always)]
    pub fn accel(&self, delta_rate: &Vector2<T>, u_c: &Vector2<T>, d2: &Vector2<T>) -> Vector2<T> {
        Vector2::new(
            -self.a2[0] * delta_rate[0] + self.b2[0] * u_c[0] + d2[0],
            -self.a2[1] * delta_rate[1] + self.b2[1] * u_c[1] + d2[1],
        )
    }

    /// The same parameters in another scalar type.
    pub fn cast<U: Real>(&self) -> Servo<U> {
        Servo {
            a2: [c(to_f64(self.a2[0])), c(to_f64(self.a2[1]))],
            b2: [c(to_f64(self.b2[0])), c(to_f64(self.b2[1]))],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_is_valid_and_b_bar_matches_j_minv_b() {
        let v = VesselModel::new(Vessel::TABLE1).unwrap();
        let phi = 0.3;
        let m = Matrix2::new(2.59e5 + 3.0e4, 0.0, 0.0, 1.47e7 + 1.5e6);
        let j = Matrix2::new(1.0, 0.0, 0.0, f64::cos(phi));
        let expect = j * m.try_inverse().unwrap() * v.b();
        assert!((v.b_bar(phi) - expect).norm() < 1e-12 * expect.norm());
    }

    #[test]
    fn f_bar_is_the_derivative_of_x2() {
        // x2 = [p, r cos φ]: d/dt x2 from the plant must equal F̄ + B̄ δ (no waves).
        let v = VesselModel::new(Vessel::TABLE1).unwrap();
        let (phi, p, r) = (0.2, 0.05, -0.03);
        let delta = Vector2::new(0.02, -0.01);
        let x = SVector::<f64, 6>::from([phi, 0.4, p, r, 0.0, 0.0]);
        let d = v.derivative(&x, &delta, &Vector2::zeros());
        let x2dot_plant = Vector2::new(d[2], d[3] * phi.cos() - r * phi.sin() * p);
        let x2 = Vector2::new(p, r * phi.cos());
        let x2dot_model = v.f_bar(phi, &x2) + v.b_bar(phi) * delta;
        assert!((x2dot_plant - x2dot_model).norm() < 1e-14);
    }

    #[test]
    fn refuses_bad_vessels() {
        let mut p = Vessel::TABLE1;
        p.u0 = -1.0;
        let e = VesselModel::new(p).unwrap_err();
        assert!(matches!(e, Error::Invalid { field: "u0", .. }));
        assert!(e.to_string().starts_with("invalid vessel.u0 = -1"), "{e}");
        let e = VesselModel::new_in(p, "plant_vessel").unwrap_err();
        assert!(
            e.to_string().starts_with("invalid plant_vessel.u0 = -1"),
            "{e}"
        );
        let mut p = Vessel::TABLE1;
        p.k_p = f64::NAN;
        let e = VesselModel::new(p).unwrap_err();
        assert!(e.to_string().starts_with("invalid vessel.k_p = NaN"), "{e}");
        let mut p = Vessel::TABLE1;
        p.k_delta_a = p.k_delta_r * p.n_delta_a / p.n_delta_r; // rank-1 B
        let e = VesselModel::new_in(p, "plant_vessel").unwrap_err();
        assert!(matches!(e, Error::Singular { .. }));
        assert!(e
            .to_string()
            .starts_with("plant_vessel.B (control moments) is singular"));
        let mut p = Vessel::TABLE1;
        p.k_pdot = p.ix; // Ix − K_ṗ = 0 and no coupling: M singular
        assert!(matches!(VesselModel::new(p), Err(Error::Singular { .. })));
    }

    #[test]
    fn servo_validation_names_the_field() {
        let s = Servo {
            a2: [15.27, -1.0],
            b2: [22.18, 32.45],
        };
        let e = s.validate().unwrap_err();
        assert!(
            matches!(e, Error::Invalid { field: "a2[1] (aileron)", value, .. } if value == -1.0)
        );
        assert!(e
            .to_string()
            .starts_with("invalid servo.a2[1] (aileron) = -1"));
        let e = s.validate_in("plant_servo").unwrap_err();
        assert!(e
            .to_string()
            .starts_with("invalid plant_servo.a2[1] (aileron) = -1"));
    }
}
