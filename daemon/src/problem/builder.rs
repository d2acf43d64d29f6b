//! The conic program builder: variables, affine expressions, cone rows, and the one mapping
//! from our constraint forms to Clarabel's conventions.
//!
//! Clarabel solves `min 1/2 x'Px + q'x  s.t.  Ax + s = b, s in K` with `P` upper triangular.
//! Every row here is written as "this affine expression is the slack": `s = e(x) = c + sum a_j x_j`,
//! so the row of `A` holds `-a_j` and `b` holds `c`. Cone conventions (Clarabel 0.11):
//! - zero cone: `s = 0`; nonnegative cone: `s >= 0`;
//! - second-order cone of dimension n: `s_0 >= ||(s_1, ..., s_{n-1})||_2`;
//! - exponential cone: `s_1 exp(s_0 / s_1) <= s_2`, `s_1 > 0`;
//! - power cone with exponent `a` in (0, 1): `s_0^a s_1^(1-a) >= |s_2|`, `s_0, s_1 >= 0`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultInfo, DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A decision variable (its column in the program).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Var(pub usize);

/// An affine expression `c + sum_j a_j x_j`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Affine {
    /// `(variable, coefficient)` pairs; repeated variables add up.
    pub terms: Vec<(Var, f64)>,
    /// The constant `c`.
    pub constant: f64,
}

impl Affine {
    /// The constant expression `c`.
    pub fn constant(c: f64) -> Self {
        Self { terms: Vec::new(), constant: c }
    }

    /// The expression `a x`.
    pub fn var(x: Var, a: f64) -> Self {
        Self { terms: vec![(x, a)], constant: 0.0 }
    }

    /// Adds `a x` to the expression.
    pub fn add(mut self, x: Var, a: f64) -> Self {
        self.terms.push((x, a));
        self
    }

    /// Adds `a x` in place.
    pub fn push(&mut self, x: Var, a: f64) {
        self.terms.push((x, a));
    }

    /// Adds a constant.
    pub fn plus(mut self, c: f64) -> Self {
        self.constant += c;
        self
    }

    /// Adds `k e` to the expression.
    pub fn add_scaled(mut self, e: &Affine, k: f64) -> Self {
        self.terms.extend(e.terms.iter().map(|&(x, a)| (x, a * k)));
        self.constant += e.constant * k;
        self
    }
}

/// The kind of a block of rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ConeKind {
    /// Equalities.
    Zero,
    /// Inequalities `>= 0`.
    Nonnegative,
    /// Second-order cone of the block's dimension.
    SecondOrder,
    /// Exponential cone (dimension 3).
    Exponential,
    /// Power cone (dimension 3) with this exponent.
    Power(f64),
}

/// Counts of each cone kind, for reports and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ProgramSize {
    /// Columns.
    pub variables: usize,
    /// Rows of `A`.
    pub rows: usize,
    /// Equality rows.
    pub zero_rows: usize,
    /// Inequality rows.
    pub nonnegative_rows: usize,
    /// Second-order cones.
    pub second_order_cones: usize,
    /// Exponential cones.
    pub exponential_cones: usize,
    /// Power cones.
    pub power_cones: usize,
    /// Nonzeros of `A`.
    pub nonzeros: usize,
}

impl ProgramSize {
    /// A proxy of the size of Clarabel's KKT system, which its factorizations scale with: the
    /// nonzeros of `A` plus one diagonal entry per row and per variable. The deadline predicts a
    /// solve's time from it (`planner::deadline`).
    pub fn work_units(&self) -> usize {
        self.nonzeros + self.rows + self.variables
    }
}

/// Accumulates a conic program.
#[derive(Debug, Default)]
pub struct ProgramBuilder {
    n: usize,
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    objective_constant: f64,
    a: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
    blocks: Vec<(ConeKind, usize)>,
    /// Where every solved program is written in Clarabel's JSON format, if anywhere.
    dump_dir: Option<std::path::PathBuf>,
}

/// Why a program could not be solved at all (a solve that runs and ends in any status is not an
/// error: its status is in [`ConicSolution::status`]).
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// Clarabel refused to set the program up (bad data or settings).
    #[error("Clarabel could not set up the program")]
    Setup(#[source] clarabel::solver::SolverError),
}

/// How a solve ended, with the primal solution.
#[derive(Debug, Clone)]
pub struct ConicSolution {
    /// Primal solution, one entry per variable.
    pub x: Vec<f64>,
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Objective value including the constant.
    pub objective: f64,
    /// Wall time of Clarabel's setup and solve, milliseconds.
    pub solver_ms: f64,
}

impl ConicSolution {
    /// Whether the status carries a usable primal point.
    pub fn usable(&self) -> bool {
        matches!(self.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
    }
}

impl ProgramBuilder {
    /// An empty program.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empties the builder, keeping its allocations.
    pub fn clear(&mut self) {
        self.n = 0;
        self.p.clear();
        self.q.clear();
        self.objective_constant = 0.0;
        self.a.clear();
        self.b.clear();
        self.blocks.clear();
    }

    /// A new variable.
    pub fn var(&mut self) -> Var {
        self.n += 1;
        self.q.push(0.0);
        Var(self.n - 1)
    }

    /// Adds `k x` to the objective.
    pub fn linear_cost(&mut self, x: Var, k: f64) {
        self.q[x.0] += k;
    }

    /// Adds `k e(x)` to the objective.
    pub fn affine_cost(&mut self, e: &Affine, k: f64) {
        for &(x, a) in &e.terms {
            self.q[x.0] += k * a;
        }
        self.objective_constant += k * e.constant;
    }

    /// Adds `k e(x)^2` (k >= 0) to the objective: `k c^2 + 2 k c a'x + k (a'x)^2`, the last
    /// stored as `1/2 x'Px` with `P = 2 k a a'` (upper triangle only).
    pub fn square_cost(&mut self, e: &Affine, k: f64) {
        for (i, &(xi, ai)) in e.terms.iter().enumerate() {
            self.q[xi.0] += 2.0 * k * ai * e.constant;
            self.p.push((xi.0, xi.0, 2.0 * k * ai * ai));
            for &(xj, aj) in &e.terms[i + 1..] {
                let (r, c) = (xi.0.min(xj.0), xi.0.max(xj.0));
                // An off-diagonal entry stands for both (r, c) and (c, r); a repeated variable
                // gets both halves on the diagonal.
                let scale = if r == c { 4.0 } else { 2.0 };
                self.p.push((r, c, scale * k * ai * aj));
            }
        }
        self.objective_constant += k * e.constant * e.constant;
    }

    fn row(&mut self, e: &Affine) {
        let r = self.b.len();
        for &(x, a) in &e.terms {
            self.a.push((r, x.0, -a));
        }
        self.b.push(e.constant);
    }

    fn block(&mut self, kind: ConeKind, dim: usize) {
        match (self.blocks.last_mut(), kind) {
            (Some((ConeKind::Zero, d)), ConeKind::Zero) | (Some((ConeKind::Nonnegative, d)), ConeKind::Nonnegative) => {
                *d += dim
            }
            _ => self.blocks.push((kind, dim)),
        }
    }

    /// `e(x) = 0`.
    pub fn zero(&mut self, e: &Affine) {
        self.row(e);
        self.block(ConeKind::Zero, 1);
    }

    /// `e(x) >= 0`.
    pub fn nonneg(&mut self, e: &Affine) {
        self.row(e);
        self.block(ConeKind::Nonnegative, 1);
    }

    /// `lo <= x <= hi`.
    pub fn bounds(&mut self, x: Var, lo: f64, hi: f64) {
        self.nonneg(&Affine::var(x, 1.0).plus(-lo));
        self.nonneg(&Affine::var(x, -1.0).plus(hi));
    }

    /// `e_0 >= ||(e_1, ..., e_{n-1})||_2`.
    pub fn second_order(&mut self, es: &[Affine]) {
        for e in es {
            self.row(e);
        }
        self.block(ConeKind::SecondOrder, es.len());
    }

    /// `t >= ||z||^2` as the second-order cone `(t + 1, t - 1, 2 z)`.
    pub fn square_bound(&mut self, t: &Affine, z: &[Affine]) {
        let mut es = vec![t.clone().plus(1.0), t.clone().plus(-1.0)];
        es.extend(z.iter().map(|e| Affine::default().add_scaled(e, 2.0)));
        self.second_order(&es);
    }

    /// `e_1 exp(e_0 / e_1) <= e_2`; with `e_1 = 1` this is `e_0 <= ln(e_2)`.
    pub fn exponential(&mut self, e0: &Affine, e1: &Affine, e2: &Affine) {
        self.row(e0);
        self.row(e1);
        self.row(e2);
        self.block(ConeKind::Exponential, 3);
    }

    /// `e_0^a e_1^(1-a) >= |e_2|`, `0 < a < 1`.
    pub fn power(&mut self, a: f64, e0: &Affine, e1: &Affine, e2: &Affine) {
        assert!(a > 0.0 && a < 1.0, "power cone exponent {a} outside (0, 1)");
        self.row(e0);
        self.row(e1);
        self.row(e2);
        self.block(ConeKind::Power(a), 3);
    }

    /// Sizes of the program built so far.
    pub fn size(&self) -> ProgramSize {
        let mut s = ProgramSize { variables: self.n, rows: self.b.len(), nonzeros: self.a.len(), ..Default::default() };
        for &(kind, dim) in &self.blocks {
            match kind {
                ConeKind::Zero => s.zero_rows += dim,
                ConeKind::Nonnegative => s.nonnegative_rows += dim,
                ConeKind::SecondOrder => s.second_order_cones += 1,
                ConeKind::Exponential => s.exponential_cones += 1,
                ConeKind::Power(_) => s.power_cones += 1,
            }
        }
        s
    }

    /// Writes every program this builder solves from now on into `dir` (`None`: stop), in
    /// Clarabel's own JSON format (`DefaultSolver::load_from_file` reads it back): to study
    /// solver settings offline or to report a solver bug. The caller chooses; the planner reads
    /// no environment.
    pub fn set_dump_dir(&mut self, dir: Option<std::path::PathBuf>) {
        self.dump_dir = dir;
    }

    /// Solves the program with Clarabel.
    pub fn solve(&self, settings: &DefaultSettings<f64>) -> Result<ConicSolution, SolveError> {
        self.solve_with(settings, None)
    }

    /// Solves the program with Clarabel, stopping it (status `CallbackTerminated`) after the
    /// first interior-point iteration that ends at or after `stop_at`. Unlike Clarabel's own
    /// time limit, which counts from the start of its iterations, the instant also covers the
    /// setup (KKT assembly, ordering, symbolic factorization): what a deadline needs.
    pub fn solve_until(
        &self,
        settings: &DefaultSettings<f64>,
        stop_at: std::time::Instant,
    ) -> Result<ConicSolution, SolveError> {
        self.solve_with(settings, Some(stop_at))
    }

    fn solve_with(
        &self,
        settings: &DefaultSettings<f64>,
        stop_at: Option<std::time::Instant>,
    ) -> Result<ConicSolution, SolveError> {
        let (m, n) = (self.b.len(), self.n);
        let (pi, pj, pv) = split(&self.p);
        let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let (ai, aj, av) = split(&self.a);
        let a = CscMatrix::new_from_triplets(m, n, ai, aj, av);
        let cones: Vec<SupportedConeT<f64>> = self
            .blocks
            .iter()
            .map(|&(kind, dim)| match kind {
                ConeKind::Zero => SupportedConeT::ZeroConeT(dim),
                ConeKind::Nonnegative => SupportedConeT::NonnegativeConeT(dim),
                ConeKind::SecondOrder => SupportedConeT::SecondOrderConeT(dim),
                ConeKind::Exponential => SupportedConeT::ExponentialConeT(),
                ConeKind::Power(a) => SupportedConeT::PowerConeT(a),
            })
            .collect();
        let started = std::time::Instant::now();
        let mut solver =
            DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, settings.clone()).map_err(SolveError::Setup)?;
        if let Some(stop_at) = stop_at {
            solver.set_termination_callback(move |_: &DefaultInfo<f64>| std::time::Instant::now() >= stop_at);
        }
        solver.solve();
        let solver_ms = started.elapsed().as_secs_f64() * 1e3;
        if let Some(dir) = &self.dump_dir {
            dump_program(&solver, dir);
        }
        let sol = &solver.solution;
        Ok(ConicSolution {
            x: sol.x.clone(),
            status: sol.status,
            iterations: sol.iterations,
            objective: sol.obj_val + self.objective_constant,
            solver_ms,
        })
    }
}

fn dump_program(solver: &DefaultSolver<f64>, dir: &std::path::Path) {
    use clarabel::solver::SolverJSONReadWrite;
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = dir.join(format!("program-{}-{k:05}.json", std::process::id()));
    let written = std::fs::File::create(&path).and_then(|mut f| solver.save_to_file(&mut f));
    if let Err(e) = written {
        tracing::warn!(path = %path.display(), error = %e, "could not dump the conic program");
    }
}

fn split(t: &[(usize, usize, f64)]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let mut i = Vec::with_capacity(t.len());
    let mut j = Vec::with_capacity(t.len());
    let mut v = Vec::with_capacity(t.len());
    for &(r, c, x) in t {
        i.push(r);
        j.push(c);
        v.push(x);
    }
    (i, j, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> DefaultSettings<f64> {
        DefaultSettings { verbose: false, ..DefaultSettings::default() }
    }

    fn fix(b: &mut ProgramBuilder, x: Var, v: f64) {
        b.zero(&Affine::var(x, 1.0).plus(-v));
    }

    #[test]
    fn quadratic_objective_closed_form() {
        // min (x - 2)^2 + 3 (x - y)^2 + (y + 1)^2: the gradient vanishes where
        // 8x - 6y = 4 and -6x + 8y = -2.
        let mut b = ProgramBuilder::new();
        let (x, y) = (b.var(), b.var());
        b.square_cost(&Affine::var(x, 1.0).plus(-2.0), 1.0);
        b.square_cost(&Affine::var(x, 1.0).add(y, -1.0), 3.0);
        b.square_cost(&Affine::var(y, 1.0).plus(1.0), 1.0);
        let s = b.solve(&settings()).unwrap();
        let det = 64.0 - 36.0;
        let xs = (4.0 * 8.0 - 6.0 * 2.0) / det;
        let ys = (8.0 * -2.0 + 6.0 * 4.0) / det;
        assert!((s.x[0] - xs).abs() < 1e-6 && (s.x[1] - ys).abs() < 1e-6, "{:?}", s.x);
        let obj = (xs - 2.0f64).powi(2) + 3.0 * (xs - ys).powi(2) + (ys + 1.0).powi(2);
        assert!((s.objective - obj).abs() < 1e-6);
    }

    #[test]
    fn second_order_cone_is_a_norm() {
        // min t  s.t. t >= ||(x - 3, y - 4)||, x = y = 0  ->  t = 5.
        let mut b = ProgramBuilder::new();
        let (t, x, y) = (b.var(), b.var(), b.var());
        b.linear_cost(t, 1.0);
        fix(&mut b, x, 0.0);
        fix(&mut b, y, 0.0);
        b.second_order(&[Affine::var(t, 1.0), Affine::var(x, 1.0).plus(-3.0), Affine::var(y, 1.0).plus(-4.0)]);
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 5.0).abs() < 1e-6, "{:?}", s.x);
        assert_eq!(b.size().second_order_cones, 1);
    }

    #[test]
    fn square_bound_is_a_square() {
        // min t s.t. t >= (x^2 + y^2), x = 1.5, y = -2  ->  t = 6.25.
        let mut b = ProgramBuilder::new();
        let (t, x, y) = (b.var(), b.var(), b.var());
        b.linear_cost(t, 1.0);
        fix(&mut b, x, 1.5);
        fix(&mut b, y, -2.0);
        b.square_bound(&Affine::var(t, 1.0), &[Affine::var(x, 1.0), Affine::var(y, 1.0)]);
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 6.25).abs() < 1e-6, "{:?}", s.x);
    }

    /// max g  s.t. g <= ln(1 + w), w = 3  ->  g = ln 4 (the variable `g` is `x[0]`).
    fn logarithm_program() -> ProgramBuilder {
        let mut b = ProgramBuilder::new();
        let (g, w) = (b.var(), b.var());
        b.linear_cost(g, -1.0);
        fix(&mut b, w, 3.0);
        b.exponential(&Affine::var(g, 1.0), &Affine::constant(1.0), &Affine::var(w, 1.0).plus(1.0));
        b
    }

    #[test]
    fn exponential_cone_is_a_logarithm() {
        let b = logarithm_program();
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 4f64.ln()).abs() < 1e-6, "{:?}", s.x);
    }

    /// The deadline's stop: an instant already past stops Clarabel after its first iteration
    /// (the callback is checked after each), one far off changes nothing.
    #[test]
    fn a_solve_stops_at_its_instant() {
        let b = logarithm_program();
        let now = std::time::Instant::now();
        let stopped = b.solve_until(&settings(), now).unwrap();
        assert_eq!(stopped.status, SolverStatus::CallbackTerminated);
        assert!(stopped.iterations <= 1, "{}", stopped.iterations);
        let later = now + std::time::Duration::from_secs(60);
        let whole = b.solve_until(&settings(), later).unwrap();
        assert_eq!(whole.status, SolverStatus::Solved);
        assert_eq!(whole.x, b.solve(&settings()).unwrap().x);
    }

    #[test]
    fn power_cones_are_powers() {
        // min t s.t. t >= n^(-b): (t, n, 1) with a = 1/(1+b); n = 2, b = 0.3781.
        let bexp = 0.3781;
        let mut b = ProgramBuilder::new();
        let (t, n) = (b.var(), b.var());
        b.linear_cost(t, 1.0);
        fix(&mut b, n, 2.0);
        b.power(1.0 / (1.0 + bexp), &Affine::var(t, 1.0), &Affine::var(n, 1.0), &Affine::constant(1.0));
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 2f64.powf(-bexp)).abs() < 1e-6, "{:?}", s.x);

        // min q s.t. q >= r^alpha: (q, 1, r) with a = 1/alpha; r = 1.3, alpha = 2.5.
        let mut b = ProgramBuilder::new();
        let (q, r) = (b.var(), b.var());
        b.linear_cost(q, 1.0);
        fix(&mut b, r, 1.3);
        b.power(1.0 / 2.5, &Affine::var(q, 1.0), &Affine::constant(1.0), &Affine::var(r, 1.0));
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 1.3f64.powf(2.5)).abs() < 1e-6, "{:?}", s.x);
        assert_eq!(b.size().power_cones, 1);
    }

    #[test]
    fn nonnegative_rows_and_bounds() {
        // max x + y s.t. x + 2y <= 4, 0 <= x <= 3, y >= 0 -> x = 3, y = 0.5.
        let mut b = ProgramBuilder::new();
        let (x, y) = (b.var(), b.var());
        b.linear_cost(x, -1.0);
        b.linear_cost(y, -1.0);
        b.nonneg(&Affine::constant(4.0).add(x, -1.0).add(y, -2.0));
        b.bounds(x, 0.0, 3.0);
        b.nonneg(&Affine::var(y, 1.0));
        let s = b.solve(&settings()).unwrap();
        assert!((s.x[0] - 3.0).abs() < 1e-6 && (s.x[1] - 0.5).abs() < 1e-6, "{:?}", s.x);
        assert_eq!(b.size().nonnegative_rows, 4);
    }
}
