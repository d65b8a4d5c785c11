//! Dimensionless coordinates u_i = (q_i - q*_i) / s_i for the GEM geometry.
//!
//! The normal and tangent directions of a manifold depend on how the axes
//! are scaled (the components have different units, and a GEM's geometry is
//! not invariant under a change of coordinates: Cusumano & Cesari 2006,
//! Cusumano & Dingwell 2013), so the scale is always stated. What each
//! scaling means for the geometry:
//!
//! * `nominal` (the default), s_i = |q*_i|: u is the relative deviation, so
//!   the sensitivity is the elasticity-like dy per 100 % change of each
//!   parameter. Natural for ratio-scale quantities with a true zero
//!   (stiffness, damping, distance); for an angle, whose zero is a choice of
//!   reference direction, the scale changes with that choice and vanishes as
//!   theta* -> 0.
//! * `nominal_angles_rad`: s_i = |q*_i| for stiffness, damping and y_p0, and
//!   s_i = 1 rad for theta_o0 and theta_a0. The angles' scale no longer
//!   depends on where their zero is; the others are as in `nominal`.
//! * `sigma`, s_i = the noise std of component i: u is in units of the
//!   injected noise, so isotropic noise is isotropic in u and the normal
//!   weighs each component by how much its noise moves f.
//! * `unit`, s_i = 1 SI unit: raw units (what the thesis plotted), so the
//!   geometry mixes N m/rad, N m s/rad, rad and m.
//! * An explicit vector of scales, SI units.
//!
//! Each task says how its components take the nominal scalings
//! ([`crate::task::NominalScale`]); the plane task's puck coordinates share the puck's
//! distance |P0|, which does not vanish on an axis.

use crate::task::{Component, TaskSpec, N_TASK};
use std::fmt;

/// How to scale the task axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Scaling {
    /// s_i = |q*_i| (relative deviations); the default.
    #[default]
    Nominal,
    /// s_i = |q*_i| for stiffness, damping and y_p0, s_i = 1 rad for the rest
    /// angles theta_o0 and theta_a0 (whose zero is arbitrary).
    NominalAnglesRad,
    /// s_i = the noise standard deviation of component i.
    Sigma,
    /// s_i = 1 in SI units (raw units, what the thesis plotted).
    Unit,
    /// An explicit scale per component, SI units.
    Explicit([f64; N_TASK]),
}

impl fmt::Display for Scaling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Scaling::Nominal => f.write_str("nominal"),
            Scaling::NominalAnglesRad => f.write_str("nominal_angles_rad"),
            Scaling::Sigma => f.write_str("sigma"),
            Scaling::Unit => f.write_str("unit"),
            Scaling::Explicit(s) => write!(f, "explicit{s:?}"),
        }
    }
}

/// A scale that cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("scale of {component} is {value} ({scaling} scaling): scales must be finite and non-zero")]
pub struct ScaleError {
    /// The component whose scale is bad.
    pub component: Component,
    /// The scale value.
    pub value: f64,
    /// Which scaling produced it.
    pub scaling: String,
}

/// A scale that cannot be used, for any task ([`Scaling::resolve_for`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("scale of {component} is {value} ({scaling} scaling): scales must be finite and non-zero")]
pub struct TaskScaleError {
    /// The name of the component whose scale is bad.
    pub component: &'static str,
    /// The scale value.
    pub value: f64,
    /// Which scaling produced it.
    pub scaling: String,
}

/// Error for a scaling name that is not one of [`Scaling::NAMED`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown scaling '{0}': expected nominal, nominal_angles_rad, sigma or unit")]
pub struct UnknownScaling(pub String);

impl Scaling {
    /// The scalings that have a name, in the order of the documentation
    /// (the names [`Scaling::parse_name`] accepts, and the manifest
    /// schema's list).
    pub const NAMED: [Scaling; 4] = [
        Scaling::Nominal,
        Scaling::NominalAnglesRad,
        Scaling::Sigma,
        Scaling::Unit,
    ];

    /// Parse `nominal`, `nominal_angles_rad`, `sigma` or `unit`.
    pub fn parse_name(s: &str) -> Result<Scaling, UnknownScaling> {
        Scaling::NAMED
            .into_iter()
            .find(|n| n.to_string() == s)
            .ok_or_else(|| UnknownScaling(s.to_string()))
    }

    /// The scale vector s (SI units per unit of u) for operating point
    /// `q_star` and noise standard deviations `sigma` (SI; for uniform01 noise
    /// that is width / sqrt 12, not the width), checked on the components in
    /// `subset` (others may be zero).
    pub fn resolve(
        &self,
        q_star: &[f64; N_TASK],
        sigma: &[f64; N_TASK],
        subset: &[Component],
    ) -> Result<[f64; N_TASK], ScaleError> {
        let s: [f64; N_TASK] = match self {
            Scaling::Nominal => q_star.map(f64::abs),
            Scaling::NominalAnglesRad => std::array::from_fn(|i| match Component::ALL[i] {
                Component::ThetaO0 | Component::ThetaA0 => 1.0,
                _ => q_star[i].abs(),
            }),
            Scaling::Sigma => *sigma,
            Scaling::Unit => [1.0; N_TASK],
            Scaling::Explicit(s) => *s,
        };
        for &c in subset {
            let v = s[c.index()];
            if !v.is_finite() || v == 0.0 {
                return Err(ScaleError {
                    component: c,
                    value: v,
                    scaling: self.to_string(),
                });
            }
        }
        Ok(s)
    }

    /// [`Scaling::resolve`] for any task: the scale vector (n) of the
    /// named scalings from the task's own rules ([`crate::task::NominalScale`]), at
    /// `q_star` with noise standard deviations `sigma` (n, SI), checked on
    /// the components `subset` (positions in q). An explicit vector must
    /// have n entries (`explicit`, which replaces [`Scaling::Explicit`],
    /// the line task's 7).
    pub fn resolve_for(
        &self,
        spec: &'static TaskSpec,
        q_star: &[f64],
        sigma: &[f64],
        explicit: Option<&[f64]>,
        subset: &[usize],
    ) -> Result<Vec<f64>, TaskScaleError> {
        let s: Vec<f64> = match (self, explicit) {
            (_, Some(e)) => e.to_vec(),
            (Scaling::Nominal, None) => spec.nominal_scales(q_star, false),
            (Scaling::NominalAnglesRad, None) => spec.nominal_scales(q_star, true),
            (Scaling::Sigma, None) => sigma.to_vec(),
            (Scaling::Unit, None) => vec![1.0; spec.n()],
            (Scaling::Explicit(e), None) => e.to_vec(),
        };
        for &i in subset {
            let v = s.get(i).copied().unwrap_or(f64::NAN);
            if !v.is_finite() || v == 0.0 {
                return Err(TaskScaleError {
                    component: spec.components[i].name,
                    value: v,
                    scaling: if explicit.is_some() {
                        format!("explicit{s:?}")
                    } else {
                        self.to_string()
                    },
                });
            }
        }
        Ok(s)
    }
}
