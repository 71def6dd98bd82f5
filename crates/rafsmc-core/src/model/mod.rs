//! Rigid-body models: the [`Dynamics`] trait, the paper's 3R arm ([`arm`]) and its uncertain true
//! plant ([`plant`]).
use nalgebra::{SMatrix, SVector};

use crate::scalar::Real;
use crate::Error;

pub mod arm;
pub mod chain;
pub mod plant;
pub mod trig;

/// Joint-space vector of an `N`-DOF arm (`f64` unless `T` says otherwise).
pub type Vector<const N: usize, T = f64> = SVector<T, N>;
/// Joint-space `N×N` matrix.
pub type Matrix<const N: usize> = SMatrix<f64, N, N>;

/// Joint state of an `N`-DOF arm: positions `q [rad]` and velocities `qd [rad/s]`, in `f64` unless
/// `T` says otherwise (a firmware law takes `State<3, f32>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize, T: Real = f64> {
    /// Joint angles `[rad]`.
    pub q: Vector<N, T>,
    /// Joint rates `[rad/s]`.
    pub qd: Vector<N, T>,
}

impl<const N: usize, T: Real> State<N, T> {
    /// The state at rest at `q`.
    pub fn at_rest(q: Vector<N, T>) -> Self {
        State { q, qd: Vector::<N, T>::zeros() }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|x| x.is_finite())
    }
}

/// A rigid manipulator model `B(q) q̈ + C(q, q̇) q̇ + g(q) = τ`.
///
/// Implementors provide `B`, `C` (a Christoffel-symbol factorisation, so that `Ḃ − 2C` is
/// skew-symmetric) and `g`; the rest has default implementations.
pub trait Dynamics<const N: usize> {
    /// Inertia matrix `B(q)` `[kg·m²]`, symmetric positive definite.
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N>;

    /// Coriolis/centripetal matrix `C(q, q̇)` `[kg·m²/s]` built from Christoffel symbols.
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N>;

    /// Gravity torque `g(q)` `[N·m]`.
    fn gravity(&self, q: &Vector<N>) -> Vector<N>;

    /// Bias torque `n(q, q̇) = C(q, q̇) q̇ + g(q)` `[N·m]`.
    fn bias(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.coriolis_matrix(q, qd) * qd + self.gravity(q)
    }

    /// Inverse dynamics `τ = B(q) q̈ + n(q, q̇)` `[N·m]`.
    fn inverse_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        self.mass_matrix(q) * qdd + self.bias(q, qd)
    }

    /// Forward dynamics `q̈ = B⁻¹ (τ − n)` `[rad/s²]` by a Cholesky solve (no explicit inverse).
    ///
    /// Errors name the argument holding a non-finite value (`q`, `qd`, `tau`), or report
    /// [`Error::NotPositiveDefinite`].
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Result<Vector<N>, Error> {
        crate::error::check::all_finite("q", q.as_slice())?;
        crate::error::check::all_finite("qd", qd.as_slice())?;
        crate::error::check::all_finite("tau", tau.as_slice())?;
        let rhs = tau - self.bias(q, qd);
        let chol = self.mass_matrix(q).cholesky().ok_or(Error::NotPositiveDefinite)?;
        Ok(chol.solve(&rhs))
    }
}
