//! Which components the GEM view (Figures 4-5) draws, and the view itself.
//!
//! The view follows the experiment's GEM subset: three components are drawn
//! as a 3-D view with the tangent plane, two as a 2-D view with the tangent
//! line, one as no view at all (the GEM of one component is the point q*).
//! Of a larger subset the three components of largest scaled sensitivity
//! |g_s,i| = |s_i ∂f/∂q_i| are drawn, unless the manifest's
//! `report.gem_view` names three.

use super::data::RunInfo;
use super::symbols::symbol;
use airgem_core::task::{Component, N_TASK};

/// Half-width of the plane mesh (SI units) when a component's sigma is zero.
pub(crate) const ZERO_SIGMA_HALF_WIDTH: f64 = 1e-3;
/// Mesh half-width in multiples of the level's sigma.
pub(crate) const MESH_SIGMAS: f64 = 3.0;

/// The note of a one-component subset (in the figures and the report).
pub(crate) const POINT_NOTE: &str =
    "one perturbed component: the GEM is the point q*, there is no plane";

/// Why a 3-D view draws its three components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    /// They are the whole GEM subset.
    Subset,
    /// The largest |g_s,i| of a subset of this many components.
    Largest(usize),
    /// The manifest's `report.gem_view` names them.
    Named,
}

/// The components the GEM view draws, each list in task order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Selection {
    /// A subset of one component (or none): no view.
    Point(Option<Component>),
    /// A 2-D view with the tangent line.
    Line([Component; 2]),
    /// A 3-D view with the tangent plane.
    Plane([Component; 3], Source),
}

/// Choose the drawn components from the GEM `subset` (task order), its
/// scaled gradient `g_s` (m per unit of u, in subset order) and the
/// manifest's `report.gem_view`. A larger subset draws the three of largest
/// |g_s,i|, ties going to the earlier component in task order; `named` wins
/// when it lies inside the subset (the manifest parser checks that).
pub(crate) fn select(
    subset: &[Component],
    g_s: &[f64],
    named: Option<[Component; 3]>,
) -> Selection {
    match subset {
        [] => Selection::Point(None),
        [c] => Selection::Point(Some(*c)),
        [a, b] => Selection::Line([*a, *b]),
        [a, b, c] => Selection::Plane([*a, *b, *c], Source::Subset),
        _ => {
            if let Some(v) = named.filter(|v| v.iter().all(|c| subset.contains(c))) {
                return Selection::Plane(v, Source::Named);
            }
            let mut order: Vec<usize> = (0..subset.len()).collect();
            let size = |i: usize| g_s.get(i).map_or(0.0, |v| v.abs()).max(0.0);
            // Stable: equal sizes keep task order; NaN counts as 0.
            order.sort_by(|&i, &j| size(j).total_cmp(&size(i)));
            let mut top = [subset[order[0]], subset[order[1]], subset[order[2]]];
            top.sort();
            Selection::Plane(top, Source::Largest(subset.len()))
        }
    }
}

/// Split three components into the two horizontal axes (task order) and the
/// vertical one the tangent plane is solved for: the component along which
/// the noise moves f most, |∂f/∂q_i| σ_i (SI gradient, σ at multiplier 1),
/// ties going to the later one in task order (so the thesis's view solves
/// for y_P0 as its eq (29) does).
pub(crate) fn plane_axes(
    comps: [Component; 3],
    gradient: &[f64; N_TASK],
    sigma: &[f64; N_TASK],
) -> ([Component; 2], Component) {
    let weight = |c: Component| {
        let w = (gradient[c.index()] * sigma[c.index()]).abs();
        if w.is_finite() {
            w
        } else {
            0.0
        }
    };
    let mut v = 2;
    for i in [1, 0] {
        if weight(comps[i]) > weight(comps[v]) {
            v = i;
        }
    }
    let h: Vec<Component> = comps.iter().copied().filter(|c| *c != comps[v]).collect();
    ([h[0], h[1]], comps[v])
}

/// One drawn axis: a component and its values at q*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Axis {
    /// The component.
    pub c: Component,
    /// ∂f/∂q_c at q*, m per SI unit.
    pub g: f64,
    /// q*_c, SI.
    pub q0: f64,
    /// Mesh (or line) half-width along the axis, SI: 3σ of the level.
    pub half: f64,
}

impl Axis {
    fn of(run: &RunInfo, noise: f64, c: Component) -> Axis {
        let s = run.sigma[c.index()] * noise;
        Axis {
            c,
            g: run.gradient[c.index()],
            q0: run.q_star.get(c),
            half: if s.is_finite() && s != 0.0 {
                MESH_SIGMAS * s.abs()
            } else {
                ZERO_SIGMA_HALF_WIDTH
            },
        }
    }

    /// Whether the level perturbs this component (else the half-width is
    /// [`ZERO_SIGMA_HALF_WIDTH`]).
    pub fn perturbed(run: &RunInfo, noise: f64, c: Component) -> bool {
        let s = run.sigma[c.index()] * noise;
        s.is_finite() && s != 0.0
    }
}

/// The GEM view of one level.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum GemView {
    /// No view; the sentence says why.
    None(String),
    /// 2-D: x and y axes, the tangent line g_x Δx + g_y Δy = 0.
    Line([Axis; 2]),
    /// 3-D: horizontal x, z and vertical y axes, the tangent plane solved
    /// for y: Δy = −(g_x Δx + g_z Δz) / g_y.
    Plane {
        /// The two horizontal axes (plotters' x and z) and the vertical one.
        axes: [Axis; 3],
        /// Why these three.
        source: Source,
    },
}

impl GemView {
    /// The view of `run` at the level with multiplier `noise`.
    pub fn of(run: &RunInfo, noise: f64) -> GemView {
        match select(&run.subset, &run.scaled_gradient, run.gem_view) {
            Selection::Point(c) => GemView::None(match c {
                Some(c) => format!("{POINT_NOTE} (the GEM subset is {} alone)", symbol(c)),
                None => "the GEM subset is empty: there is no GEM view".to_string(),
            }),
            Selection::Line([a, b]) => {
                GemView::Line([Axis::of(run, noise, a), Axis::of(run, noise, b)])
            }
            Selection::Plane(comps, source) => {
                let ([x, z], y) = plane_axes(comps, &run.gradient, &run.sigma);
                GemView::Plane {
                    axes: [
                        Axis::of(run, noise, x),
                        Axis::of(run, noise, z),
                        Axis::of(run, noise, y),
                    ],
                    source,
                }
            }
        }
    }

    /// The drawn axes (horizontal ones first for a plane).
    pub fn axes(&self) -> &[Axis] {
        match self {
            GemView::None(_) => &[],
            GemView::Line(a) => a,
            GemView::Plane { axes, .. } => axes,
        }
    }

    /// The drawn components in task order, e.g. `(κ_O, κ_A, y_P0)`.
    pub fn components(&self) -> String {
        let mut c: Vec<Component> = self.axes().iter().map(|a| a.c).collect();
        c.sort();
        format!(
            "({})",
            c.iter().map(|c| symbol(*c)).collect::<Vec<_>>().join(", ")
        )
    }

    /// Whether the tangent line or plane can be drawn: for a plane the
    /// derivative along the vertical axis must be non-zero, for a line one
    /// of the two; every derivative finite.
    pub fn tangent_ok(&self) -> bool {
        let finite = self.axes().iter().all(|a| a.g.is_finite());
        finite
            && match self {
                GemView::None(_) => false,
                GemView::Line([a, b]) => a.g != 0.0 || b.g != 0.0,
                GemView::Plane { axes, .. } => axes[2].g != 0.0,
            }
    }

    /// The tangent plane's vertical deviation at horizontal deviations
    /// (dx, dz), SI (the corrected eq (29)); 0 for other views.
    pub fn plane(&self, dx: f64, dz: f64) -> f64 {
        match self {
            GemView::Plane { axes, .. } => -(axes[0].g * dx + axes[1].g * dz) / axes[2].g,
            _ => 0.0,
        }
    }

    /// The equation of the tangent line or plane with its SI derivatives.
    pub fn equation(&self) -> String {
        let d = |a: &Axis| format!("∂f/∂{} = {}", symbol(a.c), super::util::fmt_g(a.g, 6));
        match self {
            GemView::None(why) => why.clone(),
            GemView::Line([a, b]) => format!(
                "∂f/∂{x} Δ{x} + ∂f/∂{y} Δ{y} = 0 with {} and {} (SI, from `derived.gradient`)",
                d(a),
                d(b),
                x = symbol(a.c),
                y = symbol(b.c)
            ),
            GemView::Plane { axes: [x, z, y], .. } => format!(
                "Δ{v} = −(∂f/∂{a} Δ{a} + ∂f/∂{b} Δ{b}) / (∂f/∂{v}) with {}, {}, {} (SI, from `derived.gradient`)",
                d(x),
                d(z),
                d(y),
                v = symbol(y.c),
                a = symbol(x.c),
                b = symbol(z.c)
            ),
        }
    }

    /// The equation in a figure's footer: short symbols, SI derivatives.
    pub fn short_equation(&self) -> String {
        let g = |a: &Axis| super::util::fmt_g(a.g, 6);
        match self {
            GemView::None(why) => why.clone(),
            GemView::Line([a, b]) => format!(
                "line: g₁ Δ{} + g₂ Δ{} = 0, (g₁, g₂) = ∂f/∂q = ({}, {}) SI",
                symbol(a.c),
                symbol(b.c),
                g(a),
                g(b)
            ),
            GemView::Plane {
                axes: [x, z, y], ..
            } => format!(
                "plane: Δ{} = −(g₁ Δ{} + g₂ Δ{}) / g₃, (g₁, g₂, g₃) = ∂f/∂q = ({}, {}, {}) SI",
                symbol(y.c),
                symbol(x.c),
                symbol(z.c),
                g(x),
                g(z),
                g(y)
            ),
        }
    }

    /// Why these components are drawn, one sentence (empty when they are
    /// the whole subset).
    pub fn why(&self) -> String {
        match self {
            GemView::Plane {
                source: Source::Largest(k),
                ..
            } => format!(
                "The GEM subset has {k} components; the view draws the three of largest scaled sensitivity |g_s,i| = |s_i ∂f/∂q_i| (the manifest's `report.gem_view` can name others)."
            ),
            GemView::Plane {
                source: Source::Named,
                ..
            } => "The manifest's `report.gem_view` names these three components of the GEM subset.".to_string(),
            _ => String::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Component::*;

    #[test]
    fn small_subsets_are_drawn_whole() {
        assert_eq!(select(&[], &[], None), Selection::Point(None));
        assert_eq!(select(&[CA], &[1.0], None), Selection::Point(Some(CA)));
        assert_eq!(
            select(&[CO, CA], &[0.1, 2.0], None),
            Selection::Line([CO, CA])
        );
        assert_eq!(
            select(&[KappaO, KappaA, YP0], &[1.0, 2.0, 3.0], None),
            Selection::Plane([KappaO, KappaA, YP0], Source::Subset)
        );
    }

    #[test]
    fn larger_subsets_draw_the_three_most_sensitive_in_task_order() {
        let all = Component::ALL;
        let g = [0.5, -3.0, 0.1, 2.0, -0.2, 0.05, 1.0];
        assert_eq!(
            select(&all, &g, None),
            Selection::Plane([CO, CA, YP0], Source::Largest(7))
        );
        // Ties go to the earlier component in task order; NaN counts as 0.
        let g = [1.0, f64::NAN, 1.0, 1.0, 1.0, 0.0, 0.0];
        assert_eq!(
            select(&all, &g, None),
            Selection::Plane([KappaO, KappaA, CA], Source::Largest(7))
        );
        let four = [KappaO, CO, KappaA, YP0];
        assert_eq!(
            select(&four, &[-4.0, 1.0, 3.0, -2.0], None),
            Selection::Plane([KappaO, KappaA, YP0], Source::Largest(4))
        );
        // A named view wins.
        assert_eq!(
            select(&four, &[-4.0, 1.0, 3.0, -2.0], Some([KappaO, CO, YP0])),
            Selection::Plane([KappaO, CO, YP0], Source::Named)
        );
    }

    #[test]
    fn the_plane_is_solved_for_the_component_the_noise_moves_most() {
        let mut g = [0.0; N_TASK];
        let mut s = [0.0; N_TASK];
        // The thesis run: unit scale, sigma 1e-4 on each.
        g[KappaO.index()] = 0.24;
        g[KappaA.index()] = 0.68;
        g[YP0.index()] = 5.5;
        for c in [KappaO, KappaA, YP0] {
            s[c.index()] = 1e-4;
        }
        assert_eq!(
            plane_axes([KappaO, KappaA, YP0], &g, &s),
            ([KappaO, KappaA], YP0)
        );
        // A larger sigma on kappa_a makes it the vertical axis.
        s[KappaA.index()] = 1e-2;
        assert_eq!(
            plane_axes([KappaO, KappaA, YP0], &g, &s),
            ([KappaO, YP0], KappaA)
        );
        // Ties go to the later component.
        let t = plane_axes([KappaO, CO, CA], &[1.0; N_TASK], &[1.0; N_TASK]);
        assert_eq!(t, ([KappaO, CO], CA));
    }
}
