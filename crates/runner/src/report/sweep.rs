//! The sweep plots: the per-level summary against the noise multiplier,
//! with 95% intervals as bands.

use super::data::RunInfo;
use super::fig_sweep::{Look, Marker, RefLine, SweepFigure, SweepPanel, SweepSeries};
use super::plot;
use super::symbols::symbol;
use crate::analysis::level::{Interval, LevelSummary};

pub(crate) fn pts(
    rows: &[LevelSummary],
    f: impl Fn(&LevelSummary) -> Option<f64>,
) -> Vec<(f64, f64)> {
    rows.iter()
        .filter_map(|r| f(r).map(|y| (r.noise, y)))
        .collect()
}

pub(crate) fn band(
    rows: &[LevelSummary],
    f: impl Fn(&LevelSummary) -> Interval,
) -> Vec<(f64, f64, f64)> {
    rows.iter()
        .filter_map(|r| f(r).map(|(lo, hi)| (r.noise, lo, hi)))
        .collect()
}

pub(crate) fn series(
    label: &str,
    points: Vec<(f64, f64)>,
    color: plot::Rgb,
    look: Look,
) -> SweepSeries {
    SweepSeries {
        label: label.to_string(),
        points,
        band: Vec::new(),
        color,
        look,
    }
}

pub(crate) fn panel(
    title: &str,
    y_desc: &str,
    log_y: bool,
    series: Vec<SweepSeries>,
) -> SweepPanel {
    SweepPanel {
        title: title.to_string(),
        y_desc: y_desc.to_string(),
        log_y,
        y_include: Vec::new(),
        series,
        lines: Vec::new(),
        empty: "no level has a value to plot here".to_string(),
    }
}

/// The sweep figures of a run, with their report titles and paragraphs,
/// and what is not drawn, with the reason: `sweep_failures` when no shot
/// failed (it would be an empty frame).
pub(crate) fn figures(
    run: &RunInfo,
    rows: &[LevelSummary],
) -> (Vec<(SweepFigure, String, String)>, Vec<String>) {
    let mut drawn = vec![
        goal_std(rows),
        normal_tangent(run, rows),
        variance_index(run, rows),
    ];
    let mut skipped = Vec::new();
    if rows.iter().any(|r| r.failures.iter().any(|f| *f > 0)) {
        drawn.push(failures(rows));
    } else {
        skipped.push(format!(
            "{FAILURES} not drawn: no shot failed at any level (all {} shots on disk have status ok), so every failed fraction is 0",
            rows.iter().map(|r| r.present).sum::<u64>()
        ));
    }
    (drawn, skipped)
}

/// The basename of the failed-fraction figure.
pub(crate) const FAILURES: &str = "sweep_failures";

/// `sweep_goal_std`: the Monte-Carlo goal-error spread over its predictions, and the absolute values.
fn goal_std(rows: &[LevelSummary]) -> (SweepFigure, String, String) {
    // Wider, under the O(ε⁴) ratio: where the O(ε⁴) terms vanish the two
    // are equal, and the linear one shows around the other.
    let mut lin = series(
        "Monte Carlo std / linear √(gᵀΣg) (mc_over_linear)",
        pts(rows, |r| r.mc_over_linear),
        plot::C_RED,
        Look::Bold(Marker::Circle),
    );
    lin.band = band(rows, |r| r.mc_over_linear_ci);
    let mut comp = series(
        "Monte Carlo std / O(ε⁴) prediction (mc_over_complete)",
        pts(rows, |r| r.mc_over_complete),
        plot::C_BLUE,
        Look::Measured(Marker::Triangle),
    );
    comp.band = band(rows, |r| r.mc_over_complete_ci);
    let mut ratios = panel(
        "Monte-Carlo std of the goal error over the predictions",
        "ratio [-]",
        false,
        vec![lin, comp],
    );
    ratios.y_include = vec![1.0];
    ratios.lines = vec![RefLine {
        y: 1.0,
        label: "ratio 1: the prediction is exact".to_string(),
        color: plot::C_GREY,
    }];
    let mut mc = series(
        "Monte Carlo std of goal_error (ok shots)",
        pts(rows, |r| r.std_goal_error),
        plot::C_BLUE,
        Look::Measured(Marker::Circle),
    );
    mc.band = band(rows, |r| r.std_goal_error_ci);
    let absolute = panel(
        "Absolute values",
        "std [m]",
        true,
        vec![
            mc,
            series(
                "linear √(gᵀΣg)",
                pts(rows, |r| Some(r.linear_std)),
                plot::C_RED,
                Look::Line,
            ),
            series(
                "O(ε⁴) prediction",
                pts(rows, |r| r.complete_std),
                plot::C_GREEN,
                Look::Dashed,
            ),
        ],
    );
    (
        SweepFigure {
            name: "sweep_goal_std",
            panels: vec![(ratios, 3), (absolute, 2)],
        },
        "Goal-error spread against the noise level".to_string(),
        "Top: the Monte-Carlo standard deviation of the goal error over the ok shots of each level, divided by the linear prediction \
√(gᵀΣg) (`mc_over_linear`) and by the prediction complete to O(ε⁴) (`mc_over_complete`: third and fourth derivatives, the noise mean, \
skewness and kurtosis), against the noise multiplier; the bands are 95% confidence intervals (the fourth-moment interval of the sample \
variance). A ratio of 1 means the prediction is exact; where the linear ratio leaves 1, the goal function's curvature matters at that noise. \
Where the O(ε⁴) terms are negligible the two ratios are equal: the linear one (red) is drawn wider, under the other (blue). \
Bottom: the absolute values on log-log axes. No thesis counterpart (the thesis ran one noise level)."
            .to_string(),
    )
}

/// `sweep_normal_tangent`: the normal and tangent spread in scaled coordinates.
fn normal_tangent(run: &RunInfo, rows: &[LevelSummary]) -> (SweepFigure, String, String) {
    let mut normal = series(
        "normal: std of u·n (std_normal)",
        pts(rows, |r| r.std_normal),
        plot::BLACK_RGB,
        Look::Bold(Marker::Circle),
    );
    normal.band = band(rows, |r| r.std_normal_ci);
    let mut all = vec![normal];
    for (k, c) in run.subset.iter().enumerate() {
        let mut s = series(
            &format!(
                "tangent, {} component: √tangent_var_{}",
                symbol(*c),
                c.name()
            ),
            pts(rows, |r| r.tangent_var[k].map(f64::sqrt)),
            plot::MANY[k % plot::MANY.len()],
            Look::Measured(Marker::ALL[(k + 1) % Marker::ALL.len()]),
        );
        s.band = band(rows, |r| {
            r.tangent_var_ci[k].map(|(lo, hi)| (lo.sqrt(), hi.sqrt()))
        });
        all.push(s);
    }
    (
        SweepFigure {
            name: "sweep_normal_tangent",
            panels: vec![(
                panel(
                    "Normal and tangent spread in scaled coordinates vs noise",
                    "std in scaled coordinates u = (q − q*)/s [-]",
                    true,
                    all,
                ),
                4,
            )],
        },
        "Normal and tangent variability against noise".to_string(),
        format!(
            "The spread of the shots' deviations in the scaled coordinates u = (q − q*)/s over the GEM subset ({}), split into the \
component along the unit normal n (std of u·n, `std_normal`, bold black) and each component of the tangent part u − (u·n)n \
(√`tangent_var_<c>`, one colour and marker each), against the noise multiplier (log-log), with 95% confidence bands. The normal part is \
what changes the goal; the tangent part is goal-equivalent to first order. No thesis counterpart.",
            run.subset
                .iter()
                .map(|c| symbol(*c))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
}

/// `sweep_dv`: the variance index dV and its Fisher z.
fn variance_index(run: &RunInfo, rows: &[LevelSummary]) -> (SweepFigure, String, String) {
    let mut dv = series(
        "dV estimate (dv)",
        pts(rows, |r| r.dv),
        plot::C_BLUE,
        Look::Measured(Marker::Circle),
    );
    dv.band = band(rows, |r| r.dv_ci);
    let pop = series(
        "dV of the injected noise (dv_population)",
        pts(rows, |r| r.dv_population),
        plot::C_GREEN,
        Look::Dashed,
    );
    let mut dv_panel = panel(
        "Variance index dV vs noise",
        "dV = (V_UCM − V_ORT) / V_TOT [-]",
        false,
        vec![dv, pop],
    );
    dv_panel.y_include = vec![0.0];
    dv_panel.lines = vec![RefLine {
        y: 0.0,
        label: "dV = 0".to_string(),
        color: plot::C_GREY,
    }];
    let mut dvz = series(
        "dVz estimate (dvz)",
        pts(rows, |r| r.dvz),
        plot::C_PURPLE,
        Look::Measured(Marker::Square),
    );
    dvz.band = band(rows, |r| r.dvz_ci);
    let mut dvz_panel = panel(
        "Fisher-z of dV",
        "dVz = ½ ln((k + dV)/(k/(k−1) − dV)) [-]",
        false,
        vec![dvz],
    );
    let baseline = rows.iter().find_map(|r| r.dvz_baseline);
    if let Some(b) = baseline {
        dvz_panel.y_include = vec![b];
        dvz_panel.lines = vec![RefLine {
            y: b,
            label: format!(
                "no synergy: dVz(dV = 0) = ½ ln(k − 1) = {}",
                super::util::fmt_g(b, 4)
            ),
            color: plot::C_GREY,
        }];
    }
    (
        SweepFigure {
            name: "sweep_dv",
            panels: vec![(dv_panel, 2), (dvz_panel, 2)],
        },
        "Variance index dV against the noise level".to_string(),
        format!(
            "Top: the UCM index dV = (V_UCM − V_ORT)/V_TOT against the noise multiplier (logarithmic x-axis), from the per-dimension \
variances of the shots' deviations in scaled coordinates along the GEM's tangent space (V_UCM) and along its normal (V_ORT), over every \
row of the level, with its 95% bootstrap band (BCa, 1000 replicates); the dashed line is dV of the injected noise itself, exact from Σ and n: \
dV does not depend on the simulated outcomes, so the estimate differs from it by sampling error only. Positive values mean more variance \
per dimension along the goal-equivalent directions than across them. Bottom: the boundary-adapted Fisher z of dV, with its no-synergy value as the grey \
line: {}. No thesis counterpart.",
            super::contents::no_synergy(run.subset.len(), baseline)
        ),
    )
}

/// `sweep_failures`: the failed fraction by status.
fn failures(rows: &[LevelSummary]) -> (SweepFigure, String, String) {
    let failure_series: Vec<SweepSeries> = airgem_core::status::Status::FAILURES
        .iter()
        .enumerate()
        .filter(|(j, _)| rows.iter().any(|r| r.failures[*j] > 0))
        .map(|(j, s)| {
            series(
                &format!("{s} / shots on disk"),
                pts(rows, |r| {
                    (r.present > 0).then(|| r.failures[j] as f64 / r.present as f64)
                }),
                plot::MANY[j % plot::MANY.len()],
                Look::Measured(Marker::ALL[j % Marker::ALL.len()]),
            )
        })
        .collect();
    let mut fail_panel = panel(
        "Fraction of failed shots vs noise, by status",
        "failed fraction [-]",
        false,
        failure_series,
    );
    fail_panel.y_include = vec![0.0];
    fail_panel.empty = "no failures: every shot on disk has status ok".to_string();
    (
        SweepFigure {
            name: FAILURES,
            panels: vec![(fail_panel, 4)],
        },
        "Failed shots against the noise level".to_string(),
        "The fraction of shots on disk with each failure status (invalid input, no strike, divergence, solver failure; see the counts \
table) against the noise multiplier (logarithmic x-axis); a status that never occurs is not drawn (and without any failure the figure is not \
drawn at all). \
Failed shots are left out of every goal statistic. No thesis counterpart."
            .to_string(),
    )
}
