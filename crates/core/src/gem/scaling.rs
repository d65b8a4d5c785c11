//! Dimensionless coordinates u_i = (q_i - q*_i) / s_i for the GEM geometry.
//!
//! The normal and tangent directions of a manifold depend on how the axes
//! are scaled (the components have different units), so the scale is always
//! stated. `nominal` (s_i = |q*_i|, operating-point scaling) is the default.

use crate::task::{Component, N_TASK};
use std::fmt;

/// How to scale the task axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Scaling {
    /// s_i = |q*_i| (relative deviations); the default.
    #[default]
    Nominal,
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

impl Scaling {
    /// Parse `nominal`, `sigma` or `unit`.
    pub fn parse_name(s: &str) -> Result<Scaling, String> {
        match s {
            "nominal" => Ok(Scaling::Nominal),
            "sigma" => Ok(Scaling::Sigma),
            "unit" => Ok(Scaling::Unit),
            other => Err(format!(
                "unknown scaling '{other}' (expected nominal, sigma, unit or a list of 7 numbers)"
            )),
        }
    }

    /// The scale vector s for operating point `q_star` and noise stds `sigma`,
    /// checked on the components in `subset` (others may be zero).
    pub fn resolve(
        &self,
        q_star: &[f64; N_TASK],
        sigma: &[f64; N_TASK],
        subset: &[Component],
    ) -> Result<[f64; N_TASK], ScaleError> {
        let s: [f64; N_TASK] = match self {
            Scaling::Nominal => q_star.map(f64::abs),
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
}
