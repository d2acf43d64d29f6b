//! The paper's comparison in closed loop on both built-in scenarios: every scheme runs, the
//! shape-accurate schemes never collide (exact check), CLD reaches the goal, the data ledger
//! agrees with an independent recomputation from the logged trajectory, and the report is
//! written. On `factory`, the paper's data and learning statements are checked and printed.
//!
//! One test function per scenario: its five runs are shared by all its assertions.

use cldnav::model::channel::{LinkBudget, Sensor};
use cldnav::model::geometry::{point_in_simple_polygon, separation, Pose2, Vec2};
use cldnav::model::kinematics::State;
use cldnav::planner::scheme::Scheme;
use cldnav::scenario::Scenario;
use cldnav::sim::closed_loop::{run, EndReason, Run, RunLimits};
use cldnav::sim::report::{findings, write_comparison, SchemeRun};
use cldnav::sim::summary::{silent_standstill, trajectory, RunSummary};

struct Measured {
    scheme: Scheme,
    run: Run,
    summary: RunSummary,
}

fn run_all(name: &str) -> (Scenario, Vec<Measured>) {
    let base = Scenario::load(name).expect("built-in scenario");
    let runs = Scheme::ALL
        .into_iter()
        .map(|scheme| {
            let mut sc = base.clone();
            sc.mission.scheme = scheme;
            let run = run(&sc, &RunLimits::default(), |_, _, _| {});
            let summary = RunSummary::of(&sc, scheme, &run);
            println!(
                "{name}/{scheme}: {:?} after {} steps, path {:.2} m, rmse {:.3} m, min clearance {:.3} m, \
                 bits {:?}, samples {:?}, error {:?}",
                summary.end_reason,
                summary.steps,
                summary.path_length_m,
                summary.tracking_rmse_m,
                summary.min_clearance_m,
                summary.data_bits,
                summary.samples,
                summary.classification_error
            );
            Measured { scheme, run, summary }
        })
        .collect();
    (base, runs)
}

/// `Gamma = log2(1 + N beta r^-alpha p / sigma^2)` written out from the sensor's parameters,
/// the region chosen by first match, without the model's `rate`.
fn spectral_efficiency(s: &Sensor, link: &LinkBudget, z: Vec2) -> f64 {
    let loss = s.regions.iter().find(|r| point_in_simple_polygon(&r.vertices, z)).map_or(s.default_loss, |r| r.loss);
    let r = (z - s.position).norm();
    (1.0 + link.array_gain * loss.beta * r.powf(-loss.alpha) * s.power_w / link.noise_w).log2()
}

/// Bits per sensor recomputed from the logged states: trapezoid rule over each step.
fn recomputed_bits(sc: &Scenario, states: &[State]) -> Vec<f64> {
    let m = &sc.mission;
    let dt = m.settings.step_s;
    sc.truth_sensors
        .iter()
        .map(|s| {
            states
                .windows(2)
                .map(|w| {
                    let (a, b) = (Vec2::new(w[0][0], w[0][1]), Vec2::new(w[1][0], w[1][1]));
                    m.link.bandwidth_hz
                        * dt
                        * 0.5
                        * (spectral_efficiency(s, &m.link, a) + spectral_efficiency(s, &m.link, b))
                })
                .sum()
        })
        .collect()
}

/// The checks every scenario must pass.
fn common_checks(sc: &Scenario, runs: &[Measured]) {
    let m = &sc.mission;
    for r in runs {
        let name = r.scheme.name();
        assert!(!r.run.steps.is_empty(), "{name}: ran no step");
        assert_ne!(r.run.end, EndReason::BadInput, "{name}: the planner refused its input");
        assert_ne!(r.run.end, EndReason::Deadlock, "{name}: a deadlock the planner did not report");
        assert_eq!(silent_standstill(sc, &r.run), None, "{name}: stood still in silence (step, seconds)");
        let states = trajectory(&r.run);
        // The ledger against an independent recomputation from the logged trajectory.
        let bits = recomputed_bits(sc, &states);
        for (k, (logged, again)) in r.run.ledger.bits_per_sensor.iter().zip(&bits).enumerate() {
            assert!(*again > 0.0, "{name}: sensor {k} sent nothing");
            assert!(
                (logged - again).abs() <= 1e-9 * again,
                "{name}: sensor {k}: ledger {logged} vs recomputed {again}"
            );
        }
        for (e, model) in m.models.iter().enumerate() {
            let from_bits: f64 = sc
                .truth_sensors
                .iter()
                .zip(&bits)
                .filter(|(s, _)| s.model == e)
                .map(|(_, b)| b / model.bits_per_sample)
                .sum();
            let logged = r.run.ledger.samples_per_model[e];
            assert!((logged - from_bits).abs() <= 1e-9 * from_bits, "{name}: model {e}: {logged} vs {from_bits}");
        }
        // Collisions against an independent exact check of every driven pose.
        if r.scheme != Scheme::PmmCommu {
            for (i, s) in states.iter().enumerate() {
                let pose = Pose2::new(s[0], s[1], s[2]);
                for (j, o) in sc.obstacles.iter().enumerate() {
                    let d = separation(&m.robot.footprint, pose, o).distance;
                    assert!(d > 0.0, "{name}: pose {i} touches obstacle {j} ({})", sc.obstacle_names[j]);
                }
            }
            assert_eq!(r.summary.collisions, 0, "{name}");
        }
    }
    let cld = runs.iter().find(|r| r.scheme == Scheme::Cld).expect("cld ran");
    assert_eq!(cld.run.end, EndReason::Goal, "CLD must reach the goal");
    let end = Vec2::new(cld.run.final_state[0], cld.run.final_state[1]);
    assert!((end - m.goal()).norm() <= m.goal_tolerance);

    // The report: every file, and the JSON's per-scheme fields.
    let dir = std::env::temp_dir().join(format!("cldnav-compare-{}-{}", m.name, std::process::id()));
    let scheme_runs: Vec<SchemeRun> =
        runs.iter().map(|r| SchemeRun { summary: r.summary.clone(), trajectory: trajectory(&r.run) }).collect();
    let files = write_comparison(&dir, sc, &scheme_runs).expect("report written");
    for f in &files {
        let len = std::fs::metadata(f).expect("written").len();
        assert!(len > 500, "{}: {len} bytes", f.display());
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&files[0]).unwrap()).unwrap();
    for r in runs {
        let s = &json["schemes"][r.scheme.name()];
        for key in ["reached_goal", "end_reason", "steps", "time_s", "collisions", "min_clearance_m", "path_length_m"] {
            assert!(!s[key].is_null(), "{}.{key}", r.scheme);
        }
        for key in ["tracking_rmse_m", "data_bits", "samples", "classification_error", "solve_ms"] {
            assert!(!s[key].is_null(), "{}.{key}", r.scheme);
        }
        assert_eq!(s["data_bits"].as_object().unwrap().len(), m.sensors.len());
        assert!(s["solve_ms"]["p99"].as_f64().unwrap() >= s["solve_ms"]["p50"].as_f64().unwrap());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn get(runs: &[Measured], s: Scheme) -> &RunSummary {
    &runs.iter().find(|r| r.scheme == s).expect("every scheme ran").summary
}

#[test]
fn factory_comparison() {
    let (sc, runs) = run_all("factory");
    common_checks(&sc, &runs);
    let summaries: Vec<RunSummary> = runs.iter().map(|r| r.summary.clone()).collect();
    for f in findings(&summaries) {
        println!("factory: [{}] {}: {}", if f.holds { "holds" } else { "does not hold" }, f.claim, f.measured);
    }
    let (cld, rda, obca) = (get(&runs, Scheme::Cld), get(&runs, Scheme::Rda), get(&runs, Scheme::Obca));
    println!(
        "factory: total data CLD {:.4e} bits, RDA {:.4e}, OBCA {:.4e}; CNN error CLD {:.5}, RDA {:.5}",
        cld.total_bits,
        rda.total_bits,
        obca.total_bits,
        cld.classification_error["cnn"],
        rda.classification_error["cnn"]
    );
    // Holds on factory: CLD passes the first obstacles on the north side, towards s1 (the CNN's
    // sensor), and the CNN gains samples and loses error against RDA. (Past ~1000 samples the
    // CNN's curve, b = 0.378, is the steeper of the two: its marginal error per sample is about
    // twice the SVM's, so that is where C2 pulls.)
    assert!(
        cld.classification_error["cnn"] < rda.classification_error["cnn"],
        "CLD's CNN error {} is not below RDA's {}",
        cld.classification_error["cnn"],
        rda.classification_error["cnn"]
    );
    assert!(cld.samples["cnn"] > rda.samples["cnn"]);
    // Does NOT hold on factory, so it is printed above and not asserted: CLD collects less data
    // in total than RDA and than OBCA (measured: -2.5 % and -8.9 %). RDA passes the crate and
    // the ramp on the south side, outside s2's NLoS shadow, in the same 23.4 s as CLD; CLD goes
    // north and crosses the shadow, losing more SVM data (s2) than it gains CNN data (s1). OBCA,
    // also north, is on the way 2.2 s longer and collects more simply by being out longer (its
    // data per second is CLD's within 0.5 %). The SVM's error is then higher under CLD than under
    // RDA, and so is the models' mean error, by a hair. See summary.md's "What we measured".
    //
    // PMM+Commu's disc margins do not fit the dense passage: it stops in front of it and must
    // say so (a `Stalled` plan). The detour along the guide may then take it round the racks to
    // the goal (measured: 25.3 m against RDA's 19.3 m), never through the passage.
    let pmm = get(&runs, Scheme::PmmCommu);
    assert!(pmm.stalled_plans > 0, "PMM+Commu's standstill is reported: {:?}", pmm.end_reason);
    assert!(
        !pmm.reached_goal || pmm.path_length_m >= 1.1 * rda.path_length_m,
        "PMM+Commu reached the goal without a detour: {:.2} m against RDA's {:.2} m",
        pmm.path_length_m,
        rda.path_length_m
    );
}

#[test]
fn warehouse_comparison() {
    let (sc, runs) = run_all("warehouse");
    common_checks(&sc, &runs);
    let summaries: Vec<RunSummary> = runs.iter().map(|r| r.summary.clone()).collect();
    for f in findings(&summaries) {
        println!("warehouse: [{}] {}: {}", if f.holds { "holds" } else { "does not hold" }, f.claim, f.measured);
    }
    // PMM+Commu's discs close the lane north of the forklift, the side every other scheme takes:
    // bay_3's and the forklift's circumradii (1.08 m, 0.70 m) plus the robot's (0.36 m) and the
    // 0.5 m margin, twice, need 3.49 m between centres 2.49 m apart. It stalls there, reports
    // it, and then detours along the guide (issue 11): it reaches the goal only the long way.
    let pmm = get(&runs, Scheme::PmmCommu);
    let rda = get(&runs, Scheme::Rda);
    assert!(
        pmm.end_reason == EndReason::Stalled || pmm.path_length_m > 1.1 * rda.path_length_m,
        "PMM+Commu neither stalled nor detoured: {:?} after {:.2} m (RDA {:.2} m)",
        pmm.end_reason,
        pmm.path_length_m,
        rda.path_length_m
    );
    assert!(pmm.stalled_plans > 0, "PMM+Commu's standstill in the lane is reported");
    // The data and learning statements hold here, by 0.5-1.5 % (printed above): margins of the
    // size of 0.2 s of mission time, so they are reported, not asserted.
}
