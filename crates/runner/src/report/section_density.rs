//! The report's Figure 6: the densities of the perturbed components, of
//! y_final and of the normal component u·n, with their text.

use super::data::{LevelShots, RunInfo};
use super::fig_density::{DensityFigure, DensityPanel};
use super::gem_view::MESH_SIGMAS;
use super::symbols::{description, symbol};
use super::util::{fmt_g, fmt_opt};
use super::{Built, Canvas, LevelPrediction, ReportError};
use airgem_core::task::Component;

/// The density of u·n the injected noise gives at multiplier `noise`, as
/// (mean, std) in scaled coordinates: exact for Gaussian noise (zero mean,
/// variance noise² nᵀ S⁻¹ Σ S⁻¹ n over the subset); `None` otherwise.
fn normal_prediction(run: &RunInfo, noise: f64) -> Option<(f64, f64)> {
    let cov = run.gaussian_covariance?;
    let s = run.scales;
    let mut var = 0.0;
    for (a, na) in &run.normal {
        for (b, nb) in &run.normal {
            var += na * nb * cov[a.index()][b.index()] / (s[a.index()] * s[b.index()]);
        }
    }
    let sd = noise * var.max(0.0).sqrt();
    (sd.is_finite() && sd > 0.0).then_some((0.0, sd))
}

/// Draw Figure 6 for the level with multiplier `noise`.
pub(crate) fn figure(
    run: &RunInfo,
    canvas: &Canvas,
    noise: f64,
    level_label: &str,
    perturbed: &[Component],
    shots: &LevelShots,
    prediction: &LevelPrediction,
) -> Result<Built, ReportError> {
    let q = run.q_star;
    let mut panels: Vec<DensityPanel> = perturbed
        .iter()
        .zip(&shots.deviations)
        .map(|(c, values)| DensityPanel {
            title: format!("{}, {}", symbol(*c), description(*c)),
            axis: (
                format!("{} − {}*", symbol(*c), symbol(*c)),
                c.unit().to_string(),
            ),
            values: values.clone(),
            reference: format!("q*: {} = {} {}", symbol(*c), fmt_g(q.get(*c), 6), c.unit()),
            normal: None,
            width_hint: {
                let s = (run.sigma[c.index()] * noise).abs();
                if s.is_finite() && s > 0.0 {
                    MESH_SIGMAS * s
                } else {
                    1e-6 * q.get(*c).abs().max(1.0)
                }
            },
        })
        .collect();
    let lin = prediction.linear_std.filter(|s| s.is_finite() && *s > 0.0);
    panels.push(DensityPanel {
        title: "y_final, where the puck stops (ok shots)".to_string(),
        axis: ("y_final − f(q*)".to_string(), "m".to_string()),
        values: shots.y_dev.clone(),
        reference: format!("f(q*) = {} m", fmt_g(run.y_star, 7)),
        normal: lin.map(|s| {
            (
                prediction.mean_shift.unwrap_or(0.0),
                s,
                "linear prediction N(f(q*) + shift, σ_lin²)".to_string(),
            )
        }),
        width_hint: lin.map_or(1e-6, |s| MESH_SIGMAS * s),
    });
    let normal_pred = normal_prediction(run, noise);
    panels.push(DensityPanel {
        title: "u·n, the shots' normal component (all rows)".to_string(),
        axis: ("u·n (scaled coordinates)".to_string(), String::new()),
        values: shots.normal.clone(),
        reference: "q*: u·n = 0".to_string(),
        normal: normal_pred.map(|(m, s)| (m, s, "injected noise N(0, nᵀΣ_u n)".to_string())),
        width_hint: normal_pred.map_or(1e-6, |(_, s)| MESH_SIGMAS * s),
    });
    let mut notes = Vec::new();
    for p in &panels {
        let n = p.values.count;
        if n == 0 {
            notes.push(format!("{}: no values", p.title));
        } else if let (k @ 1.., Some((lo, hi))) = (p.values.beyond, p.values.range) {
            notes.push(format!(
                "{}: {k} of {n} values lie beyond the axis, which shows the bulk (the full range is {} to {} {}); the density is per all {n} values",
                p.title,
                fmt_g(lo, 4),
                fmt_g(hi, 4),
                p.axis.1
            ));
        } else if p.values.hist.is_none() {
            notes.push(format!(
                "{}: {} value(s) without spread, so no density; the value is drawn as a bar",
                p.title, n
            ));
        }
    }
    if lin.is_none() {
        notes.push(
            "no positive linear-prediction std for this level: the normal density is not drawn"
                .to_string(),
        );
    }
    let comp_list = perturbed
        .iter()
        .map(|c| symbol(*c))
        .collect::<Vec<_>>()
        .join(", ");
    let fig = DensityFigure {
        level_label: level_label.to_string(),
        panels,
    };
    let paragraph = format!(
        "Empirical probability densities (histograms normalized to unit area) of {level_label}: one panel for each perturbed component \
({comps}; all {n} shots, since q is drawn before the shot is evaluated) as deviations from q*, one for y_final − f(q*) over the {nok} ok \
shots, and one for the normal component u·n of every row (u = (q − q*)/s in the scaled coordinates of the GEM subset, n its unit normal: \
the part of the deviation that changes the goal). The red dashed line is the value at q*. On y_final the green curve is the \
linear-prediction density N(f(q*) + shift, σ_lin²) with shift = {shift} m (`complete_mean_shift`) and σ_lin = {ls} m (`linear_std`, \
√(gᵀΣg)); on u·n it is {normal}. Corresponds to thesis Figure 6 (which has no u·n panel).",
        comps = if comp_list.is_empty() { "none".to_string() } else { comp_list },
        n = shots.present,
        nok = shots.ok,
        shift = fmt_opt(prediction.mean_shift, 4),
        ls = fmt_opt(prediction.linear_std, 4),
        normal = match normal_pred {
            Some((_, s)) => format!(
                "the density the injected Gaussian noise gives it, N(0, nᵀΣ_u n) with std {} (Σ_u = S⁻¹ΣS⁻¹)",
                fmt_g(s, 4)
            ),
            None => "not drawn: only Gaussian noise gives u·n a normal density known in advance".to_string(),
        },
    );
    canvas.build(
        &fig,
        Some("Figure 6"),
        format!("Densities of the perturbed components, of y_final and of u·n, {level_label}"),
        paragraph,
        notes,
    )
}
