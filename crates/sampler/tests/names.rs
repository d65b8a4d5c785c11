//! Noise models built by component name and the errors of a task's names
//! and size, for the line (n = 7) and the plane (n = 8) task: a name is the
//! task's canonical name or its short alias; a name the task lacks is
//! `UnknownComponent`, a sigma vector of another length `TaskSize`, a
//! component named twice `DuplicateSigma`, and the other errors name the
//! task's own components. Messages are compared with hand-written text.

use airgem_core::task::{plane, Line, Plane, Task, TaskVector, N_TASK};
use airgem_sampler::{Distribution, NoiseError, NoiseModel, TaskComponent};
use nalgebra::DMatrix;

const N8: usize = plane::N;

fn plane_component(index: usize) -> TaskComponent {
    TaskComponent {
        task: Plane::SPEC,
        index,
    }
}

/// The name-based constructor, for both tasks: canonical and short names
/// in any order give the model of the sigma array in task order.
#[test]
fn from_names_is_for_task_for_both_tasks() {
    // Line: kO (short), theta_o0 (canonical), yP0 (short).
    let line_array = [Some(0.5), None, None, None, Some(0.05), None, Some(0.01)];
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 1.0]);
    let by_array = NoiseModel::new(Distribution::Gaussian, line_array, Some(rho.clone())).unwrap();
    for names in [
        [("kO", 0.5), ("theta_o0", 0.05), ("yP0", 0.01)],
        [("y_p0", 0.01), ("kappa_o", 0.5), ("thO0", 0.05)],
    ] {
        // The correlation is over the perturbed components in task order,
        // whatever the order of the names.
        let by_name: NoiseModel = NoiseModel::from_names(
            Line::SPEC,
            Distribution::Gaussian,
            &names,
            Some(rho.clone()),
        )
        .unwrap();
        assert_eq!(by_name, by_array);
        let q = TaskVector::TABLE3;
        assert_eq!(
            by_name.draw(&q, 1.0, 3, 1, 4),
            by_array.draw(&q, 1.0, 3, 1, 4)
        );
    }

    // Plane: the puck's coordinates by both names, and c_a.
    let mut plane_array = [None; N8];
    plane_array[3] = Some(0.2);
    plane_array[plane::X_P0] = Some(0.01);
    plane_array[plane::Y_P0] = Some(0.02);
    for d in Distribution::ALL {
        let by_array = NoiseModel::for_task(Plane::SPEC, d, plane_array, None).unwrap();
        for names in [
            [("cA", 0.2), ("xP0", 0.01), ("y_p0", 0.02)],
            [("yP0", 0.02), ("x_p0", 0.01), ("c_a", 0.2)],
        ] {
            let by_name = NoiseModel::<N8>::from_names(Plane::SPEC, d, &names, None).unwrap();
            assert_eq!(by_name.sigma(), by_array.sigma());
            assert_eq!(by_name.perturbed(), by_array.perturbed());
            let names: Vec<&str> = by_name.perturbed().iter().map(|c| c.name()).collect();
            assert_eq!(names, ["c_a", "x_p0", "y_p0"]);
            let q = plane::DEFAULT_Q;
            for shot in 0..20 {
                let (a, b) = (
                    by_name.perturb(&q, 1.0, 8, 0, shot),
                    by_array.perturb(&q, 1.0, 8, 0, shot),
                );
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{d:?}");
            }
        }
    }
}

#[test]
fn a_sigma_for_a_component_the_task_lacks_is_unknown_component() {
    // x_p0 is a plane component, not a line one.
    let err = NoiseModel::<N_TASK>::from_names(
        Line::SPEC,
        Distribution::Gaussian,
        &[("kO", 0.5), ("x_p0", 0.01)],
        None,
    )
    .unwrap_err();
    assert_eq!(
        err,
        NoiseError::UnknownComponent {
            name: "x_p0".to_string(),
            task: Line::SPEC
        }
    );
    assert_eq!(
        err.to_string(),
        "sigma given for 'x_p0', which is no component of the line task (expected one of \
         kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, y_p0 or kO, cO, kA, cA, thO0, thA0, yP0)"
    );

    // A bogus name on the plane task, reported before the invalid value of
    // another sigma; its message lists the plane's components.
    let err = NoiseModel::<N8>::from_names(
        Plane::SPEC,
        Distribution::Gaussian,
        &[("kO", -1.0), ("z_p0", 0.01)],
        None,
    )
    .unwrap_err();
    assert_eq!(
        err,
        NoiseError::UnknownComponent {
            name: "z_p0".to_string(),
            task: Plane::SPEC
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("'z_p0'")
            && msg.contains("the plane task")
            && msg.contains("theta_a0, x_p0, y_p0 or")
            && msg.contains("thA0, xP0, yP0)"),
        "{msg}"
    );
    // Names are exact: no case folding.
    assert!(matches!(
        NoiseModel::<N8>::from_names(Plane::SPEC, Distribution::Gaussian, &[("X_P0", 0.1)], None),
        Err(NoiseError::UnknownComponent { .. })
    ));
}

#[test]
fn a_sigma_vector_of_the_wrong_length_is_task_size() {
    // Seven sigmas for the plane task, eight for the line task.
    let err = NoiseModel::<N_TASK>::for_task(
        Plane::SPEC,
        Distribution::Gaussian,
        [Some(0.1); N_TASK],
        None,
    )
    .unwrap_err();
    assert_eq!(
        err,
        NoiseError::TaskSize {
            task: Plane::SPEC,
            n: 8,
            given: 7
        }
    );
    assert_eq!(
        err.to_string(),
        "7 sigmas were given but the plane task has 8 components \
         (kappa_o, c_o, kappa_a, c_a, theta_o0, theta_a0, x_p0, y_p0)"
    );
    let err =
        NoiseModel::<N8>::for_task(Line::SPEC, Distribution::Uniform01, [Some(0.1); N8], None)
            .unwrap_err();
    assert_eq!(
        err,
        NoiseError::TaskSize {
            task: Line::SPEC,
            n: 7,
            given: 8
        }
    );
    // The size is checked first: before the sigmas' values and names.
    let err = NoiseModel::<N8>::for_task(Line::SPEC, Distribution::Gaussian, [None; N8], None)
        .unwrap_err();
    assert!(
        matches!(err, NoiseError::TaskSize { n: 7, given: 8, .. }),
        "{err:?}"
    );
    let err = NoiseModel::<N_TASK>::from_names(
        Plane::SPEC,
        Distribution::Gaussian,
        &[("bogus", 0.1)],
        None,
    )
    .unwrap_err();
    assert!(
        matches!(err, NoiseError::TaskSize { n: 8, given: 7, .. }),
        "{err:?}"
    );
}

#[test]
fn a_component_given_twice_is_duplicate_sigma() {
    for (task, names, index) in [
        // By its canonical and its short name.
        (Plane::SPEC, [("kappa_o", 0.5), ("kO", 0.5)], 0),
        // Twice by one name, with an invalid value: the duplicate is found first.
        (Plane::SPEC, [("y_p0", 0.01), ("y_p0", -1.0)], plane::Y_P0),
        (Line::SPEC, [("yP0", 0.01), ("y_p0", 0.01)], 6),
    ] {
        let err = if task.n() == N8 {
            NoiseModel::<N8>::from_names(task, Distribution::Gaussian, &names, None).map(|_| ())
        } else {
            NoiseModel::<N_TASK>::from_names(task, Distribution::Gaussian, &names, None).map(|_| ())
        }
        .unwrap_err();
        assert_eq!(
            err,
            NoiseError::DuplicateSigma {
                component: TaskComponent { task, index }
            }
        );
        let name = task.components[index].name;
        assert_eq!(
            err.to_string(),
            format!("sigma given twice for {name} of the {} task", task.name)
        );
    }
}

/// The other errors of a plane model name the plane's components, with
/// their units.
#[test]
fn plane_errors_name_the_planes_components() {
    let mut sigma = [None; N8];
    sigma[0] = Some(0.5);
    sigma[plane::X_P0] = Some(-1.0);
    let err = NoiseModel::for_task(Plane::SPEC, Distribution::Gaussian, sigma, None).unwrap_err();
    assert_eq!(
        err,
        NoiseError::InvalidSigma {
            component: plane_component(plane::X_P0),
            value: -1.0
        }
    );
    assert_eq!(
        err.to_string(),
        "sigma for x_p0 is -1 m: it must be finite and >= 0"
    );

    sigma[plane::X_P0] = Some(0.01);
    sigma[plane::Y_P0] = Some(0.02);
    let err = NoiseModel::for_task(
        Plane::SPEC,
        Distribution::Gaussian,
        sigma,
        Some(DMatrix::identity(2, 2)),
    )
    .unwrap_err();
    assert_eq!(
        err,
        NoiseError::CorrelationDimension {
            rows: 2,
            cols: 2,
            perturbed: vec![
                plane_component(0),
                plane_component(plane::X_P0),
                plane_component(plane::Y_P0)
            ],
        }
    );
    assert!(err.to_string().contains("(kappa_o, x_p0, y_p0)"), "{err}");

    // x_p0 and y_p0 perfectly correlated: the pivot of y_p0 fails.
    #[rustfmt::skip]
    let rho = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0]);
    let err =
        NoiseModel::for_task(Plane::SPEC, Distribution::Gaussian, sigma, Some(rho)).unwrap_err();
    assert!(
        matches!(err, NoiseError::CorrelationNotPositiveDefinite { index: 2, component, .. }
            if component == plane_component(plane::Y_P0)),
        "{err:?}"
    );
    assert!(err.to_string().contains("at row 2 (y_p0)"), "{err}");
}
