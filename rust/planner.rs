//! Annealed Stein ICP (AS-ICP): SVGD over grasp poses driven by the ICP matching gradient, with
//! a TCP-to-centroid pull and SDF collision avoidance, over several gripper preshapes.
//!
//! Each preshape gets its own particle group, optimised jointly (the kernel acts within a
//! group). At the end every particle is scored with every preshape: its result is the
//! lowest-error preshape at which it is collision-free (cloud, table, occluded space) and holds
//! at least `min_points_in_grasp` cloud points between the pads; failing that, the lowest-error
//! collision-free one; failing that, the lowest-error one. Particles are ranked by the same three
//! classes, then by matching error. [`SteinIcp::step`] takes an
//! optional extra score per particle so that a learned prior (the hybrid planner) can drive the
//! same particle state between iterations.

use crate::cloud::ObjectCloud;
use crate::collision::{collision_penalty, NearbyPoints};
use crate::error::{CoreError, Result};
use crate::gripper::Gripper;
use crate::icp::{matching_cost, matching_error, MatchParams};
use crate::occlusion::Occlusion;
use crate::pose::{random_quaternion, rotate, state, transform, PoseGradient, State, Vec3};
use crate::svgd::{annealing, apply, direction, median_bandwidth, Adam, Kernel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use std::sync::Arc;

/// Parameters of the Stein ICP planners; `Default` holds the documented defaults.
#[derive(Clone, Debug)]
pub struct PlanParams {
    /// Particles per preshape group.
    pub particles: usize,
    /// SVGD iterations K.
    pub iterations: usize,
    /// Mini-batch of inner-surface points per iteration.
    pub batch: usize,
    /// Mini-batch of object points for the collision penalty per iteration.
    pub collision_batch: usize,
    /// Matching cut-off and length scale.
    pub matching: MatchParams,
    /// Weight of the matching gradient (the paper's normalisation N).
    pub match_weight: f64,
    /// Weight of the TCP-to-centroid pull (per L², as the matching cost). The Python API raises
    /// it when a viewpoint gives a centre estimate behind the visible surface: on a single view
    /// the matching term alone settles the pads on the visible front (a pinch that closes on
    /// air), and the pull keeps the object between the pads.
    pub centroid_weight: f64,
    /// Weight of the collision penalty (per L²).
    pub collision_weight: f64,
    /// Signed distances below this are penalised during optimisation, metres.
    pub collision_margin: f64,
    /// A final grasp must keep at least this distance to every object point, metres.
    pub object_clearance: f64,
    /// A final grasp must keep at least this height above the table, metres.
    pub table_clearance: f64,
    /// Standard deviation of the initial TCP positions around the centroid, metres.
    pub init_spread: f64,
    /// Initial approach directions with a z-component above this are redrawn (no grasps from
    /// under the table).
    pub max_approach_z: f64,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Fixed translation bandwidth σ of the RBF kernel, metres.
    pub bandwidth_t: f64,
    /// Annealing cycles C and power p.
    pub cycles: usize,
    pub power: f64,
    /// A grasp holds something only with at least this many cloud points between its pads;
    /// grasps with fewer rank after those with enough.
    pub min_points_in_grasp: usize,
    /// With a viewpoint, a grasp holds only if its TCP lies at least this far behind the observed
    /// surface (inside the object, not grazing its front), metres.
    pub min_tcp_depth: f64,
    /// Radius of the closing line's neighbourhood, metres (see `min_points_on_line`).
    pub closing_line_radius: f64,
    /// A grasp holds only with at least this many cloud points within `closing_line_radius` of
    /// the closing line between the pads (0, the default, turns the test off).
    pub min_points_on_line: usize,
    /// A pad point this close to the cloud touches it, metres.
    pub contact_distance: f64,
    /// A grasp holds only with this many touching points on each pad (0, the default, turns the
    /// test off: an open preshape holds an object it does not yet touch).
    pub min_pad_contacts: usize,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for PlanParams {
    fn default() -> Self {
        Self {
            particles: 32,
            iterations: 100,
            batch: 100,
            collision_batch: 128,
            matching: MatchParams::default(),
            match_weight: 1.0,
            centroid_weight: 1.0,
            collision_weight: 1.0,
            collision_margin: 0.004,
            object_clearance: 0.001,
            table_clearance: 0.003,
            init_spread: 0.02,
            max_approach_z: 0.2,
            learning_rate: 0.01,
            bandwidth_t: 0.02,
            cycles: 10,
            power: 10.0,
            min_points_in_grasp: 10,
            min_tcp_depth: 0.01,
            closing_line_radius: 0.005,
            min_points_on_line: 0,
            contact_distance: 0.005,
            min_pad_contacts: 0,
            seed: 0,
        }
    }
}

impl PlanParams {
    /// Rejects parameters that cannot work.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("particles", self.particles as f64),
            ("iterations", self.iterations as f64),
            ("batch", self.batch as f64),
            ("learning_rate", self.learning_rate),
            ("bandwidth_t", self.bandwidth_t),
            ("cutoff", self.matching.cutoff),
            ("length_scale", self.matching.length_scale),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(CoreError::invalid(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        if !(self.max_approach_z > -0.9 && self.max_approach_z <= 1.0) {
            // Below −0.9 almost no orientation qualifies and the initial draw would not end.
            return Err(CoreError::invalid(format!(
                "max_approach_z must be in (-0.9, 1], got {}",
                self.max_approach_z
            )));
        }
        if !(self.init_spread.is_finite() && self.init_spread >= 0.0) {
            return Err(CoreError::invalid(format!(
                "init_spread must be a non-negative length, got {}",
                self.init_spread
            )));
        }
        for (name, v) in [
            ("match_weight", self.match_weight),
            ("centroid_weight", self.centroid_weight),
            ("collision_weight", self.collision_weight),
            ("collision_margin", self.collision_margin),
            ("object_clearance", self.object_clearance),
            ("table_clearance", self.table_clearance),
            ("power", self.power),
            ("contact_distance", self.contact_distance),
            ("min_tcp_depth", self.min_tcp_depth),
            ("closing_line_radius", self.closing_line_radius),
        ] {
            if !v.is_finite() {
                return Err(CoreError::invalid(format!(
                    "{name} must be finite, got {v}"
                )));
            }
        }
        if !(self.matching.length_scale >= 1e-6 && self.matching.cutoff <= 0.1) {
            // Smaller scales overflow 1/L²; larger cut-offs make the band grid huge.
            return Err(CoreError::invalid(
                "length_scale must be at least 1e-6 m and cutoff at most 0.1 m",
            ));
        }
        if self.particles > 100_000 || self.iterations > 100_000 {
            return Err(CoreError::invalid(
                "particles and iterations must each be at most 100000",
            ));
        }
        Ok(())
    }
}

/// One final grasp of a plan.
#[derive(Clone, Debug)]
pub struct Grasp {
    /// Hand pose θ = (t, q) in the world.
    pub pose: State,
    /// Index of the chosen preshape and its opening, metres.
    pub preshape: usize,
    pub width: f64,
    /// Matching error at the chosen preshape (dimensionless, as the cost).
    pub matching_error: f64,
    /// Smallest signed distance of a cloud point, and height above the table, metres.
    pub object_clearance: f64,
    pub table_clearance: f64,
    /// Whether the grasp is free at its preshape.
    pub collision_free: bool,
    /// Cloud points inside the closing region between the pads.
    pub points_in_grasp: usize,
    /// Cloud points within `closing_line_radius` of the closing line between the pads.
    pub points_on_line: usize,
    /// How far the TCP lies behind the observed surface seen from the viewpoint, metres
    /// (negative: in front of it; NaN without a viewpoint or where the view saw nothing).
    pub tcp_depth: f64,
    /// Inner-surface points of the +y and −y pad within `contact_distance` of the cloud.
    pub pad_contacts: (usize, usize),
    /// Collision-free, at least `min_points_in_grasp` points between the pads and at least
    /// `min_pad_contacts` on each pad: the grasps that rank first.
    pub holds: bool,
    /// The preshape group the particle was optimised in.
    pub group: usize,
    /// How deep the gripper reaches into the occluded space behind the observed surface
    /// (beyond the tolerance), metres; ≤ 0 when it stays in seen space, −∞ without a viewpoint.
    pub occluded_depth: f64,
}

/// The particle state of a Stein ICP run; it persists between iterations.
pub struct SteinIcp {
    cloud: Arc<ObjectCloud>,
    gripper: Arc<Gripper>,
    params: PlanParams,
    table_z: Option<f64>,
    centroid: Vec3,
    states: Vec<State>,
    groups: Vec<usize>,
    group_preshape: Vec<usize>,
    adams: Vec<Adam>,
    rngs: Vec<ChaCha8Rng>,
    iteration: usize,
    occlusion: Option<Occlusion>,
}

/// A 64-bit mix (SplitMix64) to derive independent per-particle seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    z ^ (z >> 31)
}

impl SteinIcp {
    /// Draws the initial particles: uniform orientations (no approach from below), TCPs around
    /// the centroid.
    ///
    /// # Arguments
    /// * `preshapes` - the preshape of each group (AS-ICP: all of them; hybrid: one).
    /// * `table_z` - the table height, `None` for no table.
    /// * `centroid` - the object's centre; the cloud's centroid when `None`.
    pub fn new(
        cloud: Arc<ObjectCloud>,
        gripper: Arc<Gripper>,
        preshapes: Vec<usize>,
        table_z: Option<f64>,
        centroid: Option<Vec3>,
        params: PlanParams,
    ) -> Result<Self> {
        params.validate()?;
        if preshapes.is_empty() {
            return Err(CoreError::invalid("at least one preshape is needed"));
        }
        for &p in &preshapes {
            gripper.preshape(p)?;
        }
        if let Some(z) = table_z {
            if !z.is_finite() {
                return Err(CoreError::invalid(format!(
                    "table_z must be finite, got {z}"
                )));
            }
        }
        let centroid = centroid.unwrap_or_else(|| cloud.centroid());
        if !centroid.iter().all(|c| c.is_finite()) {
            return Err(CoreError::invalid("centroid must be finite"));
        }
        let n = params.particles * preshapes.len();
        let mut states = Vec::with_capacity(n);
        let mut groups = Vec::with_capacity(n);
        let mut rngs = Vec::with_capacity(n);
        let spread = Normal::new(0.0, params.init_spread.max(0.0))
            .map_err(|e| CoreError::invalid(format!("init_spread: {e}")))?;
        for (g, _) in preshapes.iter().enumerate() {
            for j in 0..params.particles {
                let mut rng = ChaCha8Rng::seed_from_u64(mix(
                    params.seed ^ mix(((g as u64) << 32) | j as u64)
                ));
                let q = loop {
                    let q = random_quaternion(&mut rng);
                    if rotate(&q, &Vec3::z()).z <= params.max_approach_z {
                        break q;
                    }
                };
                let tcp = centroid
                    + Vec3::new(
                        spread.sample(&mut rng),
                        spread.sample(&mut rng),
                        spread.sample(&mut rng),
                    );
                let t = tcp - rotate(&q, &gripper.tcp);
                states.push(state(&t, &q));
                groups.push(g);
                rngs.push(rng);
            }
        }
        Ok(Self {
            cloud,
            gripper,
            params,
            table_z,
            centroid,
            states,
            groups,
            group_preshape: preshapes,
            adams: vec![Adam::default(); n],
            rngs,
            iteration: 0,
            occlusion: None,
        })
    }

    /// Treats the space behind the observed surface, seen from `viewpoint` (the camera position
    /// in the cloud's frame), as an obstacle; `tolerance` metres of depth are allowed.
    pub fn with_viewpoint(mut self, viewpoint: Vec3, tolerance: f64) -> Result<Self> {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(CoreError::invalid(format!(
                "occlusion tolerance must be a non-negative length, got {tolerance}"
            )));
        }
        self.occlusion = Some(Occlusion::new(self.cloud.points(), viewpoint, tolerance)?);
        Ok(self)
    }

    /// The particle states `(J_total, 7)`.
    pub fn states(&self) -> &[State] {
        &self.states
    }

    /// The preshape index of each particle's group.
    pub fn particle_preshapes(&self) -> Vec<usize> {
        self.groups
            .iter()
            .map(|&g| self.group_preshape[g])
            .collect()
    }

    /// Iterations done so far.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// Iterations planned in all (`PlanParams::iterations`).
    pub fn planned_iterations(&self) -> usize {
        self.params.iterations
    }

    /// The gradient of the potential U of every particle on fresh mini-batches, split into the
    /// weighted matching term `N ḡ` and the rest (centroid pull, collision, occlusion);
    /// `∇log p = −(N ḡ + rest)`.
    fn potential_gradients(&mut self) -> Vec<(State, State)> {
        let p = &self.params;
        let cloud = &*self.cloud;
        let gripper = &*self.gripper;
        let (groups, group_preshape, table_z, centroid) = (
            &self.groups,
            &self.group_preshape,
            self.table_z,
            self.centroid,
        );
        let inv_l2 = 1.0 / (p.matching.length_scale * p.matching.length_scale);
        let occlusion = self.occlusion.as_ref();
        self.rngs
            .par_iter_mut()
            .zip(self.states.par_iter())
            .enumerate()
            .map(|(i, (rng, theta))| {
                let pre = &gripper.preshapes[group_preshape[groups[i]]];
                let s = &pre.inner_surface;
                let batch: Vec<usize> = (0..p.batch.min(s.len()))
                    .map(|_| rng.random_range(0..s.len()))
                    .collect();
                let m = matching_cost(cloud, s, batch.iter().copied(), theta, &p.matching);
                // The occluded space is probed with the same pad points and the hull corners.
                let occ = occlusion.map(|o| {
                    let probes = batch.iter().map(|&k| &s[k]).chain(&pre.hull_vertices);
                    occlusion_penalty(o, probes, theta, p.collision_margin)
                });
                let pts = cloud.points();
                let sample: Vec<&Vec3> = (0..p.collision_batch.min(pts.len()))
                    .map(|_| &pts[rng.random_range(0..pts.len())])
                    .collect();
                let c =
                    collision_penalty(sample.into_iter(), pre, table_z, theta, p.collision_margin);
                // Pull of the TCP towards the centroid: U_c = w ‖R tcp + t − c‖² / L².
                let mut pull = PoseGradient::new(theta);
                let r = (transform(theta, &gripper.tcp) - centroid) * (2.0 * inv_l2);
                pull.add_point(&r, &gripper.tcp);
                let gc = pull.state();
                let (mut matching, mut rest) = ([0.0; 7], [0.0; 7]);
                for a in 0..7 {
                    let go = occ.map_or(0.0, |o| o[a]);
                    matching[a] = p.match_weight * m.grad[a];
                    rest[a] =
                        p.centroid_weight * gc[a] + p.collision_weight * inv_l2 * (c.grad[a] + go);
                }
                (matching, rest)
            })
            .collect()
    }

    /// The kernels of the groups (per-group median bandwidth of the quaternions).
    fn group_kernels(&self) -> Vec<Kernel> {
        (0..self.group_preshape.len())
            .map(|g| {
                let members: Vec<State> = self
                    .states
                    .iter()
                    .zip(&self.groups)
                    .filter(|(_, &gg)| gg == g)
                    .map(|(s, _)| *s)
                    .collect();
                Kernel {
                    sigma_t: self.params.bandwidth_t,
                    h_q: median_bandwidth(&members),
                }
            })
            .collect()
    }

    fn check_rows(&self, rows: &[State], name: &str) -> Result<()> {
        if rows.len() != self.states.len() {
            return Err(CoreError::invalid(format!(
                "{name} has {} rows, expected {}",
                rows.len(),
                self.states.len()
            )));
        }
        if rows.iter().any(|r| !r.iter().all(|v| v.is_finite())) {
            return Err(CoreError::invalid(format!("{name} must be finite")));
        }
        Ok(())
    }

    /// One iteration of the hybrid Stein update (the paper's method): with the energy gradient
    /// `∇E` of each particle (from the EBM),
    /// `∇log p ≈ −(w N ḡ + ∇E + rest)` with the dynamic weight `w = ‖∇E‖ / ‖N ḡ‖` (0 when
    /// `N ḡ` vanishes), annealed by γ(t) inside the SVGD direction φ; the particle then moves
    /// by Adam(φ) plus a decaying matching step `(1 − k/K)·lr·(−N ḡ/‖N ḡ‖)`.
    pub fn step_hybrid(&mut self, energy_grad: &[State]) -> Result<()> {
        self.check_rows(energy_grad, "energy_grad")?;
        let parts = self.potential_gradients();
        let mut descent = Vec::with_capacity(parts.len());
        let scores: Vec<State> = parts
            .iter()
            .zip(energy_grad)
            .map(|((matching, rest), ge)| {
                let (w, unit) = hybrid_weight(matching, ge);
                descent.push(unit);
                let mut s = [0.0; 7];
                for a in 0..7 {
                    s[a] = -(w * matching[a] + ge[a] + rest[a]);
                }
                s
            })
            .collect();
        let decay = 1.0 - self.iteration as f64 / self.params.iterations.max(1) as f64;
        self.advance(&scores, Some((&descent, decay.max(0.0))));
        Ok(())
    }

    /// Moves every particle by Adam on its SVGD direction φ (from `scores` = ∇log p), plus
    /// `−factor·lr·unit` when `extra` = `(unit directions, factor)` is given; next iteration.
    fn advance(&mut self, scores: &[State], extra: Option<(&[State], f64)>) {
        let kernels = self.group_kernels();
        let gamma = annealing(
            self.iteration,
            self.params.iterations,
            self.params.cycles,
            self.params.power,
        );
        let phi = direction(&self.states, scores, &self.groups, &kernels, gamma);
        let lr = self.params.learning_rate;
        self.states
            .par_iter_mut()
            .zip(self.adams.par_iter_mut())
            .zip(phi.par_iter())
            .enumerate()
            .for_each(|(i, ((theta, adam), f))| {
                let mut d = adam.step(f, lr);
                if let Some((units, factor)) = extra {
                    for a in 0..7 {
                        d[a] -= factor * lr * units[i][a];
                    }
                }
                apply(theta, &d);
            });
        self.iteration += 1;
    }

    /// One SVGD iteration; `extra_score` (one per particle) is added to `∇log p`.
    pub fn step(&mut self, extra_score: Option<&[State]>) -> Result<()> {
        if let Some(e) = extra_score {
            self.check_rows(e, "extra_score")?;
        }
        let parts = self.potential_gradients();
        let scores: Vec<State> = parts
            .iter()
            .enumerate()
            .map(|(i, (matching, rest))| {
                let mut s = [0.0; 7];
                for a in 0..7 {
                    s[a] = -(matching[a] + rest[a]) + extra_score.map_or(0.0, |e| e[i][a]);
                }
                s
            })
            .collect();
        self.advance(&scores, None);
        Ok(())
    }

    /// Runs the remaining iterations.
    pub fn run(&mut self) -> Result<()> {
        while self.iteration < self.params.iterations {
            self.step(None)?;
        }
        Ok(())
    }

    /// Scores every particle at every preshape and ranks them: collision-free and holding
    /// points first, then collision-free, then the rest; within a class by matching error, then
    /// by particle index.
    pub fn finish(&self, preshapes: Option<&[usize]>) -> Result<Vec<Grasp>> {
        self.rank(&self.states, Some(&self.groups), preshapes)
    }

    /// Scores and ranks arbitrary hand poses on this run's cloud, table and viewpoint, exactly as
    /// [`Self::finish`] ranks the particles (for baselines and re-ranking).
    pub fn rank(
        &self,
        states: &[State],
        groups: Option<&[usize]>,
        preshapes: Option<&[usize]>,
    ) -> Result<Vec<Grasp>> {
        if states.iter().any(|s| !s.iter().all(|v| v.is_finite())) {
            return Err(CoreError::invalid("poses must be finite"));
        }
        let all: Vec<usize> = (0..self.gripper.preshapes.len()).collect();
        let candidates = preshapes.unwrap_or(&all);
        if candidates.is_empty() {
            return Err(CoreError::invalid("preshapes must not be empty"));
        }
        for &k in candidates {
            self.gripper.preshape(k)?;
        }
        let p = &self.params;
        let mut grasps: Vec<Grasp> = states
            .par_iter()
            .enumerate()
            .map(|(i, theta)| {
                let finite = theta.iter().all(|v| v.is_finite());
                // Errors first; then clearances in ascending order of error, stopping at the
                // first free preshape (it is the best), which usually needs one or two checks.
                let mut scored: Vec<(usize, f64)> = candidates
                    .iter()
                    .map(|&k| {
                        (
                            k,
                            matching_error(
                                &self.cloud,
                                &self.gripper.preshapes[k].inner_surface,
                                theta,
                                &p.matching,
                            )
                            .cost,
                        )
                    })
                    .collect();
                scored.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                let pres: Vec<&crate::gripper::Preshape> = candidates
                    .iter()
                    .map(|&k| &self.gripper.preshapes[k])
                    .collect();
                let near = NearbyPoints::new(&self.cloud, &pres, theta);
                let mut best: Option<Grasp> = None;
                for &(k, err) in &scored {
                    let pre = &self.gripper.preshapes[k];
                    let (obj, table) = near.clearances(pre, self.table_z, theta);
                    let occluded = self.occlusion.as_ref().map_or(f64::NEG_INFINITY, |o| {
                        pre.inner_surface
                            .iter()
                            .chain(&pre.hull_vertices)
                            .map(|s| o.behind(&transform(theta, s)).0)
                            .fold(f64::NEG_INFINITY, f64::max)
                    });
                    // A diverged (non-finite) state is never reported free.
                    let free = finite
                        && obj > p.object_clearance
                        && table > p.table_clearance
                        && occluded <= 0.0;
                    let g = Grasp {
                        pose: *theta,
                        preshape: k,
                        width: pre.width,
                        matching_error: err,
                        object_clearance: obj,
                        table_clearance: table,
                        collision_free: free,
                        points_in_grasp: near.count_in_closing_box(pre),
                        points_on_line: near.count_near_closing_line(
                            pre,
                            &self.gripper.tcp,
                            &self.gripper.closing_axis,
                            p.closing_line_radius,
                        ),
                        tcp_depth: self
                            .occlusion
                            .as_ref()
                            .and_then(|o| {
                                o.depth_behind_surface(&transform(theta, &self.gripper.tcp))
                            })
                            .unwrap_or(f64::NAN),
                        pad_contacts: if free {
                            pad_contacts(&self.cloud, pre, theta, p.contact_distance)
                        } else {
                            (0, 0)
                        },
                        holds: false,
                        group: groups.map_or(0, |g| g[i]),
                        occluded_depth: occluded,
                    };
                    // Preference: free and holding something, then free, then the rest; within
                    // a class the lowest error (the scan goes by ascending error).
                    let class = |g: &Grasp| g.collision_free as u8 + holds(g, p) as u8;
                    let done = class(&g) == 2;
                    if best.as_ref().is_none_or(|b| class(&g) > class(b)) {
                        best = Some(g);
                    }
                    if done {
                        break;
                    }
                }
                best.expect("at least one preshape")
            })
            .collect();
        for g in grasps.iter_mut() {
            g.holds = holds(g, p);
        }
        let order = |g: &Grasp| (!g.holds, !g.collision_free, g.matching_error);
        grasps.sort_by(|a, b| {
            order(a)
                .partial_cmp(&order(b))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        Ok(grasps)
    }
}

/// Whether a grasp is collision-free with the object seen between and on both of its pads.
fn holds(g: &Grasp, p: &PlanParams) -> bool {
    g.collision_free
        && g.points_in_grasp >= p.min_points_in_grasp
        && g.points_on_line >= p.min_points_on_line
        && g.pad_contacts.0.min(g.pad_contacts.1) >= p.min_pad_contacts
        // NaN (no viewpoint, or nothing seen along the TCP's ray) passes.
        && !(g.tcp_depth < p.min_tcp_depth)
}

/// The hybrid update's dynamic weight `w = ‖∇E‖ / ‖N ḡ‖` and the unit matching direction
/// `N ḡ / ‖N ḡ‖`; both 0 when the matching gradient vanishes, so `w` is always finite.
fn hybrid_weight(matching: &State, energy_grad: &State) -> (f64, State) {
    let norm = |v: &State| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (nm, ne) = (norm(matching), norm(energy_grad));
    if nm < 1e-12 {
        return (0.0, [0.0; 7]);
    }
    let mut unit = *matching;
    unit.iter_mut().for_each(|x| *x /= nm);
    (ne / nm, unit)
}

/// Touching inner-surface points of the +y and −y pads (exact kd-tree distances).
fn pad_contacts(
    cloud: &ObjectCloud,
    pre: &crate::gripper::Preshape,
    theta: &State,
    dist: f64,
) -> (usize, usize) {
    let mut n = (0, 0);
    for (s, sign) in pre.inner_surface.iter().zip(&pre.inner_sign) {
        if *sign != 0 && cloud.nearest(&transform(theta, s)).1 < dist * dist {
            if *sign > 0 {
                n.0 += 1;
            } else {
                n.1 += 1;
            }
        }
    }
    n
}

/// Penalty gradient `∂/∂θ Σ max(0, b + margin)²` of gripper points `s` (hand frame) whose depth
/// behind the observed surface `b` comes within `margin` of the tolerance.
fn occlusion_penalty<'a>(
    occlusion: &Occlusion,
    points_local: impl Iterator<Item = &'a Vec3>,
    theta: &State,
    margin: f64,
) -> State {
    let mut g = PoseGradient::new(theta);
    for s in points_local {
        let (b, dir) = occlusion.behind(&transform(theta, s));
        let v = b + margin;
        if v > 0.0 {
            g.add_point(&(dir * (2.0 * v)), s);
        }
    }
    g.state()
}

/// Plans with AS-ICP over all preshapes of the gripper and returns the ranked grasps.
pub fn plan_as_icp(
    cloud: Arc<ObjectCloud>,
    gripper: Arc<Gripper>,
    table_z: Option<f64>,
    centroid: Option<Vec3>,
    params: PlanParams,
) -> Result<Vec<Grasp>> {
    let preshapes: Vec<usize> = (0..gripper.preshapes.len()).collect();
    let mut run = SteinIcp::new(cloud, gripper, preshapes, table_z, centroid, params)?;
    run.run()?;
    run.finish(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hybrid_weight_balances_the_gradients_and_stays_finite() {
        let m = [3.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0];
        let e = [0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (w, unit) = hybrid_weight(&m, &e);
        assert!((w - 2.0).abs() < 1e-12);
        assert!((unit[0] - 0.6).abs() < 1e-12 && (unit[2] - 0.8).abs() < 1e-12);
        // A vanishing energy gradient: no matching weight either, but finite.
        let (w, _) = hybrid_weight(&m, &[0.0; 7]);
        assert_eq!(w, 0.0);
        // A vanishing matching gradient: w = 0 rather than infinite.
        let (w, unit) = hybrid_weight(&[0.0; 7], &e);
        assert_eq!(w, 0.0);
        assert!(unit.iter().all(|x| *x == 0.0));
    }
}
