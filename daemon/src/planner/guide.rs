//! The coarse guide: a collision-free polyline around inflated obstacles, by a visibility
//! graph (shortest path among the inflated obstacles' vertices), and a rollout that follows it.
//!
//! Linearised collision rows cannot choose a side of an obstacle; the guide does. Its polyline
//! seeds the MM iterate (through [`follow`]), while the cost still tracks the user's reference.
//! The visibility graph among obstacle vertices depends only on the obstacles and the
//! inflation, so it is kept and reused until they change; start and goal are connected per call.

use super::reference::{approach_speed, Polyline};
use crate::model::geometry::{segment_crosses, ConvexPolygon2, Vec2};
use crate::model::kinematics::{angle_diff, Control, ControlLimits, Kinematics, State};

/// A visibility graph around a set of inflated obstacles.
#[derive(Debug, Clone)]
pub struct Guide {
    obstacles: Vec<ConvexPolygon2>,
    blocked: Vec<ConvexPolygon2>,
    nodes: Vec<Vec2>,
    /// The obstacle each node is a vertex of.
    owners: Vec<usize>,
    visible: Vec<Vec<(usize, f64)>>,
    fingerprint: u64,
}

/// A fingerprint of obstacles and inflation, to tell when a guide must be rebuilt.
pub fn fingerprint(obstacles: &[ConvexPolygon2], inflation: f64) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    inflation.to_bits().hash(&mut h);
    for o in obstacles {
        for v in o.vertices() {
            v.x.to_bits().hash(&mut h);
            v.y.to_bits().hash(&mut h);
        }
        u64::MAX.hash(&mut h);
    }
    h.finish()
}

impl Guide {
    /// Builds the graph: obstacles are inflated by `inflation` for blocking, and their vertices,
    /// inflated 5 % further, are the nodes (a node inside another blocked polygon is dropped).
    pub fn build(obstacles: &[ConvexPolygon2], inflation: f64) -> Self {
        let blocked: Vec<ConvexPolygon2> = obstacles.iter().map(|o| o.inflated(inflation)).collect();
        let (nodes, owners): (Vec<Vec2>, Vec<usize>) = obstacles
            .iter()
            .enumerate()
            .flat_map(|(i, o)| {
                o.inflated(inflation * 1.05 + 1e-3).vertices().iter().map(|v| (*v, i)).collect::<Vec<_>>()
            })
            .filter(|(p, _)| !blocked.iter().any(|b| b.contains(*p)))
            .unzip();
        let mut visible = vec![Vec::new(); nodes.len()];
        for i in 0..nodes.len() {
            for j in i + 1..nodes.len() {
                if !blocked.iter().any(|b| segment_crosses(b, nodes[i], nodes[j])) {
                    let d = (nodes[i] - nodes[j]).norm();
                    visible[i].push((j, d));
                    visible[j].push((i, d));
                }
            }
        }
        Self {
            obstacles: obstacles.to_vec(),
            blocked,
            nodes,
            owners,
            visible,
            fingerprint: fingerprint(obstacles, inflation),
        }
    }

    /// The fingerprint of the obstacles and inflation this graph was built for.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    fn clear(blockers: &[ConvexPolygon2], a: Vec2, b: Vec2) -> bool {
        blockers.iter().all(|poly| !segment_crosses(poly, a, b))
    }

    /// How far outside obstacle `i` the point `p` lies, measured like the mitred inflation (the
    /// largest signed distance to an edge line): `p` is in `blocked[i]` when it is at most the
    /// inflation.
    fn depth(&self, i: usize, p: Vec2) -> f64 {
        let o = &self.obstacles[i];
        o.normals().iter().zip(o.offsets()).map(|(n, h)| n.dot(&p) - h).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The blockers of edges that start (or end) at the points `ends`: each inflated obstacle,
    /// except that one containing an end is shrunk to 90 % of that end's distance to the
    /// obstacle (dropped when the end is inside the obstacle itself). A robot inside an inflated
    /// margin can leave it, but not through the obstacle's side that it is close to, nor between
    /// two obstacles whose margins it is in: the gap rule holds for the first edge too.
    fn blockers(&self, ends: &[Vec2]) -> Vec<ConvexPolygon2> {
        let mut out = Vec::with_capacity(self.blocked.len());
        for (i, b) in self.blocked.iter().enumerate() {
            let inside: Vec<f64> = ends.iter().filter(|p| b.contains(**p)).map(|p| self.depth(i, *p)).collect();
            match inside.iter().copied().reduce(f64::min) {
                None => out.push(b.clone()),
                Some(d) if d > 1e-6 => out.push(self.obstacles[i].inflated(0.9 * d)),
                Some(_) => {}
            }
        }
        out
    }

    /// Shortest collision-free polyline from `start` to `goal`, or the straight segment when no
    /// path exists ([`Self::route`]).
    pub fn path(&self, start: Vec2, goal: Vec2) -> Vec<Vec2> {
        self.route(start, goal).unwrap_or_else(|| vec![start, goal])
    }

    /// Shortest collision-free polyline from `start` to `goal`, `None` when there is none.
    /// Polygons that contain the start (or the goal) block its own edges only shrunk to the
    /// start's distance (`blockers`), so a robot already inside an inflated margin can leave it.
    pub fn route(&self, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
        self.route_without(start, goal, &vec![false; self.nodes.len()])
    }

    /// The shortest route that passes the first obstacle `primary` bends around on its other
    /// side: the nodes of that obstacle on the primary's side of the line from `start` to `goal`
    /// are banned. `None` when the primary is straight or no such route exists.
    pub fn alternative(&self, start: Vec2, goal: Vec2, primary: &[Vec2]) -> Option<Vec<Vec2>> {
        let bend = *primary.get(1).filter(|_| primary.len() > 2)?;
        let k = self.nodes.iter().position(|n| (n - bend).norm() < 1e-12)?;
        let owner = self.owners[k];
        let side = |p: Vec2| {
            let (d, e) = (goal - start, p - start);
            d.x * e.y - d.y * e.x
        };
        let s_bend = side(bend);
        let banned: Vec<bool> =
            self.nodes.iter().zip(&self.owners).map(|(n, o)| *o == owner && side(*n) * s_bend > 0.0).collect();
        self.route_without(start, goal, &banned)
    }

    fn route_without(&self, start: Vec2, goal: Vec2, banned: &[bool]) -> Option<Vec<Vec2>> {
        let (from_start, to_goal) = (self.blockers(&[start]), self.blockers(&[goal]));
        if Self::clear(&self.blockers(&[start, goal]), start, goal) {
            return Some(vec![start, goal]);
        }
        // Dijkstra over nodes 0..n (obstacle vertices), n = start, n + 1 = goal.
        let n = self.nodes.len();
        let (s, g) = (n, n + 1);
        let point = |i: usize| {
            if i == s {
                start
            } else if i == g {
                goal
            } else {
                self.nodes[i]
            }
        };
        let mut dist = vec![f64::INFINITY; n + 2];
        let mut prev = vec![usize::MAX; n + 2];
        let mut done = vec![false; n + 2];
        dist[s] = 0.0;
        while let Some(u) =
            (0..n + 2).filter(|&i| !done[i] && dist[i].is_finite()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        {
            done[u] = true;
            if u == g {
                break;
            }
            let mut relax = |v: usize, w: f64| {
                if dist[u] + w < dist[v] {
                    dist[v] = dist[u] + w;
                    prev[v] = u;
                }
            };
            if u < n {
                for &(v, w) in &self.visible[u] {
                    if !banned[v] {
                        relax(v, w);
                    }
                }
            } else {
                for v in (0..n).filter(|&v| !banned[v]) {
                    if Self::clear(&from_start, start, self.nodes[v]) {
                        relax(v, (start - self.nodes[v]).norm());
                    }
                }
            }
            if u != s && Self::clear(&to_goal, point(u), goal) {
                relax(g, (point(u) - goal).norm());
            }
        }
        if !dist[g].is_finite() {
            return None;
        }
        let mut out = vec![goal];
        let mut k = g;
        while prev[k] != usize::MAX {
            k = prev[k];
            out.push(point(k));
        }
        out.reverse();
        Some(out)
    }
}

/// Parameters of the path follower that turns a guide polyline into a dynamically feasible seed.
#[derive(Debug, Clone, Copy)]
pub struct Follower {
    /// Kinematics of the robot.
    pub kinematics: Kinematics,
    /// Control limits.
    pub limits: ControlLimits,
    /// Cruising speed, m/s.
    pub nominal_speed: f64,
    /// Step length, seconds.
    pub dt: f64,
}

/// Follows `path` from `s0` with a pure-pursuit law for `horizon` steps, starting from the
/// applied control `u_prev`. Returns the controls; every control respects the box and rate limits,
/// so the exact rollout of the result is a consistent linearization point for the MM loop.
///
/// Law: look-ahead point at `L = max(0.6, 3 v_nom T0)` along the path; turn rate
/// `omega = 2 v sin(a) / L` with `a` the bearing of the look-ahead point; speed
/// `v = approach_speed(remaining) * max(0, cos a)`.
pub fn follow(f: &Follower, path: &Polyline, s0: State, u_prev: Control, horizon: usize) -> Vec<Control> {
    let lookahead = (3.0 * f.nominal_speed * f.dt).max(0.6);
    let decel = 0.5 * f.limits.rate[0];
    let mut s = s0;
    let mut u = u_prev;
    let mut progress = 0.0;
    let mut controls = Vec::with_capacity(horizon);
    for _ in 0..horizon {
        let p = Vec2::new(s[0], s[1]);
        progress = path.project(p, progress);
        let (target, _) = path.at(progress + lookahead);
        let bearing = angle_diff((target.y - p.y).atan2(target.x - p.x), s[2]);
        let remaining = path.length() - progress;
        let near = (target - p).norm().max(1e-3);
        let v_goal = approach_speed(f.nominal_speed, decel, remaining) * bearing.cos().max(0.0);
        let v_goal = if remaining < 0.02 { 0.0 } else { v_goal };
        // Keep turning while slowed down for a target behind: curvature times at least 0.2 m/s.
        let omega = 2.0 * v_goal.max(0.2) * bearing.sin() / near.max(0.2);
        let psi_goal = match f.kinematics {
            Kinematics::Unicycle => omega,
            Kinematics::Ackermann { wheelbase } => (omega * wheelbase / v_goal.max(0.05)).atan(),
        };
        let goal = [v_goal, psi_goal];
        for i in 0..2 {
            let step = f.limits.rate[i] * f.dt;
            u[i] = (u[i] + (goal[i] - u[i]).clamp(-step, step)).clamp(f.limits.min[i], f.limits.max[i]);
        }
        controls.push(u);
        s = f.kinematics.step(s, u, f.dt);
    }
    controls
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes() -> Vec<ConvexPolygon2> {
        vec![
            ConvexPolygon2::rectangle(Vec2::new(5.0, 0.0), Vec2::new(2.0, 2.0), 0.0).unwrap(),
            ConvexPolygon2::rectangle(Vec2::new(9.0, 0.5), Vec2::new(1.0, 3.0), 0.3).unwrap(),
        ]
    }

    #[test]
    fn guide_goes_around_and_stays_clear() {
        let obs = boxes();
        let g = Guide::build(&obs, 0.4);
        let path = g.path(Vec2::new(0.0, 0.0), Vec2::new(14.0, 0.0));
        assert!(path.len() > 2, "must bend around the boxes: {path:?}");
        for w in path.windows(2) {
            for o in &obs {
                assert!(!segment_crosses(&o.inflated(0.4), w[0], w[1]), "segment {w:?} crosses");
            }
        }
        let len: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        assert!(len < 16.0, "shortest path is short: {len}");
        assert_eq!(g.fingerprint(), fingerprint(&obs, 0.4));
        assert_ne!(g.fingerprint(), fingerprint(&obs, 0.5));
    }

    #[test]
    fn the_guide_never_routes_through_a_gap_narrower_than_the_inflation_allows() {
        // A 0.36 m gap at y = 5 between two blocks; inflation 0.3 (half of 0.4 m + 2 x 0.1 m).
        let north = ConvexPolygon2::rectangle(Vec2::new(6.5, 6.34), Vec2::new(1.0, 2.32), 0.0).unwrap();
        let south = ConvexPolygon2::rectangle(Vec2::new(6.5, 3.66), Vec2::new(1.0, 2.32), 0.0).unwrap();
        let gap = ConvexPolygon2::rectangle(Vec2::new(6.5, 5.0), Vec2::new(1.0, 0.35), 0.0).unwrap();
        let g = Guide::build(&[north, south], 0.3);
        // From far away, and from a start inside both margins right in front of the gap.
        for start in [Vec2::new(1.0, 5.0), Vec2::new(5.75, 4.95)] {
            let path = g.route(start, Vec2::new(12.0, 5.0)).expect("a way round the blocks");
            assert!(path.len() > 2, "{path:?}");
            for w in path.windows(2) {
                assert!(!segment_crosses(&gap, w[0], w[1]), "through the gap from {start:?}: {path:?}");
            }
            let alt = g.alternative(start, Vec2::new(12.0, 5.0), &path).expect("the other side");
            assert!((alt[1].y - 5.0) * (path[1].y - 5.0) < 0.0, "other side: {alt:?} vs {path:?}");
        }
        // Gap wide enough: 0.8 m > 2 x 0.3 m, the straight segment is the route.
        let north = ConvexPolygon2::rectangle(Vec2::new(6.5, 6.56), Vec2::new(1.0, 2.32), 0.0).unwrap();
        let south = ConvexPolygon2::rectangle(Vec2::new(6.5, 3.44), Vec2::new(1.0, 2.32), 0.0).unwrap();
        let g = Guide::build(&[north, south], 0.3);
        assert_eq!(g.route(Vec2::new(1.0, 5.0), Vec2::new(12.0, 5.0)).map(|p| p.len()), Some(2));
    }

    #[test]
    fn follower_respects_limits_and_progresses() {
        let f = Follower {
            kinematics: Kinematics::Unicycle,
            limits: ControlLimits { min: [0.0, -1.5], max: [1.0, 1.5], rate: [1.0, 3.0] },
            nominal_speed: 0.8,
            dt: 0.2,
        };
        let path = Polyline::new(&[Vec2::new(0.0, 0.0), Vec2::new(3.0, 0.0), Vec2::new(3.0, 3.0)]);
        let u = follow(&f, &path, [0.0, 0.5, 0.0], [0.0, 0.0], 40);
        let mut prev = [0.0, 0.0];
        for c in &u {
            assert!(c[0] >= 0.0 && c[0] <= 1.0 && c[1].abs() <= 1.5);
            assert!((c[0] - prev[0]).abs() <= 0.2 + 1e-12 && (c[1] - prev[1]).abs() <= 0.6 + 1e-12);
            prev = *c;
        }
        let end = f.kinematics.rollout([0.0, 0.5, 0.0], &u, 0.2)[40];
        assert!(end[1] > 1.0, "turned up the second leg: {end:?}");
    }
}
