//! Random traffic scenes on which the planner before issue 28 drove the robot into a mover (every
//! shape-accurate scheme: the robot braked in the mover's way and stood there): with braking
//! verified against the movers, the escapes and the yield seed, each reaches its goal without a
//! contact. And static scenes on which a robot that could not pass a gap stood in front of it:
//! it now tries another route. The scenes are the campaign's own (`cldnav campaign`,
//! `sim/traffic.rs`).

use cldnav::planner::scheme::Scheme;
use cldnav::planner::StatusKind;
use cldnav::sim::campaign::scene;
use cldnav::sim::closed_loop::{run, EndReason, RunLimits};
use cldnav::sim::traffic::TrafficClass;

/// `(class, seed)`: before the change, CLD, RDA+Commu and RDA collided on head-on 15, and OBCA,
/// RDA, RDA+Commu and CLD on mixed 4 and mixed 30.
const SCENES: [(TrafficClass, u64); 3] =
    [(TrafficClass::HeadOn, 15), (TrafficClass::Mixed, 4), (TrafficClass::Mixed, 30)];

#[test]
fn scenes_that_ended_in_contact_reach_the_goal() {
    let mut escapes = 0;
    for (class, seed) in SCENES {
        for scheme in [Scheme::Obca, Scheme::Rda, Scheme::RdaCommu, Scheme::Cld] {
            let mut sc = scene(class, seed).expect("a valid scene");
            sc.mission.scheme = scheme;
            let r = run(&sc, &RunLimits::default(), |_, _, _| {});
            let contact = r.steps.iter().find(|s| s.collided()).map(|s| (s.time_s, s.contact()));
            assert_eq!(r.end, EndReason::Goal, "{} {class:?} {seed}: contact {contact:?}", scheme.name());
            escapes += r.steps.iter().filter(|s| s.status == StatusKind::Escape).count();
        }
    }
    assert!(escapes > 0, "some of these runs escaped a predicted strike");
}

/// `(seed, scheme)` of the campaign's `clutter` class that reported `Stalled` in front of a gap
/// before passages could be closed (issue 28, item 9), each with a way round the wall: each
/// now closes the gap to its guide and reaches the goal by another route.
const STALLED_WITH_A_ROUTE_LEFT: [(u64, Scheme); 3] = [(27, Scheme::Obca), (42, Scheme::Rda), (25, Scheme::RdaCommu)];

#[test]
fn a_robot_that_cannot_pass_a_gap_takes_another_route() {
    for (seed, scheme) in STALLED_WITH_A_ROUTE_LEFT {
        let mut sc = scene(TrafficClass::Clutter, seed).expect("a valid scene");
        sc.mission.scheme = scheme;
        let r = run(&sc, &RunLimits::default(), |_, _, _| {});
        let closed = r.steps.iter().map(|s| s.blocked_passages).max().unwrap_or(0);
        assert_eq!(r.end, EndReason::Goal, "{} clutter {seed}: {closed} passages closed", scheme.name());
        assert!(closed >= 1, "{} clutter {seed}: got there without closing a passage", scheme.name());
    }
}

/// `head-on` 37: the cart comes down the aisle on the robot's line and turns off into a side
/// lane at 9.33 s, into RDA+Commu passing it at 0.16 m; no escape exists once it turns (the
/// hindsight check's latest is 9.2 s). With the site's lanes (the scene's `[[lanes]]`, one of
/// them a lane no mover takes) the planner predicts the turn either way beside the straight run
/// and reaches the goal; without them the
/// same scene still ends in the contact, so the lanes are what avoids it.
#[test]
fn a_cart_that_may_turn_off_at_a_junction_is_not_passed_there() {
    let mut sc = scene(TrafficClass::HeadOn, 37).expect("a valid scene");
    sc.mission.scheme = Scheme::RdaCommu;
    let names: Vec<&str> = sc.mission.lanes.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["cart0-aisle", "cart0-side", "lane0"], "the aisle, the side lane and one no mover takes");
    let r = run(&sc, &RunLimits::default(), |_, _, _| {});
    let contact = r.steps.iter().find(|s| s.collided()).map(|s| (s.time_s, s.contact()));
    assert_eq!(r.end, EndReason::Goal, "with the lanes: contact {contact:?}");
    sc.mission.lanes.clear();
    let r = run(&sc, &RunLimits::default(), |_, _, _| {});
    assert_eq!(r.end, EndReason::Collision, "without the lanes the cart's turn meets the robot");
}
