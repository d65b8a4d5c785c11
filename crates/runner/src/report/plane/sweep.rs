//! The plane task's sweep plots: each rest-point component's Monte-Carlo
//! standard deviation, and the distance's, against the noise multiplier,
//! with the linear and O(ε⁴) predictions and 95% bands (drawn for runs of
//! two or more levels), and the stick/slide and bounce shares per level
//! where they vary.

use super::rows::Regimes;
use crate::analysis::goal_stats::Cov2;
use crate::analysis::level::{Interval, LevelSummary};
use crate::report::fig_sweep::{Look, Marker, RefLine, SweepFigure, SweepPanel, SweepSeries};
use crate::report::plot;
use crate::report::sweep::{self, band, panel, series};

/// Basenames of the sweep plots of the plane task.
pub const PLANE_SWEEP_FIGURES: [&str; 3] = ["sweep_goal_x", "sweep_goal_y", "sweep_distance"];

/// Basename of the stick/slide and bounce figure (drawn where they vary).
pub const PLANE_REGIMES_FIGURE: &str = "plane_regimes";

/// Simpson intervals (even) of the mean distance's angular integral.
const ANGLES: usize = 256;

/// The mean and standard deviation of |e| for a zero-mean Gaussian e with
/// covariance `c` (xx, xy, yy): with eigenvalues λ1, λ2, E|e| = √(π/2) ·
/// (1/2π) ∫ √(λ1 cos²φ + λ2 sin²φ) dφ and E|e|² = λ1 + λ2. `None` unless
/// `c` is finite and positive semi-definite.
pub(crate) fn gaussian_distance(c: Cov2) -> Option<(f64, f64)> {
    let (a, b, d) = (c[0], c[1], c[2]);
    if !(a.is_finite() && b.is_finite() && d.is_finite()) {
        return None;
    }
    let mean = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (mean + r, (mean - r).max(0.0));
    if l1 < 0.0 || mean - r < -1e-12 * l1.abs() {
        return None;
    }
    // The integrand's average over the full turn is its average over a
    // quarter, where it is smooth: Simpson's rule.
    let h = std::f64::consts::FRAC_PI_2 / ANGLES as f64;
    let f = |phi: f64| (l1 * phi.cos().powi(2) + l2 * phi.sin().powi(2)).sqrt();
    let simpson = (0..=ANGLES)
        .map(|k| {
            let w = if k == 0 || k == ANGLES {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(k as f64 * h)
        })
        .sum::<f64>()
        * h
        / 3.0;
    let avg = simpson / std::f64::consts::FRAC_PI_2;
    let m = (std::f64::consts::PI / 2.0).sqrt() * avg;
    Some((m, (l1 + l2 - m * m).max(0.0).sqrt()))
}

/// The finite values of `f` against the noise multiplier (the line
/// sweep's [`sweep::pts`], which plots every value it is given).
fn pts(rows: &[LevelSummary], f: impl Fn(&LevelSummary) -> Option<f64>) -> Vec<(f64, f64)> {
    sweep::pts(rows, |r| f(r).filter(|y| y.is_finite()))
}

/// A ratio panel with its reference line at 1.
fn ratio_panel(title: &str, series: Vec<SweepSeries>) -> SweepPanel {
    let mut p = panel(title, "ratio [-]", false, series);
    p.y_include = vec![1.0];
    p.lines = vec![RefLine {
        y: 1.0,
        label: "ratio 1: the prediction is exact".to_string(),
        color: plot::C_GREY,
    }];
    p
}

/// √ of a predicted variance, if it is a positive finite number.
fn root(v: f64) -> Option<f64> {
    (v.is_finite() && v > 0.0).then(|| v.sqrt())
}

/// `v / p` and `ci / p` for a positive prediction `p`.
fn over(v: Option<f64>, p: Option<f64>) -> Option<f64> {
    v.zip(p).map(|(v, p)| v / p)
}

fn over_ci(ci: Interval, p: Option<f64>) -> Interval {
    ci.zip(p).map(|((lo, hi), p)| (lo / p, hi / p))
}

/// The sweep plots, with their report titles and paragraphs: the two
/// components (`names`, e.g. `x_final`) and the distance.
pub(crate) fn figures(
    names: [&str; 2],
    rows: &[LevelSummary],
) -> Vec<(SweepFigure, String, String)> {
    let mut out: Vec<(SweepFigure, String, String)> = (0..2)
        .map(|j| component(j, names[j], PLANE_SWEEP_FIGURES[j], rows))
        .collect();
    out.push(distance(rows));
    out
}

/// The predicted variance of component `j` (0: xx, 1: yy) of a covariance.
fn diag(c: Cov2, j: usize) -> f64 {
    c[2 * j]
}

fn component(
    j: usize,
    name: &str,
    basename: &'static str,
    rows: &[LevelSummary],
) -> (SweepFigure, String, String) {
    let mc = |r: &LevelSummary| r.goal.as_ref().and_then(|g| g.error[j].std);
    let mc_ci = |r: &LevelSummary| r.goal.as_ref().and_then(|g| g.error[j].std_ci);
    let lin = |r: &LevelSummary| r.goal.as_ref().and_then(|g| root(diag(g.linear_cov, j)));
    let comp = |r: &LevelSummary| r.goal.as_ref().and_then(|g| root(diag(g.complete_cov, j)));
    let pair = if j == 0 { "xx" } else { "yy" };
    let mut rl = series(
        &format!("Monte Carlo std / linear √(J Σ Jᵀ)_{pair}"),
        pts(rows, |r| over(mc(r), lin(r))),
        plot::C_RED,
        Look::Bold(Marker::Circle),
    );
    rl.band = band(rows, |r| over_ci(mc_ci(r), lin(r)));
    let mut rc = series(
        &format!("Monte Carlo std / O(ε⁴) √cov_{pair}"),
        pts(rows, |r| over(mc(r), comp(r))),
        plot::C_BLUE,
        Look::Measured(Marker::Triangle),
    );
    rc.band = band(rows, |r| over_ci(mc_ci(r), comp(r)));
    let ratios = ratio_panel(
        &format!("Monte-Carlo std of {name} over the predictions"),
        vec![rl, rc],
    );
    let mut m = series(
        &format!("Monte Carlo std of {name} (ok shots)"),
        pts(rows, mc),
        plot::C_BLUE,
        Look::Measured(Marker::Circle),
    );
    m.band = band(rows, mc_ci);
    let absolute = panel(
        "Absolute values",
        &format!("std of {name} [m]"),
        true,
        vec![
            m,
            series(
                &format!("linear √(J Σ Jᵀ)_{pair}"),
                pts(rows, lin),
                plot::C_RED,
                Look::Line,
            ),
            series(
                &format!("O(ε⁴) √cov_{pair}"),
                pts(rows, comp),
                plot::C_GREEN,
                Look::Dashed,
            ),
        ],
    );
    (
        SweepFigure {
            name: basename,
            panels: vec![(ratios, 3), (absolute, 2)],
        },
        format!("Spread of {name} against the noise level"),
        format!(
            "Top: the Monte-Carlo standard deviation of the rest point's {name} over the ok shots of each level, divided by the \
linear prediction √(J Σ Jᵀ)_{pair} and by the prediction complete to O(ε⁴) (third and fourth derivatives, the noise's mean, \
skewness and kurtosis), against the noise multiplier; the bands are 95% confidence intervals (the fourth-moment interval of the \
sample variance, over the prediction). A ratio of 1 means the prediction is exact; where the linear ratio (thick red, beneath) leaves 1, \
the curvature of the rest point as a function of q matters at that noise. Bottom: the absolute values on log-log axes."
        ),
    )
}

fn distance(rows: &[LevelSummary]) -> (SweepFigure, String, String) {
    let pred = |r: &LevelSummary, complete: bool| {
        r.goal.as_ref().and_then(|g| {
            gaussian_distance(if complete {
                g.complete_cov
            } else {
                g.linear_cov
            })
        })
    };
    let lin_std = |r: &LevelSummary| pred(r, false).map(|p| p.1).filter(|v| *v > 0.0);
    let comp_std = |r: &LevelSummary| pred(r, true).map(|p| p.1).filter(|v| *v > 0.0);
    let mut rl = series(
        "Monte Carlo std / linear prediction",
        pts(rows, |r| over(r.std_goal_error, lin_std(r))),
        plot::C_RED,
        Look::Bold(Marker::Circle),
    );
    rl.band = band(rows, |r| over_ci(r.std_goal_error_ci, lin_std(r)));
    let mut rc = series(
        "Monte Carlo std / O(ε⁴) prediction",
        pts(rows, |r| over(r.std_goal_error, comp_std(r))),
        plot::C_BLUE,
        Look::Measured(Marker::Triangle),
    );
    rc.band = band(rows, |r| over_ci(r.std_goal_error_ci, comp_std(r)));
    let ratios = ratio_panel(
        "Monte-Carlo std of the distance to the target over the predictions",
        vec![rl, rc],
    );
    let mut sd = series(
        "Monte Carlo std of the distance",
        pts(rows, |r| r.std_goal_error),
        plot::C_BLUE,
        Look::Measured(Marker::Circle),
    );
    sd.band = band(rows, |r| r.std_goal_error_ci);
    let mean = series(
        "Monte Carlo mean distance",
        pts(rows, |r| r.mean_goal_error),
        plot::C_PURPLE,
        Look::Measured(Marker::Square),
    );
    let absolute = panel(
        "Absolute values",
        "distance to the target [m]",
        true,
        vec![
            sd,
            mean,
            series(
                "linear prediction: std",
                pts(rows, lin_std),
                plot::C_RED,
                Look::Line,
            ),
            series(
                "linear prediction: mean",
                pts(rows, |r| pred(r, false).map(|p| p.0)),
                plot::C_ORANGE,
                Look::Line,
            ),
            series(
                "O(ε⁴) prediction: std",
                pts(rows, comp_std),
                plot::C_GREEN,
                Look::Dashed,
            ),
        ],
    );
    (
        SweepFigure {
            name: PLANE_SWEEP_FIGURES[2],
            panels: vec![(ratios, 3), (absolute, 3)],
        },
        "Distance of the rest point from the target against the noise level".to_string(),
        "Top: the Monte-Carlo standard deviation of the distance |(x_final, y_final) − (x_T, y_T)| (`goal_error`) over the ok shots \
of each level, divided by its prediction, against the noise multiplier, with 95% bands (the fourth-moment interval of the sample \
variance, over the prediction). The predictions are the distance's standard deviation for a Gaussian rest-point error centred on the \
target with the linear covariance J Σ Jᵀ, or with the O(ε⁴) covariance (the predicted mean shift, of higher order, is left out): \
with its eigenvalues λ1, λ2, E|e| = √(π/2) · (1/2π)∫√(λ1 cos²φ + λ2 sin²φ) dφ and E|e|² = λ1 + λ2. Bottom: the standard \
deviation and the mean of the distance with these predictions, on log-log axes."
            .to_string(),
    )
}

/// Whether the regimes vary: some ok shot stuck and another slid, or two
/// ok shots met the rails a different number of times (at any level).
pub(crate) fn regimes_vary(regimes: &[Regimes]) -> bool {
    let stick: u64 = regimes.iter().map(|r| r.stick).sum();
    let slide: u64 = regimes.iter().map(|r| r.slide).sum();
    let mut counts: Vec<u32> = regimes
        .iter()
        .flat_map(|r| r.bounces.keys().copied())
        .collect();
    counts.sort_unstable();
    counts.dedup();
    (stick > 0 && slide > 0) || counts.len() > 1
}

/// `plane_regimes`: the share of each level's ok shots that stuck, and
/// per number of bounces.
pub(crate) fn regimes_figure(
    rows: &[LevelSummary],
    regimes: &[Regimes],
) -> (SweepFigure, String, String) {
    let share = |f: &dyn Fn(&Regimes) -> u64| -> Vec<(f64, f64)> {
        rows.iter()
            .zip(regimes)
            .filter(|(_, g)| g.ok() > 0)
            .map(|(r, g)| (r.noise, f(g) as f64 / g.ok() as f64))
            .collect()
    };
    let mut all = vec![series(
        "contact stuck (stick)",
        share(&|g| g.stick),
        plot::BLACK_RGB,
        Look::Bold(Marker::Circle),
    )];
    let mut counts: Vec<u32> = regimes
        .iter()
        .flat_map(|g| g.bounces.keys().copied())
        .collect();
    counts.sort_unstable();
    counts.dedup();
    for (i, b) in counts.iter().enumerate() {
        all.push(series(
            &if *b == 1 {
                "1 bounce off the rails".to_string()
            } else {
                format!("{b} bounces off the rails")
            },
            share(&|g| g.bounces.get(b).copied().unwrap_or(0)),
            plot::MANY[i % plot::MANY.len()],
            Look::Measured(Marker::ALL[(i + 1) % Marker::ALL.len()]),
        ));
    }
    let mut p = panel(
        "Share of the ok shots per contact and rail regime",
        "share of the level's ok shots [-]",
        false,
        all,
    );
    p.y_include = vec![0.0, 1.0];
    (
        SweepFigure {
            name: PLANE_REGIMES_FIGURE,
            panels: vec![(p, 4)],
        },
        "Stick/slide and rail bounces against the noise level".to_string(),
        "The share of each level's ok shots whose contact stuck (the puck leaves rolling on the mallet) rather than slid, and the \
share per number of bounces off the rails, against the noise multiplier (logarithmic x-axis); the counts are in the table \"Contact \
and rails\". The rest point is smooth within one regime; a change of regime is a kink, so the linear and O(ε⁴) predictions, taken at \
q*, describe only the shots in q*'s regime."
            .to_string(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_of_an_isotropic_gaussian_is_rayleigh() {
        // Rayleigh(σ): mean σ√(π/2), variance (4 − π)/2 σ².
        let (m, s) = gaussian_distance([4.0, 0.0, 4.0]).unwrap();
        assert!((m - 2.0 * (std::f64::consts::PI / 2.0).sqrt()).abs() < 1e-12);
        assert!((s - 2.0 * ((4.0 - std::f64::consts::PI) / 2.0).sqrt()).abs() < 1e-12);
        // One direction only: |N(0, λ)| is half-normal, mean √(2λ/π).
        let (m, s) = gaussian_distance([0.0, 0.0, 9.0]).unwrap();
        assert!((m - 3.0 * (2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-9);
        assert!((s - 3.0 * (1.0 - 2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-9);
        assert!(gaussian_distance([1.0, 2.0, 1.0]).is_none());
        assert!(gaussian_distance([f64::NAN, 0.0, 1.0]).is_none());
    }
}
