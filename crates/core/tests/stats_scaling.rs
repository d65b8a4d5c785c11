//! The `nominal_angles_rad` scaling: rest angles get 1 rad whatever their value, the
//! other components |q*_i| as under `nominal`.

use airgem_core::gem::{gradient, Geometry, Scaling};
use airgem_core::goal::ShotConfig;
use airgem_core::task::{Component, TaskVector, N_TASK};

const SIGMA: [f64; N_TASK] = [0.1; N_TASK];

#[test]
fn nominal_angles_rad_resolves_and_round_trips() {
    let q = [-10.0, 5.0, 11.4, 5.0, 0.7227, -1.4454, 0.4466];
    let s = Scaling::NominalAnglesRad
        .resolve(&q, &SIGMA, &Component::ALL)
        .unwrap();
    assert_eq!(s, [10.0, 5.0, 11.4, 5.0, 1.0, 1.0, 0.4466]);
    let name = Scaling::NominalAnglesRad.to_string();
    assert_eq!(name, "nominal_angles_rad");
    assert_eq!(Scaling::parse_name(&name), Ok(Scaling::NominalAnglesRad));
    assert!(Scaling::parse_name("nominal_angles")
        .unwrap_err()
        .to_string()
        .contains("nominal_angles_rad"));
}

/// Moving the angles' zero (here: theta* from 0.7227 rad to 1e-9 rad and to 0) changes
/// their nominal scale (down to an error at 0) but not their nominal_angles_rad scale,
/// and the geometry at theta* = 0 is the limit of the geometry near 0.
#[test]
fn angle_scale_does_not_depend_on_the_angles_zero() {
    let cfg = ShotConfig::default();
    let all = &Component::ALL[..];
    let th = Component::ThetaO0.index();
    let at = |theta: f64| {
        let mut q = TaskVector::TABLE3;
        q.0[th] = theta;
        q
    };
    let scales = |sc: Scaling, theta: f64| sc.resolve(&at(theta).0, &SIGMA, all);
    // nominal: the angle's scale follows its value and fails at 0.
    assert_eq!(scales(Scaling::Nominal, 1e-9).unwrap()[th], 1e-9);
    assert!(scales(Scaling::Nominal, 0.0).is_err());
    // nominal_angles_rad: the same 1 rad at every value, and valid at 0.
    for theta in [0.7227, 1e-9, 0.0, -0.3] {
        assert_eq!(scales(Scaling::NominalAnglesRad, theta).unwrap()[th], 1.0);
    }
    let normal = |sc: Scaling, theta: f64| {
        let q = at(theta);
        let g = gradient(&q, &cfg).unwrap().grad;
        Geometry::new(q, g, sc.resolve(&q.0, &SIGMA, all).unwrap(), all)
            .unwrap()
            .normal
    };
    let near = normal(Scaling::NominalAnglesRad, 1e-9);
    let zero = normal(Scaling::NominalAnglesRad, 0.0);
    for (a, b) in near.iter().zip(&zero) {
        assert!((a - b).abs() < 1e-6, "{near:?} vs {zero:?}");
    }
    // Under nominal the angle's weight in the normal collapses as theta* -> 0.
    let n = normal(Scaling::Nominal, 1e-9);
    assert!(n[th].abs() < 1e-8, "{n:?}");
    assert!(zero[th].abs() > 1e-2, "{zero:?}");
}
