//! `cldnav bench solver-settings`: dumped conic programs (`CLDNAV_DUMP_PROGRAMS`, Clarabel's JSON
//! format) re-solved under Clarabel setting variants. Per variant: the interior-point iterations,
//! the solver time (best of 3 per program), how many programs did not end `Solved`, and the
//! largest relative change of the optimal value against the first variant. Beside the solver
//! time, two parts of it: the setup alone (`DefaultSolver::new`: copies, KKT structure,
//! ordering, symbolic factorization), and a solve of a solver already set up whose data were
//! overwritten in place (Clarabel's `update_data`, the same sparsity pattern). Their difference
//! from the solver time is what keeping one program structure across MM iterations could save
//! per program (issue 14).

use std::path::{Path, PathBuf};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverError, SolverStatus, SupportedConeT};

use crate::planner::SolverOutcome;

/// Solves of each program under each variant; the fastest counts.
const SOLVES: usize = 3;

/// Why the comparison failed.
#[derive(Debug, thiserror::Error)]
pub enum SolverSettingsError {
    /// A program file could not be read.
    #[error("reading {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A program file is not a Clarabel JSON problem.
    #[error("{}: not a Clarabel program", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// Clarabel refused a program under a variant.
    #[error("setting up the solver (variant {variant})")]
    Solver {
        /// The variant's name.
        variant: &'static str,
        /// Clarabel's error.
        #[source]
        source: SolverError,
    },
}

/// The fields of Clarabel's JSON problem file that the comparison needs.
#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
pub struct Program {
    P: CscMatrix<f64>,
    q: Vec<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Program {
    /// Reads one dumped program.
    pub fn read(path: &Path) -> Result<Self, SolverSettingsError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SolverSettingsError::Read { path: path.to_path_buf(), source })?;
        serde_json::from_str(&text).map_err(|source| SolverSettingsError::Parse { path: path.to_path_buf(), source })
    }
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

/// The variants compared, the first being the reference for the optimal values.
pub fn variants() -> Vec<(&'static str, DefaultSettings<f64>)> {
    vec![
        ("previous", previous()),
        ("clarabel-default", DefaultSettings { verbose: false, ..DefaultSettings::default() }),
        ("no-equilibration", DefaultSettings { equilibrate_enable: false, ..previous() }),
        ("no-refinement", DefaultSettings { iterative_refinement_enable: false, ..previous() }),
        ("neither, tol 1e-6", loosened(1e-6)),
        ("planner (tol 1e-5)", planner(0.99)),
        ("neither, tol 1e-4", loosened(1e-4)),
        ("neither, tol 1e-3", loosened(1e-3)),
        ("planner, step 0.995", planner(0.995)),
        ("planner, step 0.95", planner(0.95)),
    ]
}

/// The planner's own settings at the step fraction `step`, without a time limit.
fn planner(step: f64) -> DefaultSettings<f64> {
    crate::planner::settings::clarabel_settings(step)
}

/// The planner's settings with gap and feasibility tolerances of `tol`.
fn loosened(tol: f64) -> DefaultSettings<f64> {
    DefaultSettings {
        equilibrate_enable: false,
        iterative_refinement_enable: false,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        ..previous()
    }
}

/// One variant's totals over all programs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VariantTotals {
    /// The variant's name.
    pub name: &'static str,
    /// Interior-point iterations, summed.
    pub ip_iterations: u32,
    /// Solver time, ms, summed over programs (each the best of 3).
    pub solver_ms: f64,
    /// Of it, the setup alone (`DefaultSolver::new`), ms, summed (each the best of 3).
    pub setup_ms: f64,
    /// `update_data` with the program's own data into a solver already set up, then the solve,
    /// ms, summed (each the best of 3); `None` when Clarabel refused an update for some program
    /// (presolve reduced it or zeros were dropped).
    pub updated_ms: Option<f64>,
    /// Programs that did not end `Solved`.
    pub unsolved: usize,
    /// Largest |obj - obj_ref| / max(1, |obj_ref|) against the first variant, over programs both
    /// solved.
    pub max_objective_change: f64,
}

/// One program's figures under one variant: best times (ms) of [`SOLVES`] cold solves, of their
/// setups, and of [`SOLVES`] in-place updates then solves (`None`: updates refused), with the
/// last cold solution's status, iterations and optimal value.
struct Timed {
    solve_ms: f64,
    setup_ms: f64,
    updated_ms: Option<f64>,
    status: SolverStatus,
    iterations: u32,
    objective: f64,
}

fn best_of(p: &Program, name: &'static str, settings: &DefaultSettings<f64>) -> Result<Timed, SolverSettingsError> {
    let setup = || {
        DefaultSolver::new(&p.P, &p.q, &p.A, &p.b, &p.cones, settings.clone())
            .map_err(|source| SolverSettingsError::Solver { variant: name, source })
    };
    let mut t = Timed {
        solve_ms: f64::INFINITY,
        setup_ms: f64::INFINITY,
        updated_ms: None,
        status: SolverStatus::Unsolved,
        iterations: 0,
        objective: f64::NAN,
    };
    for _ in 0..SOLVES {
        let started = std::time::Instant::now();
        let mut solver = setup()?;
        t.setup_ms = t.setup_ms.min(started.elapsed().as_secs_f64() * 1e3);
        solver.solve();
        t.solve_ms = t.solve_ms.min(started.elapsed().as_secs_f64() * 1e3);
        let s = &solver.solution;
        (t.status, t.iterations, t.objective) = (s.status, s.iterations, s.obj_val);
    }
    let mut solver = setup()?;
    solver.solve();
    for _ in 0..SOLVES {
        let started = std::time::Instant::now();
        if solver.update_data(&p.P, &p.q, &p.A, &p.b).is_err() {
            t.updated_ms = None;
            break;
        }
        solver.solve();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        t.updated_ms = Some(t.updated_ms.map_or(ms, |best: f64| best.min(ms)));
    }
    Ok(t)
}

/// Re-solves every program under every variant of [`variants`].
pub fn compare(programs: &[Program]) -> Result<Vec<VariantTotals>, SolverSettingsError> {
    let variants = variants();
    let mut totals: Vec<VariantTotals> = variants
        .iter()
        .map(|(name, _)| VariantTotals {
            name,
            ip_iterations: 0,
            solver_ms: 0.0,
            setup_ms: 0.0,
            updated_ms: Some(0.0),
            unsolved: 0,
            max_objective_change: 0.0,
        })
        .collect();
    for p in programs {
        let mut reference = f64::NAN;
        for (k, (name, settings)) in variants.iter().enumerate() {
            let timed = best_of(p, name, settings)?;
            let (status, obj) = (timed.status, timed.objective);
            let t = &mut totals[k];
            t.solver_ms += timed.solve_ms;
            t.setup_ms += timed.setup_ms;
            t.updated_ms = t.updated_ms.zip(timed.updated_ms).map(|(a, b)| a + b);
            t.ip_iterations += timed.iterations;
            let solved = SolverOutcome::Status(status).is_solved();
            if !solved {
                t.unsolved += 1;
            }
            if k == 0 {
                reference = if solved { obj } else { f64::NAN };
            } else if solved && reference.is_finite() {
                t.max_objective_change = t.max_objective_change.max((obj - reference).abs() / reference.abs().max(1.0));
            }
        }
    }
    Ok(totals)
}
