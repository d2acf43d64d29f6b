//! Every closed-loop replan on factory, re-solved from its recorded warm start, with its MM
//! iterations, slowest first (debug aid). Usage: cargo run --release --example replan_profile [N]
//! (N rows, default 25; PROFILE_CASE=i prints case i's whole outcome as JSON on stderr)
use cldnav::bench::closed_loop_cases;
use cldnav::planner::{Planner, Snapshot};
use cldnav::scenario::Scenario;

fn main() {
    let sc = Scenario::load("factory").expect("scenario");
    let m = &sc.mission;
    let cases = closed_loop_cases(&sc, 400);
    let mut planner = Planner::new();
    planner.set_program_dump(std::env::var_os("CLDNAV_DUMP_PROGRAMS").map(Into::into));
    let mut rows = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let snap = Snapshot { state: c.state, obstacles: &sc.obstacles, mission: m, ledger: &c.ledger };
        let mut warm = c.warm.clone();
        let out = planner.plan(&snap, &mut warm);
        let d = &out.diagnostics;
        if std::env::var("PROFILE_CASE").is_ok_and(|v| v == i.to_string()) {
            eprintln!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
        }
        let its: Vec<String> = d
            .iterations
            .iter()
            .map(|it| {
                format!(
                    "{}{}:{:.1}/{:.1}ms{}",
                    it.solver_iterations,
                    if it.solver_status.is_solved() { "" } else { "!" },
                    it.solver_ms,
                    it.solve_ms,
                    if it.accepted { "" } else { "x" }
                )
            })
            .collect();
        rows.push((
            d.solve_ms,
            format!(
                "{i:3} {:6.1}ms {} seed={} conv={} {}",
                d.solve_ms,
                out.status.name(),
                d.seed,
                d.converged,
                its.join(" ")
            ),
        ));
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    let show = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(25);
    for (_, r) in rows.iter().take(show) {
        println!("{r}");
    }
}
