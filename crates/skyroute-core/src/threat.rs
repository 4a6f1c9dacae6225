//! Soft threats (mission.md, "Threats and obstacles"): radar and SAM / ground fire.
//! Entering one costs; overlapping threats add.
//!
//! ```
//! use skyroute_core::threat::{Threat, ThreatKind};
//! let t = Threat::new(ThreatKind::Radar, [0.0, 0.0, 0.0], 10.0, 2.0);
//! assert_eq!(t.density([0.0, 0.0, 0.0], 3), 2.0);          // full intensity at the centre
//! assert_eq!(t.density([5.0, 0.0, 0.0], 3), 1.0);          // half at R50 = R/2
//! assert_eq!(t.density([10.5, 0.0, 0.0], 3), 0.0);         // nothing beyond R
//! ```

use crate::geom::P3;
use serde::Serialize;

/// What kind of threat a zone is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ThreatKind {
    /// A radar: intensity halves at `r50`.
    Radar,
    /// A surface-to-air site: full intensity within `R - band`.
    Sam,
}

/// A threat zone: centre, radius `R`, intensity, and its fall-off parameter
/// (`r50` for radar, `band` for sam).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Threat {
    /// Radar or sam.
    pub kind: ThreatKind,
    /// Centre of the zone.
    pub center: P3,
    /// Radius `R`, metres.
    pub radius: f64,
    /// Peak intensity.
    pub intensity: f64,
    /// Radar: distance of half intensity (default `R/2`).
    pub r50: f64,
    /// SAM: width of the ramp inside the rim (default `R/4`).
    pub band: f64,
    /// Masking by the terrain (`masking = true`): the threat counts only where its
    /// antenna sees the point ([`crate::line_of_sight`]); `None`: everywhere in range.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Mask>,
}

/// A masked threat's antenna: `mast_height` metres above the ground under its centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mask {
    /// Always `true` (the scenario-file key this is written back as).
    pub masking: bool,
    /// Height of the antenna above the ground (default 10 m).
    pub mast_height: f64,
}

impl Threat {
    /// A threat with the default fall-off (`r50 = R/2`, `band = R/4`).
    pub fn new(kind: ThreatKind, center: P3, radius: f64, intensity: f64) -> Self {
        Threat { kind, center, radius, intensity, r50: radius / 2.0, band: radius / 4.0, mask: None }
    }

    /// Distance from the centre, over the world's dimensions.
    #[inline]
    fn distance(&self, p: P3, dim: usize) -> f64 {
        p.iter().zip(&self.center).take(dim).map(|(a, c)| (a - c).powi(2)).sum::<f64>().sqrt()
    }

    /// Cost density at `p`.
    #[inline]
    pub fn density(&self, p: P3, dim: usize) -> f64 {
        let d = self.distance(p, dim);
        if d > self.radius {
            return 0.0;
        }
        match self.kind {
            ThreatKind::Radar => self.intensity / (1.0 + (d / self.r50).powi(4)),
            ThreatKind::Sam => self.intensity * ((self.radius - d) / self.band).clamp(0.0, 1.0),
        }
    }
}

/// Sum of the densities of all threats at `p` (overlapping threats add), masking
/// ignored (a world's [`crate::world::World::threat_density`] applies it).
#[inline]
pub fn total_density(threats: &[Threat], p: P3, dim: usize) -> f64 {
    threats.iter().map(|t| t.density(p, dim)).sum()
}
