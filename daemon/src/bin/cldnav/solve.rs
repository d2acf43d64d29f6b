//! `cldnav solve`: one replan from the scenario's start state, as text or JSON.

use std::io::Write;

use anyhow::Result;
use cldnav::planner::{PlanOutcome, PlanStatus, Planner, Snapshot, WarmStart};
use cldnav::scenario::Scenario;

use crate::{edge, SolveArgs};

/// Plans once; `Ok(false)` when the plan is neither `Ok` nor `Degraded`.
pub fn solve(args: SolveArgs, out: &mut dyn Write) -> Result<bool> {
    let mut sc = edge::load(&args.scenario)?;
    if let Some(s) = args.scheme {
        sc.mission.scheme = s.into();
    }
    let ledger = sc.mission.empty_ledger();
    let snapshot = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    let outcome = Planner::new().plan(&snapshot, &mut WarmStart::default());
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&solve_json(&sc, &outcome))?)?;
    } else {
        write_human(out, &sc, &outcome)?;
    }
    Ok(matches!(outcome.status, PlanStatus::Ok | PlanStatus::Degraded))
}

fn solve_json(sc: &Scenario, o: &PlanOutcome) -> serde_json::Value {
    let d = &o.diagnostics;
    let reason = match &o.status {
        PlanStatus::BadInput(r) => Some(r.clone()),
        _ => None,
    };
    serde_json::json!({
        "scenario": sc.mission.name,
        "scheme": sc.mission.scheme.name(),
        "status": o.status.name(),
        "reason": reason,
        "solve_ms": d.solve_ms,
        "mm_iterations": d.iterations.len(),
        "converged": d.converged,
        "seed": d.seed,
        "objective": d.objective,
        "states": o.plan.states,
        "controls": o.plan.controls,
        "clearance_m": o.plan.clearance,
        "rate_bps_hz": sc.mission.sensors.iter().zip(&o.plan.rates)
            .map(|(s, r)| (s.name.clone(), serde_json::json!(r)))
            .collect::<serde_json::Map<_, _>>(),
        "iterations": d.iterations,
        "obstacles_in_reach": d.obstacles_in_reach,
    })
}

fn write_human(out: &mut dyn Write, sc: &Scenario, o: &PlanOutcome) -> Result<()> {
    let d = &o.diagnostics;
    writeln!(out, "scenario {} / scheme {}: {}", sc.mission.name, sc.mission.scheme, o.status.name())?;
    if let PlanStatus::BadInput(r) = &o.status {
        writeln!(out, "  reason: {r}")?;
    }
    writeln!(
        out,
        "  solve {:.1} ms, {} MM iterations ({}), seed {}",
        d.solve_ms,
        d.iterations.len(),
        if d.converged { "converged" } else { "not converged" },
        d.seed.name()
    )?;
    for (i, it) in d.iterations.iter().enumerate() {
        writeln!(
            out,
            "  iter {i}: {} in {} IP iterations, {:.1} ms, merit {:.5}, gap {:.4}, trust {:.3} m{}",
            it.solver_status,
            it.solver_iterations,
            it.solve_ms,
            it.merit,
            it.surrogate_gap,
            it.trust_position,
            if it.accepted { "" } else { " (rejected)" }
        )?;
    }
    if let Some(it) = d.iterations.last() {
        let s = &it.size;
        writeln!(
            out,
            "  program: {} variables, {} rows ({} eq, {} ineq, {} SOC, {} exp, {} power)",
            s.variables,
            s.rows,
            s.zero_rows,
            s.nonnegative_rows,
            s.second_order_cones,
            s.exponential_cones,
            s.power_cones
        )?;
    }
    let ob = &d.objective;
    writeln!(
        out,
        "  objective {:.5}: c0 {:.5}  c1 {:.4}  c2 {:.5}  c3 {:.4}  speed {:.5}  smooth {:.5}",
        ob.total, ob.c0, ob.c1, ob.c2, ob.c3, ob.speed, ob.smoothness
    )?;
    let min_c = o.plan.clearance.iter().copied().fold(f64::INFINITY, f64::min);
    writeln!(
        out,
        "  min clearance {:.3} m over {} steps (d_min {})",
        min_c,
        o.plan.clearance.len(),
        sc.mission.settings.d_min
    )?;
    if let Some(last) = o.plan.states.last() {
        writeln!(out, "  end of horizon: x {:.3}, y {:.3}, theta {:.3}", last[0], last[1], last[2])?;
    }
    for (s, r) in sc.mission.sensors.iter().zip(&o.plan.rates) {
        let mean = r.iter().sum::<f64>() / r.len().max(1) as f64;
        writeln!(out, "  sensor {}: mean rate {:.3} bit/s/Hz", s.name, mean)?;
    }
    Ok(())
}
