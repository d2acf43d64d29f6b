//! The obstacle set sent to the daemon: the known map, the newest tracked obstacles from the
//! obstacle topic, and what perception made of the newest scan, in that order of priority within
//! the wire's 64 obstacles (perception's pieces come nearest first, so the farthest are cut).

use cldnav_schema::capacity::MAX_OBSTACLES;
use cldnav_schema::motion::MotionWire;

/// Polygons with one motion each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Shapes {
    /// Convex polygons, fixed frame.
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// One motion per polygon.
    pub motions: Vec<MotionWire>,
}

impl Shapes {
    /// Static polygons.
    pub fn still(polygons: Vec<Vec<[f64; 2]>>) -> Self {
        let motions = vec![MotionWire::STATIC; polygons.len()];
        Self { polygons, motions }
    }

    /// Polygons with their motions (as many as polygons).
    pub fn moving(polygons: Vec<Vec<[f64; 2]>>, motions: Vec<MotionWire>) -> Self {
        debug_assert_eq!(polygons.len(), motions.len());
        Self { polygons, motions }
    }
}

/// The set for the daemon from `parts` in priority order, and how many polygons did not fit.
pub fn merged(parts: &[&Shapes]) -> (Shapes, usize) {
    let mut out = Shapes::default();
    let mut dropped = 0;
    for part in parts {
        for (p, m) in part.polygons.iter().zip(&part.motions) {
            if out.polygons.len() < MAX_OBSTACLES {
                out.polygons.push(p.clone());
                out.motions.push(*m);
            } else {
                dropped += 1;
            }
        }
    }
    (out, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_comes_first_and_the_rest_is_cut_at_the_wire() {
        let tri = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let map = Shapes::still(vec![tri.clone(); 40]);
        let tracked = Shapes::moving(vec![tri.clone(); 20], vec![MotionWire::velocity(1.0, 0.0); 20]);
        let scan = Shapes::still(vec![tri; 10]);
        let (set, dropped) = merged(&[&map, &tracked, &scan]);
        assert_eq!(set.polygons.len(), MAX_OBSTACLES);
        assert_eq!(dropped, 6);
        assert_eq!(set.motions[39], MotionWire::STATIC);
        assert_eq!(set.motions[40], MotionWire::velocity(1.0, 0.0));
    }
}
