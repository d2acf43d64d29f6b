//! The five navigation schemes of the paper's comparison, as configurations of one machinery,
//! and the term table that turns a mission's scheme into the terms of its programs.

use serde::{Deserialize, Serialize};

use super::mission::Mission;
use crate::problem::terms::{
    dynamics::Dynamics, input_bounds::InputBounds, learning::Learning, link_rate::LinkRate, rate::Rate,
    safety_distance::SafetyDistance, smoothness::Smoothness, speed::Speed, terminal::Terminal, tracking::Tracking,
    trust_region::TrustRegionBox,
};
use crate::problem::Term;

/// A navigation scheme: which collision model and which cost terms are active.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Robot and obstacles as discs with a large margin, tracking + communication (C0 + C1).
    PmmCommu,
    /// Shape-accurate dual constraints, fixed safety distance, tracking only (C0).
    Obca,
    /// Shape-accurate dual constraints, time-varying safety distance (C0 + C3).
    Rda,
    /// RDA plus communication (C0 + C1 + C3).
    RdaCommu,
    /// Communication-and-learning dual-driven: C0 + C1 + C2 + C3.
    Cld,
}

/// How a scheme keeps the robot off the obstacles. Every decision that depends on it (safety
/// distances, the guide's obstacles, pairs, guarded clearance, its term) is a method of this type
/// in the planner's `collision` module.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionModel {
    /// Discs around robot and obstacles; clearance between discs at least the PMM margin.
    PointMass,
    /// Exact convex shapes through the dual (lambda, mu) certificate, `d_h` fixed.
    DualFixed,
    /// Exact convex shapes, `d_h` a decision variable in `[d_min, d_max]` rewarded by C3.
    DualTimeVarying,
}

impl Scheme {
    /// All schemes, in the paper's order.
    pub const ALL: [Scheme; 5] = [Scheme::PmmCommu, Scheme::Obca, Scheme::Rda, Scheme::RdaCommu, Scheme::Cld];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::PmmCommu => "pmm-commu",
            Scheme::Obca => "obca",
            Scheme::Rda => "rda",
            Scheme::RdaCommu => "rda-commu",
            Scheme::Cld => "cld",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Scheme> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }

    /// The collision model.
    pub fn collision(self) -> CollisionModel {
        match self {
            Scheme::PmmCommu => CollisionModel::PointMass,
            Scheme::Obca => CollisionModel::DualFixed,
            Scheme::Rda | Scheme::RdaCommu | Scheme::Cld => CollisionModel::DualTimeVarying,
        }
    }

    /// Whether the communication term C1 is in the objective.
    pub fn uses_rate(self) -> bool {
        matches!(self, Scheme::PmmCommu | Scheme::RdaCommu | Scheme::Cld)
    }

    /// Whether the learning term C2 is in the objective.
    pub fn uses_learning(self) -> bool {
        matches!(self, Scheme::Cld)
    }

    /// Whether the safety-distance reward C3 is in the objective.
    pub fn uses_safety_reward(self) -> bool {
        self.collision() == CollisionModel::DualTimeVarying
    }
}

/// The terms of the mission's programs, in stamping order (the order fixes the program's
/// variable order, and with it the solver's path): dynamics, input bounds, trust region, safety
/// distance, the collision model's rows, tracking, speed, smoothness, and, when the scheme uses
/// them and the mission has sensors (and models), the rate link, C1 and C2. The link comes
/// before the terms that read it.
///
/// The weights go in divided by [`Weights::objective_scale`](super::settings::Weights::objective_scale)
/// (1 for the defaults).
pub(crate) fn term_table(m: &Mission) -> Vec<Box<dyn Term>> {
    let w = &m.weights.scaled();
    let scheme = m.scheme;
    let mut terms: Vec<Box<dyn Term>> = vec![
        Box::new(Dynamics),
        Box::new(InputBounds),
        Box::new(TrustRegionBox),
        Box::new(SafetyDistance { reward: scheme.uses_safety_reward(), weight: w.safety }),
        scheme.collision().term(),
        Box::new(Tracking { weight: w.tracking, heading: w.heading }),
        Box::new(Terminal { weight: w.tracking, tolerance: m.goal_tolerance }),
        Box::new(Speed { weight: w.speed }),
        Box::new(Smoothness { weight: w.smoothness }),
    ];
    let rate = scheme.uses_rate() && !m.sensors.is_empty();
    let learning = scheme.uses_learning() && !m.sensors.is_empty() && !m.models.is_empty();
    if rate || learning {
        terms.push(Box::new(LinkRate));
    }
    if rate {
        terms.push(Box::new(Rate { weight: w.rate }));
    }
    if learning {
        terms.push(Box::new(Learning { weight: w.learning }));
    }
    terms
}

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn term_tables_keep_their_stamping_order() {
        let mut m = Scenario::load("factory").expect("the built-in scenario is valid").mission;
        let base = ["dynamics", "input_bounds", "trust_region", "safety"];
        let tail = ["tracking", "terminal", "speed", "smoothness"];
        for (scheme, collision, extra) in [
            (Scheme::PmmCommu, "point_mass", &["link_rate", "rate"][..]),
            (Scheme::Obca, "collision_dual", &[][..]),
            (Scheme::Rda, "collision_dual", &[][..]),
            (Scheme::RdaCommu, "collision_dual", &["link_rate", "rate"][..]),
            (Scheme::Cld, "collision_dual", &["link_rate", "rate", "learning"][..]),
        ] {
            m.scheme = scheme;
            let names: Vec<&str> = term_table(&m).iter().map(|t| t.name()).collect();
            let expected: Vec<&str> = base.iter().chain([&collision]).chain(&tail).chain(extra).copied().collect();
            assert_eq!(names, expected, "{scheme}");
        }
        m.scheme = Scheme::Cld;
        m.sensors.clear();
        let names: Vec<&str> = term_table(&m).iter().map(|t| t.name()).collect();
        assert!(!names.contains(&"link_rate"), "no link without sensors: {names:?}");
    }
}
