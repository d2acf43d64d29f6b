//! Drives every scheme through a built-in scenario in closed loop and prints one line per scheme.
//! Usage: cargo run --release --example closed_loop_probe -- [scenario]
use cldnav::planner::scheme::Scheme;
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{run, RunLimits};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "factory".into());
    for scheme in Scheme::ALL {
        let mut sc = Scenario::load(&name).expect("scenario");
        sc.mission.scheme = scheme;
        let diag = std::env::var("PROBE_DIAG").is_ok_and(|v| v == scheme.name());
        let r = run(&sc, &RunLimits::default(), |rec, out, _| {
            if diag {
                let its: Vec<String> = out
                    .diagnostics
                    .iterations
                    .iter()
                    .map(|it| {
                        format!(
                            "{}{:+.4}/{:+.4}/{}ip/{:.1}ms/{}v",
                            if it.accepted { "A" } else { "R" },
                            it.merit - it.predicted_merit,
                            it.surrogate_gap,
                            it.solver_iterations,
                            it.solver_ms,
                            it.size.variables
                        )
                    })
                    .collect();
                println!(
                    "  {} {:.1}ms {:?} seeds {:?} {}",
                    rec.status,
                    rec.solve_ms,
                    out.diagnostics.seed,
                    out.diagnostics.seeds.iter().map(|(n, m)| format!("{n}:{m:.3}")).collect::<Vec<_>>(),
                    its.join(" ")
                );
            }
        });
        let mut ms: Vec<f64> = r.steps.iter().map(|s| s.solve_ms).collect();
        ms.sort_by(f64::total_cmp);
        let pct = |p: f64| ms[((ms.len() - 1) as f64 * p) as usize];
        let minc = r.steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min);
        let its: f64 = r.steps.iter().map(|s| s.mm_iterations as f64).sum::<f64>() / r.steps.len() as f64;
        let statuses: std::collections::BTreeMap<String, usize> =
            r.steps.iter().fold(Default::default(), |mut m, s| {
                *m.entry(s.status.clone()).or_default() += 1;
                m
            });
        if std::env::var("PROBE_TRACE").is_ok_and(|v| v == scheme.name()) {
            for (i, st) in r.steps.iter().enumerate() {
                println!(
                    "  {i}: ({:.3}, {:.3}, {:.3}) u ({:.3}, {:.3}) {} {:.1} ms its {} clear {:.3}",
                    st.state[0],
                    st.state[1],
                    st.state[2],
                    st.control[0],
                    st.control[1],
                    st.status,
                    st.solve_ms,
                    st.mm_iterations,
                    st.clearance
                );
            }
        }
        println!(
            "{scheme}: {:?} after {} steps at ({:.2}, {:.2}); min clearance {minc:.3}; bits {:?}; samples {:?}; solve p50 {:.1} p99 {:.1} ms; mean MM its {its:.2}; {statuses:?}",
            r.end, r.steps.len(), r.final_state[0], r.final_state[1],
            r.ledger.bits_per_sensor.iter().map(|b| format!("{:.3e}", b)).collect::<Vec<_>>(),
            r.ledger.samples_per_model.iter().map(|b| format!("{:.0}", b)).collect::<Vec<_>>(),
            pct(0.5), pct(0.99)
        );
    }
}
