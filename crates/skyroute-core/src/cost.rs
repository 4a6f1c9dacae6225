//! Route cost of a path (mission.md, "Route cost and objective"):
//! threat exposure `C_t` (a line integral of the threat densities, sampled at no more
//! than half the grid resolution), fuel `C_o` (with climb and descent terms), `C` and `F`.

use crate::geom::{dist, P3};
use crate::world::World;
use serde::Serialize;

/// Route cost (mission.md): threat exposure, fuel, `C = w_t C_t + w_o C_o (+ w_h C_h)`,
/// `F = V / C`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Cost {
    /// Threat exposure `C_t`.
    pub threat: f64,
    /// Fuel `C_o`.
    pub fuel: f64,
    /// `C_h`, the altitude cost (`prefer_low`; 0 when not asked for).
    pub altitude: f64,
    /// `C = w_t C_t + w_o C_o (+ w_h C_h)`.
    pub total: f64,
    /// `F = V / C`.
    pub objective: f64,
}

/// Cost weights and fuel model of a scenario's `[cost]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CostModel {
    /// Weight of threat exposure, `w_t`.
    pub w_threat: f64,
    /// Weight of fuel, `w_o`; `w_threat + w_fuel = 1`.
    pub w_fuel: f64,
    /// Fuel per metre flown (default 1).
    pub fuel_per_m: f64,
    /// Extra fuel per metre climbed (default 1).
    pub fuel_per_m_climb: f64,
    /// Extra fuel per metre descended (default 0).
    pub fuel_per_m_descent: f64,
    /// The mission's value `V` in `F = V / C` (default 1).
    pub value: f64,
    /// Weight `w_h` of the altitude cost `C_h = integral of (z - terrain) ds` (3D), the
    /// concealment preference of `constraints.prefer_low`: 0 unless `prefer_low = true`,
    /// then `cost.w_altitude` (default 0.05: flying 20 m higher costs as much as one extra
    /// metre of route at `w_fuel = 1`).
    pub w_altitude: f64,
}

impl Default for CostModel {
    fn default() -> Self {
        CostModel {
            w_threat: 0.5,
            w_fuel: 0.5,
            fuel_per_m: 1.0,
            fuel_per_m_climb: 1.0,
            fuel_per_m_descent: 0.0,
            value: 1.0,
            w_altitude: 0.0,
        }
    }
}

impl CostModel {
    /// Fuel of one straight segment.
    #[inline]
    pub fn segment_fuel(&self, a: P3, b: P3) -> f64 {
        // One of the two vertical terms is zero, so this sums exactly as
        // `per_m * length + climb term + descent term` from left to right.
        self.fuel_per_m * dist(a, b) + self.vertical_fuel(b[2] - a[2])
    }

    /// The fuel of a height change `dz` (climb when positive, descent when negative),
    /// without the length term: also a lower bound of any path's for that net change.
    #[inline]
    pub fn vertical_fuel(&self, dz: f64) -> f64 {
        self.fuel_per_m_climb * dz.max(0.0) + self.fuel_per_m_descent * (-dz).max(0.0)
    }

    /// The cost of the straight link `a -> b` that the any-angle searches minimise:
    /// `w_fuel` fuel, plus the altitude and the threat terms when their weights are set
    /// (exposure sampled at most `max_ds` apart).
    ///
    /// ```
    /// use skyroute_core::cost::CostModel;
    /// use skyroute_core::scenario::Scenario;
    /// let scn = Scenario::from_toml_str("[world]\nbounds = [[0, 10], [0, 10]]\n[mission]\nstart = [1, 1]\ngoal = [9, 9]", None).unwrap();
    /// let m = CostModel::default();
    /// let (a, b) = ([0.0, 0.0, 0.0], [3.0, 4.0, 0.0]);
    /// assert_eq!(m.link_cost(&scn.world, a, b, 0.5), m.w_fuel * m.segment_fuel(a, b));
    /// ```
    #[inline]
    pub fn link_cost(&self, world: &World, a: P3, b: P3, max_ds: f64) -> f64 {
        let mut c = self.w_fuel * self.segment_fuel(a, b);
        if self.w_altitude > 0.0 {
            c += self.w_altitude * CostModel::segment_altitude(world, a, b);
        }
        if self.w_threat > 0.0 && !world.threats.is_empty() {
            c += self.w_threat * CostModel::segment_exposure(world, a, b, max_ds);
        }
        c
    }

    /// The plain cost `w_fuel * segment_fuel(a, b)` of the straight link `a -> b` (no
    /// altitude or threat term) when it is below `limit`, else `None`. The squared length
    /// is compared first, so a link that cannot improve costs no square root; a link that
    /// bound cannot settle (a little slack) is priced exactly, so the answer is always
    /// that of the exact price. The any-angle searches' link pricing (dense and sparse).
    ///
    /// ```
    /// use skyroute_core::cost::CostModel;
    /// let m = CostModel::default();
    /// let (a, b) = ([0.0, 0.0, 0.0], [3.0, 4.0, 0.0]);
    /// let exact = m.w_fuel * m.segment_fuel(a, b);
    /// assert_eq!(m.plain_link_below(a, b, exact * 1.01), Some(exact));
    /// assert_eq!(m.plain_link_below(a, b, exact * 0.99), None);
    /// ```
    #[inline]
    pub fn plain_link_below(&self, a: P3, b: P3, limit: f64) -> Option<f64> {
        let dz = b[2] - a[2];
        let fixed = self.w_fuel * self.vertical_fuel(dz);
        let room = limit - fixed;
        let k = self.w_fuel * self.fuel_per_m;
        let d2 = (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + dz * dz;
        if room <= 0.0 || k * k * d2 > room * room * (1.0 + 1e-9) {
            return None;
        }
        let c = self.w_fuel * self.segment_fuel(a, b);
        (c < limit).then_some(c)
    }

    /// Threat exposure of one straight segment: the line integral of the summed threat
    /// densities, by the trapezoid rule on samples no more than `max_ds` apart.
    pub fn segment_exposure(world: &World, a: P3, b: P3, max_ds: f64) -> f64 {
        if world.threats.is_empty() {
            return 0.0;
        }
        let len = dist(a, b);
        if len == 0.0 {
            return 0.0;
        }
        let n = ((len / max_ds).ceil() as usize).max(1);
        let mut sum = 0.0;
        let mut prev = world.threat_density(a);
        for i in 1..=n {
            let t = i as f64 / n as f64;
            let p = crate::geom::lerp(a, b, t);
            let cur = world.threat_density(p);
            sum += 0.5 * (prev + cur);
            prev = cur;
        }
        sum * len / n as f64
    }

    /// The altitude cost of one straight segment: its length times the mean height above
    /// the ground of its ends (exact for flat ground, the trapezoid rule over terrain).
    #[inline]
    pub fn segment_altitude(world: &World, a: P3, b: P3) -> f64 {
        if world.dim != 3 {
            return 0.0;
        }
        let ground = |p: P3| world.terrain.as_ref().map_or(0.0, |t| t.height(p[0], p[1]));
        let ha = (a[2] - ground(a)).max(0.0);
        let hb = (b[2] - ground(b)).max(0.0);
        dist(a, b) * 0.5 * (ha + hb)
    }

    /// The full cost of a path.
    pub fn path_cost(&self, world: &World, path: &[P3]) -> Cost {
        let max_ds = 0.5 * world.resolution;
        let mut threat = 0.0;
        let mut fuel = 0.0;
        let mut altitude = 0.0;
        for w in path.windows(2) {
            threat += Self::segment_exposure(world, w[0], w[1], max_ds);
            fuel += self.segment_fuel(w[0], w[1]);
            if self.w_altitude > 0.0 {
                altitude += Self::segment_altitude(world, w[0], w[1]);
            }
        }
        let total = self.w_threat * threat + self.w_fuel * fuel + self.w_altitude * altitude;
        let objective = if total > 0.0 { self.value / total } else { 0.0 };
        Cost { threat, fuel, altitude, total, objective }
    }
}
