//! Re-solves dumped conic programs under Clarabel setting variants and prints, per variant, the
//! interior-point iterations, the solver time (best of 3 per program), how many did not end
//! `Solved`, and the largest relative change of the optimal value against the first variant.
//!
//! ```text
//! mkdir -p /tmp/programs
//! CLDNAV_DUMP_PROGRAMS=/tmp/programs cargo run --release --example replan_profile
//! cargo run --release --example clarabel_settings_probe -- /tmp/programs/*.json
//! ```
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// The fields of Clarabel's JSON problem file that this probe needs.
#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct Program {
    P: CscMatrix<f64>,
    q: Vec<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// The planner's settings before equilibration and refinement were turned off.
fn previous() -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        max_step_fraction: 0.99,
        max_iter: 100,
        tol_gap_abs: 1e-6,
        tol_gap_rel: 1e-6,
        tol_feas: 1e-6,
        iterative_refinement_reltol: 1e-10,
        iterative_refinement_abstol: 1e-10,
        iterative_refinement_max_iter: 1,
        ..DefaultSettings::default()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        return Err("usage: clarabel_settings_probe <program.json>...".into());
    }
    let mut programs = Vec::with_capacity(files.len());
    for f in &files {
        let p: Program = serde_json::from_str(&std::fs::read_to_string(f)?).map_err(|e| format!("{f}: {e}"))?;
        programs.push(p);
    }
    let variants: Vec<(&str, DefaultSettings<f64>)> = vec![
        ("previous", previous()),
        ("clarabel-default", DefaultSettings { verbose: false, ..DefaultSettings::default() }),
        ("no-equilibration", DefaultSettings { equilibrate_enable: false, ..previous() }),
        ("no-refinement", DefaultSettings { iterative_refinement_enable: false, ..previous() }),
        (
            "neither (planner)",
            DefaultSettings { equilibrate_enable: false, iterative_refinement_enable: false, ..previous() },
        ),
        (
            "neither, tol 1e-5",
            DefaultSettings {
                equilibrate_enable: false,
                iterative_refinement_enable: false,
                tol_gap_abs: 1e-5,
                tol_gap_rel: 1e-5,
                tol_feas: 1e-5,
                ..previous()
            },
        ),
    ];
    let n = variants.len();
    let (mut iterations, mut ms, mut unsolved, mut change) = (vec![0u32; n], vec![0.0; n], vec![0; n], vec![0.0f64; n]);
    for p in &programs {
        let mut reference = f64::NAN;
        for (k, (_, settings)) in variants.iter().enumerate() {
            let mut best = f64::INFINITY;
            let mut solution = None;
            for _ in 0..3 {
                let started = std::time::Instant::now();
                let mut solver = DefaultSolver::new(&p.P, &p.q, &p.A, &p.b, &p.cones, settings.clone())?;
                solver.solve();
                best = best.min(started.elapsed().as_secs_f64() * 1e3);
                solution = Some(solver.solution);
            }
            let s = solution.expect("three solves");
            ms[k] += best;
            iterations[k] += s.iterations;
            let solved = s.status == SolverStatus::Solved;
            if !solved {
                unsolved[k] += 1;
            }
            if k == 0 {
                reference = if solved { s.obj_val } else { f64::NAN };
            } else if solved && reference.is_finite() {
                change[k] = change[k].max((s.obj_val - reference).abs() / reference.abs().max(1.0));
            }
        }
    }
    println!("{} programs", programs.len());
    println!("{:18} {:>10} {:>10} {:>10} {:>12}", "variant", "ip iters", "solver ms", "unsolved", "max |dobj|");
    for (k, (name, _)) in variants.iter().enumerate() {
        println!("{name:18} {:10} {:10.1} {:10} {:12.2e}", iterations[k], ms[k], unsolved[k], change[k]);
    }
    Ok(())
}
