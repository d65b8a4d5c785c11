//! The puck's slide to rest under Coulomb friction, with optional rails.
//!
//! The table's friction is the thesis's: a force mu_k m g against the
//! puck's velocity, acting through its centre (a point puck, so
//! D = |v|^2 / (2 mu_k g) as in the line task). Its line of action passes
//! through the centre, so it has no moment about the vertical axis there
//! and the puck's spin stays what the last impact left. Spin does not curve
//! the path: the friction opposes the velocity of the contact, which for a
//! contact at the centre is the centre's own velocity; for a finite contact
//! patch of uniform pressure, the sideways forces of the patch's two halves
//! ahead of and behind the centre cancel by symmetry (a curling stone
//! curls only because its pressure is not uniform). So each leg is a
//! straight line along the velocity, with the speed falling linearly in
//! time: rest = P + D v / |v|.
//!
//! Rails (off by default) are the lines x = x_min, x = x_max and
//! y = y_max; the puck meets one when its centre is r_p from it (an exact
//! event: the distance along the leg is a closed form). It bounces by the
//! impact law of [`crate::impact`] against an infinitely heavy wall, with
//! the spin it carries and the rails' own restitution and friction, and
//! slides on until it stops. A puck that stops exactly at a rail has not
//! bounced. The rail that a leg meets first is chosen on real parts, so a
//! change of that choice (a corner) or of a bounce's stick/slide is a kink
//! of the goal: derivatives are those of the sequence taken.
//!
//! Invariant: every leg is straight, its length is what friction allows
//! from its start speed or the distance to the first rail it meets, and a
//! leg that ends at a rail starts the next with the impact's velocity;
//! with e_r = 1 and mu_r = 0 the bounces are mirror reflections, so the
//! rest point is the mirror image of the straight line's ('unfolded').

use crate::impact::impact;
use crate::scalar::Scalar;

/// Most bounces of one slide: a puck that keeps bouncing beyond them (e.g.
/// trapped in a corner at rounding level) is a typed failure.
pub const MAX_BOUNCES: usize = 1000;

/// The table's rails (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rails {
    /// The side rails x_min < x_max, m.
    pub x: [f64; 2],
    /// The far rail, m.
    pub y_max: f64,
    /// Restitution of a bounce e_r (dimensionless, 0..=1).
    pub restitution: f64,
    /// Coulomb friction between puck and rail mu_r (dimensionless, >= 0).
    pub friction: f64,
}

/// Which rail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rail {
    /// x = x_min.
    Left,
    /// x = x_max.
    Right,
    /// y = y_max.
    Far,
}

impl Rail {
    /// The rail's unit normal into the table, towards the puck.
    pub fn normal(self) -> [f64; 2] {
        match self {
            Rail::Left => [1.0, 0.0],
            Rail::Right => [-1.0, 0.0],
            Rail::Far => [0.0, -1.0],
        }
    }
}

/// One straight leg of the slide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg<S> {
    /// Where it starts, m.
    pub start: [S; 2],
    /// The velocity it starts with, m/s.
    pub velocity: [S; 2],
    /// The spin it carries, rad/s.
    pub spin: S,
    /// Its length, m.
    pub length: S,
    /// Its duration, s.
    pub duration: S,
    /// The rail it ends at (`None`: it ends at rest).
    pub rail: Option<Rail>,
}

/// Where and how the slide ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rest<S> {
    /// The rest point, m.
    pub position: [S; 2],
    /// Bounces off the rails.
    pub bounces: usize,
    /// The spin at rest, rad/s.
    pub spin: S,
    /// The slide's duration, s.
    pub duration: S,
}

/// The slide could not be followed to rest.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("the puck bounced more than {MAX_BOUNCES} times off the rails without coming to rest")]
pub struct TooManyBounces;

/// Slide from `start` (m) with velocity `v` (m/s) and spin `spin` (rad/s)
/// under friction mu_k = `friction` and gravity `gravity` (m/s^2), a puck of
/// radius `radius` (m), with `rails` if any, to rest; `leg` sees each leg in
/// order. The puck must start inside the rails (validated by the task).
#[allow(clippy::too_many_arguments)]
pub fn slide<S: Scalar>(
    start: [S; 2],
    v: [S; 2],
    spin: S,
    friction: f64,
    gravity: f64,
    radius: f64,
    rails: Option<&Rails>,
    mut leg: impl FnMut(&Leg<S>),
) -> Result<Rest<S>, TooManyBounces> {
    let decel = friction * gravity;
    let (mut p, mut v, mut w) = (start, v, spin);
    let mut duration = S::cst(0.0);
    for bounces in 0..=MAX_BOUNCES {
        let speed2 = v[0] * v[0] + v[1] * v[1];
        let speed = speed2.sqrt();
        // D = |v|^2 / (2 mu g); the rest point is p + D v / |v| = p + v |v| / (2 mu g).
        let reach = speed2 / (2.0 * decel);
        let hit = rails.and_then(|r| first_rail(r, radius, &p, &v, reach.re()));
        let Some((rail, _)) = hit else {
            let time = speed / decel;
            let end = [
                p[0] + v[0] * speed / (2.0 * decel),
                p[1] + v[1] * speed / (2.0 * decel),
            ];
            leg(&Leg {
                start: p,
                velocity: v,
                spin: w,
                length: reach,
                duration: time,
                rail: None,
            });
            return Ok(Rest {
                position: end,
                bounces,
                spin: w,
                duration: duration + time,
            });
        };
        let rails = rails.expect("a rail was hit");
        // The distance to the rail along the leg, in S: (wall - p_c) / u_c
        // with u = v / |v|.
        let n = rail.normal();
        let s = match rail {
            Rail::Left => (S::cst(rails.x[0] + radius) - p[0]) * speed / v[0],
            Rail::Right => (S::cst(rails.x[1] - radius) - p[0]) * speed / v[0],
            Rail::Far => (S::cst(rails.y_max - radius) - p[1]) * speed / v[1],
        };
        // Speed at the rail: |v_s|^2 = |v|^2 - 2 mu g s.
        let speed_at = (speed2 - s * (2.0 * decel)).sqrt();
        let time = (speed - speed_at) / decel;
        leg(&Leg {
            start: p,
            velocity: v,
            spin: w,
            length: s,
            duration: time,
            rail: Some(rail),
        });
        duration += time;
        let scale = speed_at / speed;
        let v_at = [v[0] * scale, v[1] * scale];
        p = [p[0] + v[0] * s / speed, p[1] + v[1] * s / speed];
        let ns = [S::cst(n[0]), S::cst(n[1])];
        let i = impact(v_at, w, ns, radius, rails.restitution, rails.friction);
        v = [v_at[0] + i.dv[0], v_at[1] + i.dv[1]];
        w += i.dw;
        if v[0].re() == 0.0 && v[1].re() == 0.0 {
            // Stopped dead at the rail (e_r = 0, sticking): at rest there.
            return Ok(Rest {
                position: p,
                bounces: bounces + 1,
                spin: w,
                duration,
            });
        }
    }
    Err(TooManyBounces)
}

/// The first rail that the leg from `p` along `v` meets within `reach` (m),
/// with the distance along the leg to it, on real parts. A rail the puck
/// touches exactly at rest, or moves along or away from, is not met.
fn first_rail<S: Scalar>(
    rails: &Rails,
    radius: f64,
    p: &[S; 2],
    v: &[S; 2],
    reach: f64,
) -> Option<(Rail, f64)> {
    let (px, py) = (p[0].re(), p[1].re());
    let (vx, vy) = (v[0].re(), v[1].re());
    let speed = (vx * vx + vy * vy).sqrt();
    if speed == 0.0 {
        return None;
    }
    let mut best: Option<(Rail, f64)> = None;
    let mut consider = |rail: Rail, gap: f64, rate: f64| {
        // gap >= 0: distance from the puck's centre to the rail's contact line.
        if rate > 0.0 {
            let s = gap.max(0.0) * speed / rate;
            if s < reach && best.is_none_or(|(_, b)| s < b) {
                best = Some((rail, s));
            }
        }
    };
    consider(Rail::Left, px - (rails.x[0] + radius), -vx);
    consider(Rail::Right, (rails.x[1] - radius) - px, vx);
    consider(Rail::Far, (rails.y_max - radius) - py, vy);
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_rails_the_rest_point_is_d_along_v() {
        let r = slide([0.1, 0.5], [3.0, 4.0], 2.0, 0.2, 9.81, 0.03, None, |_| {}).unwrap();
        let d = 25.0 / (2.0 * 0.2 * 9.81);
        assert!((r.position[0] - (0.1 + 0.6 * d)).abs() < 1e-14);
        assert!((r.position[1] - (0.5 + 0.8 * d)).abs() < 1e-14);
        assert_eq!((r.bounces, r.spin), (0, 2.0));
        assert!((r.duration - 5.0 / (0.2 * 9.81)).abs() < 1e-14);
    }

    #[test]
    fn elastic_frictionless_rails_give_the_unfolded_straight_line() {
        // Mirror images: unfold the path across each rail it meets.
        let rails = Rails {
            x: [-0.5, 0.5],
            y_max: 2.0,
            restitution: 1.0,
            friction: 0.0,
        };
        let r_p = 0.03;
        let (xl, xr, yf) = (-0.5 + r_p, 0.5 - r_p, 2.0 - r_p);
        let fold = |mut x: f64, lo: f64, hi: f64| {
            // Reflect x into [lo, hi] (period 2 (hi - lo)).
            let w = hi - lo;
            x = (x - lo).rem_euclid(2.0 * w);
            lo + if x > w { 2.0 * w - x } else { x }
        };
        for (p, v, spin) in [
            ([0.0, 0.4], [2.0, 3.0], 0.0),
            ([0.2, 0.3], [-1.5, 2.5], 5.0),
            ([-0.1, 0.5], [0.7, 4.5], -3.0),
            ([0.0, 0.5], [4.0, 0.1], 1.0),
        ] {
            let mut legs = 0;
            let r = slide(p, v, spin, 0.2, 9.81, r_p, Some(&rails), |_| legs += 1).unwrap();
            let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let d = speed * speed / (2.0 * 0.2 * 9.81);
            let straight = [p[0] + d * v[0] / speed, p[1] + d * v[1] / speed];
            let want = [
                fold(straight[0], xl, xr),
                if straight[1] > yf {
                    2.0 * yf - straight[1]
                } else {
                    straight[1]
                },
            ];
            assert!(r.bounces >= 1, "{p:?} {v:?}");
            assert_eq!(legs, r.bounces + 1);
            for c in 0..2 {
                assert!(
                    (r.position[c] - want[c]).abs() < 1e-12,
                    "{p:?} {v:?}: {:?} vs {want:?}",
                    r.position
                );
            }
            // Frictionless rails leave the spin alone.
            assert_eq!(r.spin, spin);
        }
    }
}
