//! The digest of a plan: what a trace keeps of a plan it omits, so that replay can say it
//! regenerated that plan bit for bit.
//!
//! FNV-1a 64 (the `fnv` crate) over the plan's numbers as IEEE-754 bits, little-endian, each
//! sequence preceded by its length: states, controls, clearances, then the rates sensor by
//! sensor. Not a cryptographic hash: it guards against a replay that differs, not against a file
//! forged to match. Written as 16 lowercase hex digits (a JSON number would lose bits above 2^53
//! in JavaScript and in Foxglove).

use std::hash::Hasher;

use crate::planner::Plan;

/// The digest of `plan`, as 16 lowercase hex digits.
pub fn plan_digest(plan: &Plan) -> String {
    let mut h = fnv::FnvHasher::default();
    length(&mut h, plan.states.len());
    plan.states.iter().for_each(|s| numbers(&mut h, s));
    length(&mut h, plan.controls.len());
    plan.controls.iter().for_each(|u| numbers(&mut h, u));
    length(&mut h, plan.clearance.len());
    numbers(&mut h, &plan.clearance);
    length(&mut h, plan.rates.len());
    for r in &plan.rates {
        length(&mut h, r.len());
        numbers(&mut h, r);
    }
    format!("{:016x}", h.finish())
}

fn length(h: &mut fnv::FnvHasher, n: usize) {
    h.write(&(n as u64).to_le_bytes());
}

fn numbers(h: &mut fnv::FnvHasher, values: &[f64]) {
    values.iter().for_each(|v| h.write(&v.to_bits().to_le_bytes()));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a 64 written out: offset basis, then per byte xor and multiply by the FNV prime.
    fn fnv1a(bytes: &[u8]) -> u64 {
        bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
    }

    fn plan() -> Plan {
        Plan {
            states: vec![[0.0, 1.0, -0.5], [0.1, 1.0, -0.5]],
            controls: vec![[0.5, 0.0]],
            clearance: vec![f64::INFINITY],
            rates: vec![vec![2.5]],
        }
    }

    #[test]
    fn the_digest_is_fnv1a_over_the_lengths_and_bits() {
        let mut bytes = Vec::new();
        let mut num = |v: f64| bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        let p = plan();
        let mut expect = Vec::new();
        expect.extend_from_slice(&2u64.to_le_bytes());
        for v in [0.0, 1.0, -0.5, 0.1, 1.0, -0.5] {
            num(v);
        }
        expect.append(&mut bytes);
        expect.extend_from_slice(&1u64.to_le_bytes());
        expect.extend_from_slice(&0.5f64.to_bits().to_le_bytes());
        expect.extend_from_slice(&0.0f64.to_bits().to_le_bytes());
        expect.extend_from_slice(&1u64.to_le_bytes());
        expect.extend_from_slice(&f64::INFINITY.to_bits().to_le_bytes());
        expect.extend_from_slice(&1u64.to_le_bytes());
        expect.extend_from_slice(&1u64.to_le_bytes());
        expect.extend_from_slice(&2.5f64.to_bits().to_le_bytes());
        assert_eq!(plan_digest(&p), format!("{:016x}", fnv1a(&expect)));
        // The published FNV-1a 64 vector for "a", through the same closed form.
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn one_bit_anywhere_changes_the_digest() {
        let base = plan_digest(&plan());
        let mut p = plan();
        p.states[1][0] = f64::from_bits(p.states[1][0].to_bits() ^ 1);
        assert_ne!(plan_digest(&p), base);
        let mut p = plan();
        p.rates[0][0] = -p.rates[0][0];
        assert_ne!(plan_digest(&p), base);
        let mut p = plan();
        p.controls.clear();
        assert_ne!(plan_digest(&p), base, "a length is part of the digest");
        assert_eq!(base.len(), 16);
    }
}
