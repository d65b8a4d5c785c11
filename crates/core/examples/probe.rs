use airgem_core::goal::{shoot, ShotConfig};
use airgem_core::model::ModelKind;
use airgem_core::strike::StrikeRule;
use airgem_core::task::TaskVector;
fn main() {
    let q = TaskVector::TABLE3;
    for m in [ModelKind::Lagrange, ModelKind::Thesis] {
        let cfg = ShotConfig::for_model(m);
        println!("{m}: {:?}", shoot(&q, &cfg));
    }
    let mut cfg = ShotConfig::for_model(ModelKind::Thesis);
    cfg.strike_override = Some(StrikeRule::Exact);
    println!("thesis exact: {:?}", shoot(&q, &cfg));
    for rtol in [1e-8, 1e-10, 1e-12] {
        let mut cfg = ShotConfig::default();
        cfg.solver.rtol = rtol;
        cfg.solver.atol = rtol;
        println!("{rtol}: {:.15}", shoot(&q, &cfg).unwrap().y_final);
    }
    let t = std::time::Instant::now();
    let cfg = ShotConfig::default();
    let mut s = 0.0;
    for i in 0..100000 {
        let mut q = q;
        q.0[0] += i as f64 * 1e-9;
        s += shoot(&q, &cfg).unwrap().y_final;
    }
    println!("{} shots/s {s}", 100000.0 / t.elapsed().as_secs_f64());
}
