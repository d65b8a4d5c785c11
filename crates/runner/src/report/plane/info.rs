//! What the plane report needs from `manifest.json`: the run's identity,
//! the task's names, q* and the GEM at q* (from [`Record::gem`], never the
//! line task's geometry), the noise, the plane's constants and the shot
//! configuration the arm is re-simulated with.

use crate::experiment::record::Record;
use crate::experiment::task::TaskModel;
use airgem_core::goal::TaskConfig;
use airgem_core::model::ModelKind;
use airgem_core::task::plane::{Plane, N as PLANE_N};
use airgem_core::task::{Component, TaskSpec};

/// The plane run, as the report draws it.
#[derive(Clone, Debug)]
pub(crate) struct PlaneRun {
    /// `manifest.name`.
    pub name: String,
    /// The engine that wrote the folder.
    pub engine: String,
    /// The manifest's identity hash.
    pub manifest_hash: String,
    /// The dynamics model.
    pub model: ModelKind,
    /// `manifest.seed` as JSON text.
    pub seed: String,
    /// `manifest.noise` as compact JSON text.
    pub noise: String,
    /// Shots planned per level.
    pub shots_per_level: u64,
    /// The task's names.
    pub spec: &'static TaskSpec,
    /// q*, SI, in task order.
    pub q_star: [f64; PLANE_N],
    /// The goal at q*, (x, y), m.
    pub goal_star: [f64; 2],
    /// The target (x_T, y_T), m.
    pub target: [f64; 2],
    /// ∂g_j/∂q_i at q* (2 rows of n), SI.
    pub jacobian: [[f64; PLANE_N]; 2],
    /// The GEM scales s_i, each component's unit.
    pub scales: [f64; PLANE_N],
    /// Noise scale per component at multiplier 1, SI.
    pub sigma: [f64; PLANE_N],
    /// The manifest's scaling name.
    pub scaling: String,
    /// The GEM subset (positions in q, task order).
    pub subset: Vec<usize>,
    /// The singular values of the scaled Jacobian over the subset, m per
    /// unit of u, largest first.
    pub sensitivities: Vec<f64>,
    /// The normal basis v_1, v_2 over the subset (subset order).
    pub normal_basis: Vec<Vec<f64>>,
    /// The scaled Jacobian J_s over the subset (2 rows of k).
    pub scaled_jacobian: Vec<Vec<f64>>,
    /// Tangent dimensions k − m (the columns t1, t2, …).
    pub tangent_dims: usize,
    /// Noise multipliers, one per level.
    pub levels: Vec<f64>,
    /// The plane's constants and the shot configuration.
    pub cfg: TaskConfig<Plane>,
}

fn array<const N: usize>(v: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| v.get(i).copied().unwrap_or(f64::NAN))
}

impl PlaneRun {
    /// The plane run of `rec`; `None` if `rec` is not of the plane task.
    pub fn of(rec: &Record) -> Option<PlaneRun> {
        let TaskModel::Plane(cfg) = rec.manifest.task_model() else {
            return None;
        };
        let m = &rec.manifest;
        let d = &rec.derived;
        let gem = &rec.gem;
        let goal_star = d
            .goal_star
            .as_ref()
            .map(|g| array::<2>(&g.values()))
            .unwrap_or([f64::NAN; 2]);
        let jacobian = [0, 1].map(|j| array::<PLANE_N>(gem.jacobian.get(j).map_or(&[], |r| r)));
        Some(PlaneRun {
            name: m.name.clone(),
            engine: rec.engine.clone(),
            manifest_hash: rec.hash.clone(),
            model: m.model,
            seed: m.seed.to_string(),
            noise: m.canonical()["noise"].to_string(),
            shots_per_level: m.units(),
            spec: m.task.spec(),
            q_star: array(&gem.q_star),
            goal_star,
            target: array(rec.target()),
            jacobian,
            scales: array(&gem.scales),
            sigma: array(&d.sigma.values()),
            scaling: d.scaling.clone(),
            subset: gem.subset.clone(),
            sensitivities: gem.sensitivities.clone(),
            normal_basis: gem.normal_basis.clone(),
            scaled_jacobian: gem.scaled_jacobian.clone(),
            tangent_dims: gem.tangent_basis.len(),
            levels: d.levels.clone(),
            cfg,
        })
    }

    /// The display symbol of component `i` (`κ_O`, …, `x_P0`, `y_P0`).
    pub fn symbol(&self, i: usize) -> &'static str {
        match i {
            0..=5 => super::super::symbols::symbol(Component::ALL[i]),
            6 => "x_P0",
            7 => "y_P0",
            _ => "?",
        }
    }

    /// The canonical name of component `i`.
    pub fn name_of(&self, i: usize) -> &'static str {
        self.spec.components.get(i).map_or("?", |c| c.name)
    }

    /// The unit of component `i`.
    pub fn unit_of(&self, i: usize) -> &'static str {
        self.spec.components.get(i).map_or("", |c| c.unit)
    }

    /// The subset's names, comma separated.
    pub fn subset_names(&self) -> String {
        self.subset
            .iter()
            .map(|&i| self.name_of(i))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// J_s v_i for the two normal directions: the matrix M with e ≈ M n
    /// for a shot's normal coordinates n (columns J_s v_1, J_s v_2), m per
    /// unit of u.
    pub fn normal_to_goal(&self) -> Option<[[f64; 2]; 2]> {
        if self.normal_basis.len() != 2 || self.scaled_jacobian.len() != 2 {
            return None;
        }
        let mut m = [[0.0; 2]; 2];
        for (j, row) in self.scaled_jacobian.iter().enumerate() {
            for (i, v) in self.normal_basis.iter().enumerate() {
                m[j][i] = row.iter().zip(v).map(|(a, b)| a * b).sum();
            }
        }
        m.iter().flatten().all(|x| x.is_finite()).then_some(m)
    }
}
