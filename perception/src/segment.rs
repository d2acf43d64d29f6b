//! Scan returns into clusters: the adaptive breakpoint detector.
//!
//! Consecutive returns (in beam order) belong to one cluster unless the gap between them is
//! wider than a surface seen at a grazing angle could leave: `D = r sin(dphi) / sin(lambda -
//! dphi) + 3 sigma` (Borges and Aldon's adaptive breakpoint detector), with `r` the first
//! return's range, `dphi` the angle between the two beams (beams without a return between them
//! widen it), `lambda` the shallowest incidence angle on a surface that is still one surface
//! and `sigma` the range noise. The threshold grows with range and beam spacing as the gaps
//! between returns from one surface do, so a far wall stays one cluster and two near objects
//! stay two. Chosen over DBSCAN because the scan is already ordered by angle: one pass, no
//! neighbour search, and no density threshold that would have to change with range. A scan
//! that goes all the way round joins its last cluster to its first when they meet.

use std::ops::Range;

use crate::scan::Returns;

/// The clusters of `returns`, as index ranges into its points, in beam order. `increment` is
/// the scan's beam spacing, `lambda` the shallowest incidence angle (radians), `sigma` the range
/// noise (metres), `full_turn` whether the scan goes all the way round. A cluster joined across
/// the scan's end is returned as two ranges with the same cluster number (the second of the
/// returned pair).
pub fn clusters(
    returns: &Returns,
    increment: f64,
    lambda: f64,
    sigma: f64,
    full_turn: bool,
) -> Vec<(usize, Range<usize>)> {
    let n = returns.points.len();
    let mut out: Vec<(usize, Range<usize>)> = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k == n || breaks(returns, k - 1, k, increment, lambda, sigma) {
            out.push((out.len(), start..k));
            start = k;
        }
    }
    if full_turn && out.len() > 1 && !breaks_across_end(returns, increment, lambda, sigma) {
        if let Some(last) = out.last_mut() {
            last.0 = 0;
        }
    }
    out
}

/// Whether returns `a` and `b` (consecutive in beam order) lie on different surfaces.
fn breaks(returns: &Returns, a: usize, b: usize, increment: f64, lambda: f64, sigma: f64) -> bool {
    let beams = returns.beams[b].abs_diff(returns.beams[a]);
    gap_too_wide(returns, a, b, beams as f64 * increment.abs(), lambda, sigma)
}

/// Whether the last and first returns of a full-turn scan lie on different surfaces.
fn breaks_across_end(returns: &Returns, increment: f64, lambda: f64, sigma: f64) -> bool {
    let n = returns.points.len();
    let turn = (std::f64::consts::TAU / increment.abs()).round() as usize;
    let beams = (returns.beams[0] + turn).saturating_sub(returns.beams[n - 1]);
    gap_too_wide(returns, n - 1, 0, beams as f64 * increment.abs(), lambda, sigma)
}

fn gap_too_wide(returns: &Returns, a: usize, b: usize, dphi: f64, lambda: f64, sigma: f64) -> bool {
    if dphi >= lambda {
        return true;
    }
    let threshold = returns.ranges[a] * dphi.sin() / (lambda - dphi).sin() + 3.0 * sigma;
    (returns.points[b] - returns.points[a]).length() > threshold
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::{Scan, SensorPose};

    #[test]
    fn a_far_wall_is_one_cluster_and_a_box_in_front_of_it_another() {
        // A wall at x = 8 seen over +-0.5 rad, and a box at 3 m covering beams 40..60.
        let inc = 0.01;
        let ranges: Vec<f64> = (0..101)
            .map(|i| {
                let a: f64 = -0.5 + i as f64 * inc;
                if (40..60).contains(&i) {
                    3.0
                } else {
                    8.0 / a.cos()
                }
            })
            .collect();
        let scan = Scan {
            ranges: &ranges,
            angle_min: -0.5,
            angle_increment: inc,
            range_min: 0.1,
            range_max: 30.0,
            stamp_s: 0.0,
        };
        let r = scan.returns(SensorPose::default()).unwrap();
        let c = clusters(&r, inc, 10f64.to_radians(), 0.01, false);
        let ranges: Vec<_> = c.iter().map(|(_, r)| r.clone()).collect();
        assert_eq!(ranges, vec![0..40, 40..60, 60..101]);
    }
}
