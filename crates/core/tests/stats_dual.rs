//! Dual numbers take exactly the plain f64 path: with a right-hand side that
//! divides (by a dual and by an f64), every accepted step's time and every
//! state's real part equal the f64 solve bit for bit.

use airgem_core::dual::Dual;
use airgem_core::ode::{solve, Dop853, Flow, NoEvent, Observer, StepView};
use airgem_core::scalar::Scalar;

/// Records (t1, real parts of y1) of every accepted step.
struct Steps<const N: usize>(Vec<(f64, [f64; N])>);

impl<S: Scalar, const N: usize> Observer<S, N> for Steps<N> {
    const WANTS_DENSE: bool = false;
    fn step(&mut self, step: &StepView<'_, S, N>) -> Flow {
        self.0.push((step.t1, step.y1.map(|v| v.re())));
        Flow::Continue
    }
}

/// A damped, forced oscillator whose right-hand side divides by a
/// state-dependent dual and by an f64:
/// x' = v, v' = -k x / (1 + x^2) - c v / (1 + t) + sin(t) / 3.
fn rhs<S: Scalar>(k: S, c: S) -> impl Fn(f64, &[S; 2]) -> [S; 2] {
    move |t, y| {
        let x = y[0];
        let v = y[1];
        [
            v,
            -(k * x) / (x * x + 1.0) - (c * v) / (1.0 + t) + S::cst(t.sin() / 3.0),
        ]
    }
}

#[test]
fn dividing_rhs_real_parts_and_steps_match_f64_bit_for_bit() {
    type D = Dual<f64, 2>;
    let (k, c) = (2.3_f64, 0.7_f64);
    let opts = Dop853 {
        rtol: 1e-10,
        atol: 1e-10,
        ..Dop853::default()
    };
    let mut plain_steps = Steps::<2>(Vec::new());
    let plain = solve(
        rhs(k, c),
        0.0,
        [1.0, 0.0],
        20.0,
        &opts,
        &NoEvent,
        &mut plain_steps,
    )
    .unwrap();
    let mut dual_steps = Steps::<2>(Vec::new());
    let dual = solve(
        rhs(D::variable(k, 0), D::variable(c, 1)),
        0.0,
        [D::cst(1.0), D::cst(0.0)],
        20.0,
        &opts,
        &NoEvent,
        &mut dual_steps,
    )
    .unwrap();
    assert!(plain_steps.0.len() > 50, "{} steps", plain_steps.0.len());
    assert_eq!(dual.stats, plain.stats, "same step sequence");
    assert_eq!(dual_steps.0.len(), plain_steps.0.len());
    for (i, (d, p)) in dual_steps.0.iter().zip(&plain_steps.0).enumerate() {
        assert_eq!(d.0.to_bits(), p.0.to_bits(), "t of step {i}");
        assert_eq!(
            d.1.map(f64::to_bits),
            p.1.map(f64::to_bits),
            "state of step {i} at t = {}",
            p.0
        );
    }
    assert_eq!(dual.y.map(|v| v.re.to_bits()), plain.y.map(f64::to_bits));
    // The derivative parts are real derivatives (checked against central
    // differences of the f64 solve).
    let at = |k: f64, c: f64| {
        solve(
            rhs(k, c),
            0.0,
            [1.0, 0.0],
            20.0,
            &opts,
            &NoEvent,
            &mut Steps::<2>(Vec::new()),
        )
        .unwrap()
        .y[0]
    };
    let h = 1e-5;
    let dk = (at(k + h, c) - at(k - h, c)) / (2.0 * h);
    let dc = (at(k, c + h) - at(k, c - h)) / (2.0 * h);
    assert!(
        (dual.y[0].eps[0] - dk).abs() < 1e-5,
        "{} vs {dk}",
        dual.y[0].eps[0]
    );
    assert!(
        (dual.y[0].eps[1] - dc).abs() < 1e-5,
        "{} vs {dc}",
        dual.y[0].eps[1]
    );
}
