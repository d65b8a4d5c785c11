//! Wild inputs: every shot returns a finite y_final or a typed error (never a panic),
//! *and* the classification is right. This replaces `wild_inputs_never_panic` in
//! `tests/goal.rs`, which passed even if every input was rejected: here an input is
//! `invalid_input` exactly when an independent statement of the documented rules says
//! so, and a sizeable share of the valid inputs must give a finite shot.

use airgem_core::error::ShotError;
use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::strike::StrikeRule;
use airgem_core::task::TaskVector;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The documented input rules (README, "invalid_input"), stated independently of
/// `goal::validate`: stiffness and damping finite and >= 0, angles finite, r_P = y_p0
/// finite, > 0, < 2L and beyond the mallet's start (at the origin for the default folded
/// start, so > 0 suffices).
fn documented_invalid(q: &TaskVector, cfg: &ShotConfig) -> bool {
    let [k_o, c_o, k_a, c_a, th_o, th_a, y_p] = q.0;
    let nonneg = |v: f64| v.is_finite() && v >= 0.0;
    !(nonneg(k_o)
        && nonneg(c_o)
        && nonneg(k_a)
        && nonneg(c_a)
        && th_o.is_finite()
        && th_a.is_finite()
        && y_p.is_finite()
        && y_p > 0.0
        && y_p < cfg.problem.arm.reach())
}

#[test]
fn wild_inputs_are_classified_correctly() {
    let mut state = 0x5EED_0FA1_u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e-9, 0.0, 2.0];
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let (mut valid, mut valid_ok) = (0usize, 0usize);
    for i in 0..300 {
        let model = [ModelKind::Lagrange, ModelKind::Thesis][i % 2];
        let mut cfg = ShotConfig::for_model(model);
        if i % 4 >= 2 {
            cfg.solver.strike_override = Some(StrikeRule::Exact);
        }
        cfg.problem.horizon = 20.0;
        let u: [f64; 7] = std::array::from_fn(|_| next());
        let wild = |u: f64, lo: f64, hi: f64| 10f64.powf(lo + (hi - lo) * u);
        let mut q = TaskVector([
            wild(u[0], -2.0, 3.0),
            wild(u[1], -3.0, 2.0),
            wild(u[2], -2.0, 3.0),
            wild(u[3], -3.0, 2.0),
            (u[4] - 0.5) * 8.0,
            (u[5] - 0.5) * 8.0,
            wild(u[6], -3.0, 0.3),
        ]);
        // One shot in three gets a special value in a random component.
        if i % 3 == 0 {
            let c = (next() * 7.0) as usize % 7;
            q.0[c] = specials[(next() * specials.len() as f64) as usize % specials.len()];
        }
        let r = catch_unwind(AssertUnwindSafe(|| shoot(&q, &cfg)))
            .unwrap_or_else(|_| panic!("shoot panicked at {q:?} ({model})"));
        let expect_invalid = documented_invalid(&q, &cfg);
        let key = match &r {
            Ok(s) => {
                assert!(!expect_invalid, "{q:?} breaks a rule but gave {s:?}");
                assert!(
                    s.y_final.is_finite() && s.y_final >= q.y_p0(),
                    "{q:?}: {s:?}"
                );
                "ok"
            }
            Err(e) => {
                assert_eq!(
                    matches!(e, ShotError::InvalidInput { .. }),
                    expect_invalid,
                    "{q:?} ({model}): {e}"
                );
                e.status().as_str()
            }
        };
        if !expect_invalid {
            valid += 1;
            valid_ok += usize::from(r.is_ok());
        }
        *counts.entry(format!("{model}:{key}")).or_insert(0) += 1;
    }
    eprintln!("wild sweep outcomes: {counts:?}; {valid_ok} of {valid} valid inputs ok");
    // The sweep exercises both sides of validation, and the physics does run.
    let invalid: usize = counts
        .iter()
        .filter(|(k, _)| k.ends_with("invalid_input"))
        .map(|(_, v)| v)
        .sum();
    assert!(invalid >= 30, "only {invalid} invalid inputs");
    assert!(valid >= 150, "only {valid} valid inputs");
    assert!(
        2 * valid_ok >= valid,
        "only {valid_ok} of {valid} valid inputs ok"
    );
    for model in ["lagrange", "thesis"] {
        assert!(
            counts.get(&format!("{model}:ok")).copied().unwrap_or(0) >= 40,
            "{model}"
        );
    }
}
