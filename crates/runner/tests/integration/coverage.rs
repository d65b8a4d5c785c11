//! Coverage of the summary's 95% intervals, through the same summary code
//! as real runs, with a linear test double of the goal function (so every
//! population value is known exactly): over 200 seeded replications, each
//! interval covers its population value at least 93% of the time. A
//! negative control shows the check can fail: intervals of half the width
//! cover far less often.

use airgem_runner::analysis::Accumulator;
use airgem_runner::analysis::Moments;
use airgem_runner::analysis::{dvz, LevelAccumulator};
use airgem_runner::experiment::Experiment;
use airgem_runner::experiment::Record;
use airgem_runner::store::Rows;

use crate::common::*;

const REPLICATIONS: u64 = 200;
const SHOTS: u64 = 1000;
const BOOTSTRAP: usize = 200;

fn coverage_experiment() -> Experiment {
    prepare_text(
        r#"{"name": "cov", "noise": {"sigma": {"kappa_o": 1e-3, "kappa_a": 2e-3, "y_p0": 1e-3},
            "relative": true, "correlation": [[1, 0.5, 0.2], [0.5, 1, -0.3], [0.2, -0.3, 1]]},
            "levels": [1], "shots": 1000, "seed": 5}"#,
    )
}

/// Rows of one replication: q from the real sampler, y_final from the
/// linear test double f(q) = f(q*) + g·(q − q*).
fn rows(exp: &Experiment, replication: u64) -> Rows {
    let mut r = Rows::with_capacity(
        <airgem_core::task::Line as airgem_core::task::Task>::SPEC,
        SHOTS as usize,
        exp.line().tangent_basis.len(),
    );
    let g = exp.line().gradient;
    for j in 0..SHOTS {
        let q = exp
            .noise
            .line()
            .unwrap()
            .draw(&exp.line().q_star, 1.0, 1000 + replication, 0, j);
        let split = exp.gem.split(&q.0);
        let e: f64 = (0..7)
            .map(|i| g[i] * (q.0[i] - exp.line().q_star.0[i]))
            .sum();
        r.noise.push(1.0);
        r.shot.push(j);
        for (c, v) in r.q.iter_mut().zip(q.0) {
            c.push(v);
        }
        r.goal[0].push(Some(exp.y_star() + e));
        r.goal_error
            .push(Some(exp.y_star() + e - exp.manifest.target[0]));
        r.push_split(&split);
        r.strike_time.push(Some(0.2));
        r.puck_speed.push(Some(1.0));
        r.status.push(airgem_core::status::Status::Ok);
    }
    r
}

fn covers(ci: Option<(f64, f64)>, v: f64) -> bool {
    ci.is_some_and(|(lo, hi)| lo <= v && v <= hi)
}

#[test]
fn every_interval_covers_its_population_value_at_least_93_percent_of_the_time() {
    let exp = coverage_experiment();
    let rec = Record::of(&exp);
    let geo = rec.line();
    let k = geo.subset.len();
    // Population values of the test double.
    let cov = rec.covariance();
    let c: Vec<Vec<f64>> = geo
        .subset
        .iter()
        .map(|a| {
            geo.subset
                .iter()
                .map(|b| {
                    cov[a.index()][b.index()] / (geo.scales[a.index()] * geo.scales[b.index()])
                })
                .collect()
        })
        .collect();
    let n = &geo.normal;
    let ort: f64 = (0..k)
        .map(|i| (0..k).map(|j| n[i] * c[i][j] * n[j]).sum::<f64>())
        .sum();
    let tr: f64 = (0..k).map(|i| c[i][i]).sum();
    let p: Vec<Vec<f64>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| f64::from(u8::from(i == j)) - n[i] * n[j])
                .collect()
        })
        .collect();
    let tangent_var: Vec<f64> = (0..k)
        .map(|j| {
            (0..k)
                .map(|a| (0..k).map(|b| p[j][a] * c[a][b] * p[b][j]).sum::<f64>())
                .sum()
        })
        .collect();
    let dv_pop = rec.derived.predictions[0]
        .line()
        .unwrap()
        .dv_population
        .unwrap();
    let kf = k as f64;
    let dv_direct = ((tr - ort) / (kf - 1.0) - ort) / (tr / kf);
    assert!(
        (dv_pop - dv_direct).abs() < 1e-12,
        "{dv_pop} vs {dv_direct}"
    );
    assert!(
        dv_pop.abs() > 0.1,
        "correlated noise gives a non-zero population dV ({dv_pop})"
    );
    let names = [
        "std_goal_error",
        "mc_over_linear",
        "std_normal",
        "v_ucm",
        "v_ort",
        "dv",
        "dvz",
    ];
    let mut hits = vec![0u64; names.len() + k];
    let mut narrow_hits = 0u64;
    for r in 0..REPLICATIONS {
        let rows = rows(&exp, r);
        let mut acc = LevelAccumulator::for_level(&rec.gem, None, SHOTS);
        acc.merge(acc.of_part(&rows));
        let s = acc.finish(&rec, 0, 77 + r, BOOTSTRAP);
        assert_eq!(s.dv_population.unwrap(), dv_pop);
        assert!((s.linear_std - s.std_goal_error.unwrap()).abs() < 0.3 * s.linear_std);
        let pops = [
            s.linear_std,
            1.0,
            ort.sqrt(),
            (tr - ort) / (k as f64 - 1.0),
            ort,
            dv_pop,
            dvz(dv_pop, k).unwrap(),
        ];
        let cis = [
            s.std_goal_error_ci,
            s.mc_over_linear_ci,
            s.std_normal_ci,
            s.v_ucm_ci,
            s.v_ort_ci,
            s.dv_ci,
            s.dvz_ci,
        ];
        for (i, (ci, pop)) in cis.iter().zip(pops).enumerate() {
            hits[i] += u64::from(covers(*ci, pop));
        }
        for j in 0..k {
            hits[names.len() + j] += u64::from(covers(s.tangent_var_ci[j], tangent_var[j]));
        }
        // Negative control: the same statistic with half the interval width.
        let mut m = Moments::default();
        rows.goal_error.iter().flatten().for_each(|e| m.push(*e));
        narrow_hits += u64::from(covers(m.std_interval(1.96 / 2.0), s.linear_std));
    }
    let min = (0.93 * REPLICATIONS as f64).ceil() as u64;
    let report: Vec<String> = hits
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let name = names.get(i).map_or_else(
                || format!("tangent_var[{}]", i - names.len()),
                |n| n.to_string(),
            );
            format!("{name} {h}/{REPLICATIONS}")
        })
        .collect();
    println!("coverage: {}", report.join(", "));
    assert!(
        hits.iter().all(|h| *h >= min),
        "coverage below {min}: {}",
        report.join(", ")
    );
    assert!(
        narrow_hits < min - 20,
        "the check discriminates: half-width intervals cover only {narrow_hits} of {REPLICATIONS}"
    );
}

/// The plane experiment of the coverage test: all 8 components, correlated.
fn plane_coverage_experiment() -> Experiment {
    prepare_text(
        r#"{"name": "cov-plane", "goal": "plane", "solve": {"vary": ["kappa_a", "theta_o0"]},
            "target": [1.5, 5.0],
            "noise": {"sigma": {"kappa_o": 1e-3, "c_o": 1e-3, "kappa_a": 2e-3, "theta_o0": 1e-3,
                                "x_p0": 1e-3, "y_p0": 1e-3},
                      "relative": true,
                      "correlation": {"kappa_o": {"kappa_a": 0.5}, "x_p0": {"y_p0": -0.3}}},
            "levels": [1], "shots": 1000, "seed": 5}"#,
    )
}

/// Rows of one replication of the plane: q from the real sampler, the rest
/// point from the linear test double g(q) = g(q*) + J (q − q*).
fn plane_rows(exp: &Experiment, replication: u64) -> Rows {
    use airgem_runner::experiment::Outcome;
    let spec = exp.spec();
    let mut r = Rows::with_capacity(spec, SHOTS as usize, exp.gem.tangent_basis.len());
    let (g, j) = (&exp.goal_star, &exp.gem.jacobian);
    let target = exp.task.target();
    for shot in 0..SHOTS {
        let mut q = Vec::new();
        exp.noise
            .draw_into(&exp.q_star, 1.0, 2000 + replication, 0, shot, &mut q);
        let goal: Vec<f64> = (0..2)
            .map(|k| {
                g[k] + (0..8)
                    .map(|i| j[k][i] * (q[i] - exp.q_star[i]))
                    .sum::<f64>()
            })
            .collect();
        r.noise.push(1.0);
        r.shot.push(shot);
        for (c, v) in r.q.iter_mut().zip(&q) {
            c.push(*v);
        }
        r.push_split(&exp.gem.split(&q));
        r.push_outcome(Some(&Outcome {
            goal: [goal[0], goal[1]],
            goal_error: [goal[0] - target[0], goal[1] - target[1]],
            strike_time: 0.2,
            puck_speed: 1.0,
            stick: false,
            bounces: 0,
            effort: None,
        }));
        r.status.push(airgem_core::status::Status::Ok);
    }
    r
}

/// Replications of the plane's coverage test (each with the bootstrap's
/// own 1000 replicates, as a run's summary has): 400, a binomial standard
/// deviation of 1.1 points at 95%, unless `AIRGEM_COVERAGE_REPLICATIONS`
/// asks for more (docs/statistics.md gives the coverage over 2400).
fn plane_replications() -> u64 {
    std::env::var("AIRGEM_COVERAGE_REPLICATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n >= 400)
        .unwrap_or(400)
}

#[test]
fn the_plane_tasks_intervals_cover_their_population_values() {
    use airgem_runner::analysis::ellipse;
    let exp = plane_coverage_experiment();
    let rec = Record::of(&exp);
    let gp = rec.derived.predictions[0].goal().unwrap().clone();
    let lin = gp.linear_covariance.values();
    let pop_cov = [lin[0][0], lin[0][1], lin[1][1]];
    let pop_ellipse = ellipse([[lin[0][0], lin[0][1]], [lin[1][0], lin[1][1]]]).unwrap();
    // The population UCM split of the injected noise, per degree of
    // freedom (the core's, exact from Σ).
    let cov = rec.derived.covariance.values();
    let split = rec.gem.population_ucm(&cov, SHOTS).unwrap();
    let names = [
        "mean x",
        "mean y",
        "std x",
        "std y",
        "cov_xx",
        "cov_xy",
        "cov_yy",
        "mc/linear xx",
        "mc/linear xy",
        "mc/linear yy",
        "ellipse major",
        "ellipse minor",
        "ellipse angle",
        "v_ucm",
        "v_ort",
        "dv",
        "dvz",
    ];
    let replications = plane_replications();
    let mut hits = vec![0u64; names.len()];
    for r in 0..replications {
        let rows = plane_rows(&exp, r);
        let mut acc = LevelAccumulator::for_level(&rec.gem, None, SHOTS);
        acc.merge(acc.of_part(&rows));
        let s = acc.finish(&rec, 0, 91 + r, airgem_runner::analysis::REPLICATES);
        let g = s.goal.as_ref().unwrap();
        let pops = [
            exp.goal_star[0],
            exp.goal_star[1],
            pop_cov[0].sqrt(),
            pop_cov[2].sqrt(),
            pop_cov[0],
            pop_cov[1],
            pop_cov[2],
            1.0,
            1.0,
            1.0,
            pop_ellipse[0],
            pop_ellipse[1],
            pop_ellipse[2],
            split.v_ucm,
            split.v_ort,
            split.dv,
            split.dvz,
        ];
        let cis = [
            g.goal[0].mean_ci,
            g.goal[1].mean_ci,
            g.goal[0].std_ci,
            g.goal[1].std_ci,
            g.cov_ci[0],
            g.cov_ci[1],
            g.cov_ci[2],
            g.mc_over_linear_ci[0],
            g.mc_over_linear_ci[1],
            g.mc_over_linear_ci[2],
            g.ellipse_ci[0],
            g.ellipse_ci[1],
            g.ellipse_ci[2],
            s.v_ucm_ci,
            s.v_ort_ci,
            s.dv_ci,
            s.dvz_ci,
        ];
        for (i, (ci, pop)) in cis.iter().zip(pops).enumerate() {
            hits[i] += u64::from(covers(*ci, pop));
        }
    }
    let report: Vec<String> = names
        .iter()
        .zip(&hits)
        .map(|(n, h)| format!("{n} {h}/{replications}"))
        .collect();
    println!("plane coverage: {}", report.join(", "));
    // Within 2.5 points of 95% (2.3 binomial standard deviations at 400
    // replications): a nominal 95% interval that covers as it should. With
    // 200 bootstrap replicates instead of the runs' 1000 the bootstrap
    // intervals cover 92-94% (1000 replications): the run's count matters.
    // Over 2400 replications every interval covers 94.0-95.3% (v_ucm
    // 94.6%; its 92.75% over the first 400 is 2.1 binomial standard
    // deviations low, one of 17 statistics).
    let (min, max) = (
        (0.925 * replications as f64).ceil() as u64,
        (0.975 * replications as f64).floor() as u64,
    );
    assert!(
        hits.iter().all(|h| (min..=max).contains(h)),
        "coverage outside {min}..={max}: {}",
        report.join(", ")
    );
}
