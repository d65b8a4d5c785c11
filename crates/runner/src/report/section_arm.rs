//! The report's Figures 2 and 3: the deterministic motion at q*,
//! re-simulated with the run's model and tolerances, with their text.

use super::data::RunInfo;
use super::fig_arm;
use super::util::fmt_g;
use super::{Built, Canvas, ReportError};

/// Draw Figures 2 and 3 and write their paragraphs and notes.
pub(crate) fn figures(run: &RunInfo, canvas: &Canvas) -> Result<Vec<Built>, ReportError> {
    let q = run.q_star;
    let (f2, f3) = fig_arm::prepare(run.model, &q, run.tolerances);
    let span = fmt_g(fig_arm::FIG2_T_END, 3);
    let mut notes = Vec::new();
    if let Err(e) = &f2.samples {
        notes.push(format!("the trajectory could not be computed: {e}"));
    }
    let final_angles = f2
        .samples
        .as_ref()
        .ok()
        .and_then(|s| s.last())
        .map(|s| (s.state[0], s.state[2]));
    let p2 = format!(
        "The link angles θ₁(t) (upper arm) and θ₂(t) (forearm), absolute and clockwise from +y, from Table 1's initial state \
(θ₁ = π/2, θ₂ = −π/2, at rest) over 0–{span} s sampled every {dt} ms, with the {model} model and the stiffness and damping of q* \
(κ_O = {ko}, c_O = {co}, κ_A = {ka}, c_A = {ca}). The dashed lines are the rest angles θ_O0 = {r1} rad and θ_O0 + θ_A0 = {r2} rad \
the arm settles to (eqs 15-16); {end} Corresponds to thesis Figure 2. No puck or strike is involved.",
        dt = fmt_g(fig_arm::FIG2_DT * 1e3, 3),
        model = run.model,
        ko = fmt_g(q.kappa_o(), 6),
        co = fmt_g(q.c_o(), 6),
        ka = fmt_g(q.kappa_a(), 6),
        ca = fmt_g(q.c_a(), 6),
        r1 = fmt_g(f2.rest.0, 5),
        r2 = fmt_g(f2.rest.1, 5),
        end = match final_angles {
            Some((a, b)) => format!(
                "at t = {span} s the angles are θ₁ = {} rad and θ₂ = {} rad (rest: {} and {}).",
                fmt_g(a, 5),
                fmt_g(b, 5),
                fmt_g(f2.rest.0, 5),
                fmt_g(f2.rest.1, 5)
            ),
            None => "the motion could not be computed (see the note).".to_string(),
        }
    );
    let b2 = canvas.build(
        &f2,
        Some("Figure 2"),
        format!("Joint angles over the first {span} s, with the rest angles"),
        p2,
        notes,
    )?;

    let mut notes = Vec::new();
    if let Err(e) = &f3.strike {
        notes.push(format!(
            "the shot at q* failed, so there is no strike point and no rotated path: {e}"
        ));
    }
    if let Err(e) = &f3.unrotated {
        notes.push(format!("the unrotated path could not be computed: {e}"));
    }
    let p3 = match &f3.strike {
        Ok((t, beta)) => format!(
            "Left: the path of the mallet B from Table 1's initial state with q* ({model} model), 0 to {te} s (1.5 × the strike time), \
the circle |r_B| = r_P = y_P0 = {rp} m, and the arm's two links O–A–B at the strike; the mallet first reaches that circle at t = {t} s, \
at the angle β = {b} rad ({bd}°) clockwise from +y (cross), so it misses the puck at (0, y_P0). Right: the same motion after rotating the \
initial angles and θ_O0 by −β (eq 18, with θ_A0 left unrotated as in Appendix B): the path now strikes the puck with the y-axis as the \
line of impact. Corresponds to thesis Figure 3 (which used a puck at 1.2 m; here the puck is at q*'s y_P0).",
            model = run.model,
            te = fmt_g(f3.t_end, 4),
            rp = fmt_g(f3.r_p, 5),
            t = fmt_g(*t, 5),
            b = fmt_g(*beta, 5),
            bd = fmt_g(beta.to_degrees(), 4),
        ),
        Err(_) => format!(
            "The path of the mallet B from Table 1's initial state with q* ({} model) and the circle |r_B| = r_P = y_P0 = {} m. \
The shot at q* did not strike (see the note), so the −β rotation of thesis Figure 3 cannot be shown.",
            run.model,
            fmt_g(f3.r_p, 5)
        ),
    };
    let b3 = canvas.build(
        &f3,
        Some("Figure 3"),
        "Mallet path before and after the −β rotation".to_string(),
        p3,
        notes,
    )?;
    Ok(vec![b2, b3])
}
