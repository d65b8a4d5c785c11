use airgem_core::gem::*;
use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::task::{Component, TaskVector};
fn main() {
    let q = TaskVector::TABLE3;
    for m in [ModelKind::Lagrange, ModelKind::Thesis] {
        let cfg = ShotConfig::for_model(m);
        let g = gradient(&q, &cfg).unwrap();
        println!("{m}: f={} grad={:?} evals={}", g.value, g.grad, g.rhs_evals);
        // central differences
        let mut fd = [0.0; 7];
        for i in 0..7 {
            let h = 1e-5 * q.0[i].abs().max(1e-3);
            let mut a = q;
            a.0[i] += h;
            let mut b = q;
            b.0[i] -= h;
            let mut a2 = q;
            a2.0[i] += 2.0 * h;
            let mut b2 = q;
            b2.0[i] -= 2.0 * h;
            let f = |x: &TaskVector| shoot(x, &cfg).unwrap().y_final;
            fd[i] = (8.0 * (f(&a) - f(&b)) - (f(&a2) - f(&b2))) / (12.0 * h);
        }
        println!("   fd ={:?}", fd);
        let h = hessian(&q, &cfg).unwrap();
        println!("   hess row0 {:?}", h.hessian[0]);
        let s = solve_for_target(&q, &cfg, 7.0, Component::YP0, None, 1e-10);
        println!("   solve yP0: {:?}", s);
        let s = solve_for_target(&q, &cfg, 7.0, Component::KappaA, None, 1e-10);
        println!("   solve kA: {:?}", s);
    }
    let cfg = ShotConfig::default();
    let t = std::time::Instant::now();
    for _ in 0..10000 {
        gradient(&q, &cfg).unwrap();
    }
    println!(
        "gradient: {:.2} us",
        t.elapsed().as_secs_f64() / 10000.0 * 1e6
    );
    let t = std::time::Instant::now();
    for _ in 0..10000 {
        shoot(&q, &cfg).unwrap();
    }
    println!("shot: {:.2} us", t.elapsed().as_secs_f64() / 10000.0 * 1e6);
    let t = std::time::Instant::now();
    for _ in 0..100 {
        hessian(&q, &cfg).unwrap();
    }
    println!("hessian: {:.2} us", t.elapsed().as_secs_f64() / 100.0 * 1e6);
}
