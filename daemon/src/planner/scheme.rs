//! The five navigation schemes of the paper's comparison, as configurations of one machinery
//! (the term table that turns a scheme into the terms of a program is `context::term_table`).

use serde::{Deserialize, Serialize};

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

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
