//! Replan timing on `factory` (criterion). `cldnav bench` prints the same workloads' percentiles
//! as JSON.

use std::hint::black_box;

use cldnav::bench::replan::{closed_loop_cases, obstacle_field};
use cldnav::planner::{Planner, Snapshot, WarmStart};
use cldnav::scenario::Scenario;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn cold(sc: &Scenario, planner: &mut Planner) -> usize {
    let ledger = sc.mission.empty_ledger();
    let snap = Snapshot::new(sc.start_state(), &sc.obstacles, &sc.mission, &ledger);
    planner.plan(&snap, &mut WarmStart::default()).diagnostics.iterations.len()
}

fn replans(c: &mut Criterion) {
    let sc = Scenario::load("factory").unwrap();
    let mut planner = Planner::new();
    let mut g = c.benchmark_group("factory");
    g.sample_size(30);
    g.bench_function("cld_cold_replan_h20", |b| b.iter(|| black_box(cold(&sc, &mut planner))));
    let cases = closed_loop_cases(&sc, 600);
    let mut i = 0;
    g.bench_function("cld_warm_replan_h20", |b| {
        b.iter(|| {
            let case = &cases[i % cases.len()];
            i += 1;
            let mut warm = case.warm.clone();
            let snap = Snapshot::new(case.state, &sc.obstacles, &sc.mission, &case.ledger);
            black_box(planner.plan(&snap, &mut warm).diagnostics.iterations.len())
        })
    });
    for h in [10, 20, 40] {
        let mut s = sc.clone();
        s.mission.settings.horizon = h;
        g.bench_with_input(BenchmarkId::new("cld_cold_replan_horizon", h), &s, |b, s| {
            b.iter(|| black_box(cold(s, &mut planner)))
        });
    }
    for n in [4, 8, 16, 32] {
        let s = obstacle_field(n);
        g.bench_with_input(BenchmarkId::new("cld_cold_replan_obstacles", n), &s, |b, s| {
            b.iter(|| black_box(cold(s, &mut planner)))
        });
    }
    g.finish();
}

criterion_group!(benches, replans);
criterion_main!(benches);
