//! Analytic obstacle shapes with closed-form signed distance and outward normal.
//!
//! `signed_distance` returns `(d, n)`: `d` the signed distance from `p` to the surface
//! (negative inside) and `n` the outward unit normal, the gradient of `d`. In a 2D world
//! (`dim == 2`) every shape is its footprint in the x-y plane: a sphere or hemisphere is
//! its equator circle, a cylinder its base circle, a box its rectangle.
//!
//! ```
//! use skyroute_core::shapes::Shape;
//! let s = Shape::Sphere { center: [0.0, 0.0, 0.0], radius: 2.0 };
//! let (d, n) = s.signed_distance([3.0, 0.0, 0.0], 3);
//! assert!((d - 1.0).abs() < 1e-12 && (n[0] - 1.0).abs() < 1e-12);
//! ```

use crate::geom::{norm, sub, P3};
use serde::Serialize;

/// One hard obstacle. Coordinates in metres in the local frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Shape {
    /// A disc in 2D; an infinitely tall vertical cylinder in 3D.
    Circle {
        /// The centre (`z` unused).
        center: P3,
        /// The radius, metres.
        radius: f64,
    },
    /// A ball.
    Sphere {
        /// The centre.
        center: P3,
        /// The radius, metres.
        radius: f64,
    },
    /// A half ball standing on the plane `z = center.z` (the ground).
    Hemisphere {
        /// The centre of the base disc.
        center: P3,
        /// The radius, metres.
        radius: f64,
    },
    /// A vertical cylinder from `center.z` up to `center.z + height`.
    Cylinder {
        /// The centre of the base disc.
        center: P3,
        /// The radius, metres.
        radius: f64,
        /// The height above the base, metres.
        height: f64,
    },
    /// An axis-aligned box.
    Box {
        /// The lowest corner.
        min: P3,
        /// The highest corner (`max > min` on every axis of the world).
        max: P3,
    },
    /// A polygon (a no-fly zone) extruded from the ground up to `height`
    /// (`None`: the whole altitude range).
    Polygon {
        /// The footprint's vertices in order (a simple polygon, either orientation).
        vertices: Vec<[f64; 2]>,
        /// The top, metres (`None`: the whole altitude range).
        height: Option<f64>,
    },
    /// A polygon slab (an airspace volume): the polygon `vertices` (concave or not) less
    /// its `holes`, between the altitudes `floor` and `ceiling` (local z, metres). In a 2D
    /// world, its footprint. Geometry in [`crate::slab`].
    Slab {
        /// The outline, `[x, y]` metres, not closed by repeating its first vertex.
        vertices: Vec<[f64; 2]>,
        /// Rings cut out of the outline (inside it, apart from each other).
        #[serde(skip_serializing_if = "Vec::is_empty")]
        holes: Vec<Vec<[f64; 2]>>,
        /// The lowest altitude (local z) of the slab.
        floor: f64,
        /// The highest altitude (local z) of the slab, above `floor`.
        ceiling: f64,
    },
}

/// Combines the distances of two orthogonal half-problems (x-y footprint and z slab)
/// into the exact distance of their intersection, with its gradient.
#[inline]
fn intersect_orthogonal(da: f64, na: P3, db: f64, nb: P3) -> (f64, P3) {
    if da > 0.0 && db > 0.0 {
        let d = (da * da + db * db).sqrt();
        let n = [(da * na[0] + db * nb[0]) / d, (da * na[1] + db * nb[1]) / d, (da * na[2] + db * nb[2]) / d];
        (d, n)
    } else if da >= db {
        (da, na)
    } else {
        (db, nb)
    }
}

/// Signed distance and normal of a disc in the x-y plane.
#[inline]
fn disc(p: P3, c: P3, r: f64) -> (f64, P3) {
    let dx = p[0] - c[0];
    let dy = p[1] - c[1];
    let rh = (dx * dx + dy * dy).sqrt();
    let n = if rh > 1e-12 { [dx / rh, dy / rh, 0.0] } else { [1.0, 0.0, 0.0] };
    (rh - r, n)
}

/// Signed distance and normal of a polygon footprint (even-odd rule for inside): the
/// slab's ring distance with no holes.
fn polygon2d(p: P3, v: &[[f64; 2]]) -> (f64, P3) {
    crate::slab::rings_distance(p, v, &[])
}

/// Signed distance and normal of an axis-aligned box over the first `dim` axes.
fn aabox(p: P3, min: P3, max: P3, dim: usize) -> (f64, P3) {
    let mut q = [0.0; 3];
    let mut s = [0.0; 3];
    for k in 0..dim {
        let c = 0.5 * (min[k] + max[k]);
        let h = 0.5 * (max[k] - min[k]);
        let off = p[k] - c;
        s[k] = if off >= 0.0 { 1.0 } else { -1.0 };
        q[k] = off.abs() - h;
    }
    let outside = [q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)];
    let od = norm(outside);
    if od > 0.0 {
        (od, [s[0] * outside[0] / od, s[1] * outside[1] / od, s[2] * outside[2] / od])
    } else {
        let mut k = 0;
        for j in 1..dim {
            if q[j] > q[k] {
                k = j;
            }
        }
        let mut n = [0.0; 3];
        n[k] = s[k];
        (q[k], n)
    }
}

impl Shape {
    /// Signed distance from `p` to the surface (negative inside) and the outward normal.
    pub fn signed_distance(&self, p: P3, dim: usize) -> (f64, P3) {
        let up = [0.0, 0.0, 1.0];
        let down = [0.0, 0.0, -1.0];
        match self {
            Shape::Circle { center, radius } => disc(p, *center, *radius),
            Shape::Sphere { center, radius } => {
                if dim == 2 {
                    return disc(p, *center, *radius);
                }
                let v = sub(p, *center);
                let r = norm(v);
                let n = if r > 1e-12 { [v[0] / r, v[1] / r, v[2] / r] } else { up };
                (r - radius, n)
            }
            Shape::Hemisphere { center, radius } => {
                if dim == 2 {
                    return disc(p, *center, *radius);
                }
                let v = sub(p, *center);
                if v[2] >= 0.0 {
                    let r = norm(v);
                    let n = if r > 1e-12 { [v[0] / r, v[1] / r, v[2] / r] } else { up };
                    let ds = r - radius;
                    if ds < 0.0 && -v[2] > ds {
                        // Inside, and the flat base is nearer than the dome.
                        (-v[2], down)
                    } else {
                        (ds, n)
                    }
                } else {
                    // Below the base plane: nearest point is on the base disc or its rim.
                    let (dd, nd) = disc(p, *center, *radius);
                    intersect_orthogonal(dd, nd, -v[2], down)
                }
            }
            Shape::Cylinder { center, radius, height } => {
                let (dd, nd) = disc(p, *center, *radius);
                if dim == 2 {
                    return (dd, nd);
                }
                let (lo, hi) = (center[2], center[2] + height);
                let (dz, nz) = if p[2] - hi >= lo - p[2] { (p[2] - hi, up) } else { (lo - p[2], down) };
                intersect_orthogonal(dd, nd, dz, nz)
            }
            Shape::Box { min, max } => aabox(p, *min, *max, dim),
            Shape::Polygon { vertices, height } => {
                let (dd, nd) = polygon2d(p, vertices);
                match (dim, height) {
                    (3, Some(h)) => intersect_orthogonal(dd, nd, p[2] - h, up),
                    _ => (dd, nd),
                }
            }
            Shape::Slab { vertices, holes, floor, ceiling } => {
                crate::slab::slab_distance(p, vertices, holes, *floor, *ceiling, dim)
            }
        }
    }

    /// The nearest surface point to `p`.
    pub fn nearest_point(&self, p: P3, dim: usize) -> P3 {
        let (d, n) = self.signed_distance(p, dim);
        [p[0] - d * n[0], p[1] - d * n[1], p[2] - d * n[2]]
    }

    /// Axis-aligned bounds of the shape (z unbounded shapes report +-inf in z).
    pub fn aabb(&self) -> (P3, P3) {
        match self {
            Shape::Circle { center: c, radius: r } => {
                ([c[0] - r, c[1] - r, f64::NEG_INFINITY], [c[0] + r, c[1] + r, f64::INFINITY])
            }
            Shape::Sphere { center: c, radius: r } => ([c[0] - r, c[1] - r, c[2] - r], [c[0] + r, c[1] + r, c[2] + r]),
            Shape::Hemisphere { center: c, radius: r } => ([c[0] - r, c[1] - r, c[2]], [c[0] + r, c[1] + r, c[2] + r]),
            Shape::Cylinder { center: c, radius: r, height } => {
                ([c[0] - r, c[1] - r, c[2]], [c[0] + r, c[1] + r, c[2] + height])
            }
            Shape::Box { min, max } => (*min, *max),
            Shape::Polygon { vertices, height } => {
                let mut lo = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY];
                let mut hi = [f64::NEG_INFINITY, f64::NEG_INFINITY, height.unwrap_or(f64::INFINITY)];
                for v in vertices {
                    lo[0] = lo[0].min(v[0]);
                    lo[1] = lo[1].min(v[1]);
                    hi[0] = hi[0].max(v[0]);
                    hi[1] = hi[1].max(v[1]);
                }
                (lo, hi)
            }
            Shape::Slab { vertices, floor, ceiling, .. } => {
                let mut lo = [f64::INFINITY, f64::INFINITY, *floor];
                let mut hi = [f64::NEG_INFINITY, f64::NEG_INFINITY, *ceiling];
                for v in vertices {
                    lo[0] = lo[0].min(v[0]);
                    lo[1] = lo[1].min(v[1]);
                    hi[0] = hi[0].max(v[0]);
                    hi[1] = hi[1].max(v[1]);
                }
                (lo, hi)
            }
        }
    }

    /// True when the shape is convex (its signed distance is then a convex function):
    /// every kind but a polygon (or a slab's outline) that is not a simple convex
    /// polygon, and a slab with holes. Turn signs alone
    /// are not enough (a pentagram turns the same way at every vertex, twice round):
    /// a convex polygon also winds once, so the x and the y of its edge directions each
    /// change sign at most twice round the loop.
    pub fn is_convex(&self) -> bool {
        let v = match self {
            Shape::Polygon { vertices, .. } => vertices,
            Shape::Slab { vertices, holes, .. } if holes.is_empty() => vertices,
            Shape::Slab { .. } => return false,
            _ => return true,
        };
        let n = v.len();
        if n < 3 {
            return false;
        }
        let mut sign = 0.0f64;
        // Sign changes of the edge directions' x and y, and the first nonzero sign of each.
        let mut flips = [0usize; 2];
        let mut first = [0.0f64; 2];
        let mut last = [0.0f64; 2];
        for i in 0..n {
            let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
            let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            if cross != 0.0 {
                if sign != 0.0 && cross.signum() != sign {
                    return false;
                }
                sign = cross.signum();
            }
            for k in 0..2 {
                let e = b[k] - a[k];
                if e != 0.0 {
                    if last[k] != 0.0 && e.signum() != last[k] {
                        flips[k] += 1;
                    }
                    if first[k] == 0.0 {
                        first[k] = e.signum();
                    }
                    last[k] = e.signum();
                }
            }
        }
        for k in 0..2 {
            // Close the loop: the last edge direction against the first.
            if last[k] != 0.0 && first[k] != 0.0 && last[k] != first[k] {
                flips[k] += 1;
            }
        }
        sign != 0.0 && flips[0] <= 2 && flips[1] <= 2
    }

    /// Checks that the shape is geometrically valid in a `dim`-D world: finite
    /// coordinates, positive radius and height, a box with `min < max` on every axis, a
    /// simple polygon (at least 3 distinct vertices, no repeated consecutive vertex, no
    /// edge folding back on its neighbour, no two edges meeting anywhere but at their
    /// shared vertex, non-zero area). The error names `field` (e.g. `world.obstacles[3]`)
    /// with the part at fault and the reason. Every shape a scenario holds has passed it.
    ///
    /// ```
    /// use skyroute_core::shapes::Shape;
    /// let star = Shape::Polygon {
    ///     vertices: vec![[15.0, 10.0], [6.9098, 12.9389], [11.5451, 5.2447], [11.5451, 14.7553], [6.9098, 7.0611]],
    ///     height: None,
    /// };
    /// let e = star.validate("world.obstacles[0]", 2).unwrap_err();
    /// assert!(e.to_string().starts_with("world.obstacles[0].vertices"));
    /// assert!(e.to_string().contains("self-intersecting"));
    /// ```
    pub fn validate(&self, field: &str, dim: usize) -> crate::Result<()> {
        use crate::error::Error;
        let finite = |part: &str, v: &[f64]| -> crate::Result<()> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(Error::invalid(format!("{field}.{part}"), v, "must be finite"))
            }
        };
        let positive = |part: &str, x: f64| -> crate::Result<()> {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!("{field}.{part}"), x, "must be a finite number > 0"))
            }
        };
        match self {
            Shape::Circle { center, radius }
            | Shape::Sphere { center, radius }
            | Shape::Hemisphere { center, radius } => {
                finite("center", center)?;
                positive("radius", *radius)
            }
            Shape::Cylinder { center, radius, height } => {
                finite("center", center)?;
                positive("radius", *radius)?;
                positive("height", *height)
            }
            Shape::Box { min, max } => {
                finite("min", &min[..dim])?;
                finite("max", &max[..dim])?;
                for k in 0..dim {
                    if max[k] <= min[k] {
                        return Err(Error::invalid(
                            format!("{field}.max[{k}]"),
                            max[k],
                            format!("must be greater than min[{k}] = {} (a box of zero or negative extent)", min[k]),
                        ));
                    }
                }
                Ok(())
            }
            Shape::Polygon { vertices, height } => {
                if let Some(h) = height {
                    positive("height", *h)?;
                }
                for (j, v) in vertices.iter().enumerate() {
                    finite(&format!("vertices[{j}]"), v)?;
                }
                polygon_problem(vertices)
                    .map_or(Ok(()), |why| Err(Error::invalid(format!("{field}.vertices"), vertices, why)))
            }
            Shape::Slab { vertices, holes, floor, ceiling } => {
                finite("floor", &[*floor])?;
                finite("ceiling", &[*ceiling])?;
                if ceiling <= floor {
                    return Err(Error::invalid(
                        format!("{field}.ceiling"),
                        *ceiling,
                        format!("must be above the floor = {floor} (a slab of zero or negative thickness)"),
                    ));
                }
                for (j, v) in vertices.iter().enumerate() {
                    finite(&format!("vertices[{j}]"), v)?;
                }
                if let Some(why) = polygon_problem(vertices) {
                    return Err(Error::invalid(format!("{field}.vertices"), vertices, why));
                }
                for (h, ring) in holes.iter().enumerate() {
                    for (j, v) in ring.iter().enumerate() {
                        finite(&format!("holes[{h}][{j}]"), v)?;
                    }
                    if let Some(why) = polygon_problem(ring) {
                        return Err(Error::invalid(format!("{field}.holes[{h}]"), ring, why));
                    }
                }
                crate::slab::rings_problem(vertices, holes)
                    .map_or(Ok(()), |why| Err(Error::invalid(format!("{field}.holes"), holes, why)))
            }
        }
    }

    /// A concave slab's convex pieces (its footprint's [`crate::slab::trapezoids`],
    /// each between the same floor and ceiling); `None` for every other shape.
    fn convex_pieces(&self) -> Option<Vec<Shape>> {
        match self {
            Shape::Slab { vertices, holes, floor, ceiling } if !self.is_convex() => Some(
                crate::slab::trapezoids(vertices, holes)
                    .into_iter()
                    .map(|v| Shape::Slab { vertices: v, holes: vec![], floor: *floor, ceiling: *ceiling })
                    .collect(),
            ),
            _ => None,
        }
    }

    /// True when every point of the segment `a`-`b` keeps at least `inflation` from the
    /// shape (signed distance `>= inflation`).
    ///
    /// Along a segment the signed distance `f(t)` of a convex shape is convex, with its
    /// slope given by the normal: the sign of the slope brackets the minimum, and `f`
    /// lies above the tangents at the bracket's ends, so their crossing bounds the
    /// minimum from below. Probing at the crossing (kept a tenth of the bracket off its
    /// ends) converges like Newton's method on smooth shapes and at least geometrically;
    /// after 64 probes an undecided segment counts as blocked (a touch within rounding).
    /// Other shapes: Lipschitz bisection, at most 2^16 pieces, blocked when undecided.
    ///
    /// ```
    /// use skyroute_core::shapes::Shape;
    /// let s = Shape::Sphere { center: [0.0, 0.0, 0.0], radius: 1.0 };
    /// // Passing at distance 2 from the centre: clearance 1 from the surface.
    /// assert!(s.segment_clear([-5.0, 2.0, 0.0], [5.0, 2.0, 0.0], 1.0, 3));
    /// assert!(!s.segment_clear([-5.0, 2.0, 0.0], [5.0, 2.0, 0.0], 1.0 + 1e-9, 3));
    /// ```
    pub fn segment_clear(&self, a: P3, b: P3, inflation: f64, dim: usize) -> bool {
        if let Some(pieces) = self.convex_pieces() {
            // Exact: the segment keeps `inflation > 0` from the union of the closed
            // convex pieces exactly when it keeps it from each. A piece is tested whole,
            // never cut again (a degenerate piece is not convex by `is_convex`, and
            // cutting it again would recurse without end). At `inflation = 0` touching
            // each piece is allowed but running along a side two pieces share is inside
            // the union: then the certified test on the whole shape's distance decides.
            if inflation > 0.0 {
                return pieces.iter().all(|s| s.segment_clear_whole(a, b, inflation, dim));
            }
            if inflation < 0.0 || !pieces.iter().all(|s| s.segment_clear_whole(a, b, 0.0, dim)) {
                return false;
            }
            let f = |p: P3| self.signed_distance(p, dim).0;
            return segment_clear_lipschitz(&f, a, f(a), b, f(b), 16);
        }
        self.segment_clear_whole(a, b, inflation, dim)
    }

    /// [`Shape::segment_clear`] on the shape as one piece.
    fn segment_clear_whole(&self, a: P3, b: P3, inflation: f64, dim: usize) -> bool {
        let d = sub(b, a);
        let at = |t: f64| crate::geom::lerp(a, b, t);
        // The value and the slope (d/dt) of f(t) = signed distance - inflation.
        let eval = |t: f64| {
            let (v, n) = self.signed_distance(at(t), dim);
            (v - inflation, n[0] * d[0] + n[1] * d[1] + n[2] * d[2])
        };
        let (fa, sa) = eval(0.0);
        let (fb, sb) = eval(1.0);
        if !(fa >= 0.0 && fb >= 0.0) {
            return false;
        }
        if !self.is_convex() {
            let f = |p: P3| self.signed_distance(p, dim).0 - inflation;
            return segment_clear_lipschitz(&f, a, fa, b, fb, 16);
        }
        // Convex f: the minimum over [lo, hi] lies where the slope changes sign, and f is
        // above both end tangents, so it is at least their crossing value.
        let (mut lo, mut flo, mut slo) = (0.0f64, fa, sa);
        let (mut hi, mut fhi, mut shi) = (1.0f64, fb, sb);
        for _ in 0..64 {
            if slo >= 0.0 || shi <= 0.0 {
                // Monotone on [lo, hi]: the minimum is an end, and both are clear.
                return true;
            }
            let tx = (fhi - flo + slo * lo - shi * hi) / (slo - shi);
            if !(tx > lo && tx < hi) {
                return false;
            }
            if flo + slo * (tx - lo) >= 0.0 {
                return true;
            }
            // Next probe: the tangents' crossing, kept off the ends (bisection at worst).
            let w = hi - lo;
            let m = tx.clamp(lo + 0.1 * w, hi - 0.1 * w);
            let (fm, sm) = eval(m);
            if fm < 0.0 {
                return false;
            }
            if sm > 0.0 {
                (hi, fhi, shi) = (m, fm, sm);
            } else if sm < 0.0 {
                (lo, flo, slo) = (m, fm, sm);
            } else {
                // The minimum itself.
                return true;
            }
        }
        false
    }

    /// A lower bound of the smallest signed distance along the segment `a`-`b`, tight
    /// to within `1e-9` m for convex shapes and within `1e-6` m of the segment's length
    /// scale for concave polygons (never above the true minimum, up to rounding).
    ///
    /// Convex shapes: the signed distance `f(t)` is convex along the segment, with the
    /// normal giving a (sub)gradient; the minimum lies where the slope changes sign, and
    /// `f` lies above the tangents at the bracket's ends, so their crossing bounds it from
    /// below while the probes bound it from above; the bracket shrinks until the bounds
    /// meet. Concave polygons: Lipschitz branch and bound
    /// ([`segment_min_lipschitz`]).
    ///
    /// ```
    /// use skyroute_core::shapes::Shape;
    /// let s = Shape::Box { min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 2.0] };
    /// let d = s.segment_min_distance([-3.0, 3.0, 1.0], [5.0, 3.0, 1.0], 3);
    /// assert!((d - 1.0).abs() < 1e-9);
    /// ```
    pub fn segment_min_distance(&self, a: P3, b: P3, dim: usize) -> f64 {
        if let Some(pieces) = self.convex_pieces() {
            // Outside the union, its distance is the smallest of the pieces' (exact);
            // a segment that enters it gets the certified bound of the whole. A piece is
            // measured whole, never cut again (see `segment_clear`).
            let m = pieces.iter().map(|s| s.segment_min_distance_whole(a, b, dim)).fold(f64::INFINITY, f64::min);
            if m > 0.0 {
                return m;
            }
            let f = |p: P3| self.signed_distance(p, dim).0;
            return segment_min_lipschitz(&f, a, b, 1e-6, 1 << 16).min(m);
        }
        self.segment_min_distance_whole(a, b, dim)
    }

    /// [`Shape::segment_min_distance`] on the shape as one piece.
    fn segment_min_distance_whole(&self, a: P3, b: P3, dim: usize) -> f64 {
        if !self.is_convex() {
            let f = |p: P3| self.signed_distance(p, dim).0;
            return segment_min_lipschitz(&f, a, b, 1e-6, 1 << 16);
        }
        let d = sub(b, a);
        let eval = |t: f64| {
            let (v, n) = self.signed_distance(crate::geom::lerp(a, b, t), dim);
            (v, n[0] * d[0] + n[1] * d[1] + n[2] * d[2])
        };
        let (fa, sa) = eval(0.0);
        if sa >= 0.0 {
            return fa;
        }
        let (fb, sb) = eval(1.0);
        if sb <= 0.0 {
            return fb;
        }
        let (mut lo, mut flo, mut slo) = (0.0f64, fa, sa);
        let (mut hi, mut fhi, mut shi) = (1.0f64, fb, sb);
        let mut upper = fa.min(fb);
        let mut lower = f64::NEG_INFINITY;
        for _ in 0..200 {
            // The end tangents' crossing: f is above it on [lo, hi].
            let tx = ((fhi - flo + slo * lo - shi * hi) / (slo - shi)).clamp(lo, hi);
            lower = lower.max((flo + slo * (tx - lo)).min(fhi + shi * (tx - hi)).min(upper));
            if upper - lower <= 1e-10 || !(slo < 0.0 && shi > 0.0) {
                break;
            }
            let w = hi - lo;
            let m = tx.clamp(lo + 0.1 * w, hi - 0.1 * w);
            let (fm, sm) = eval(m);
            upper = upper.min(fm);
            if sm > 0.0 {
                (hi, fhi, shi) = (m, fm, sm);
            } else if sm < 0.0 {
                (lo, flo, slo) = (m, fm, sm);
            } else {
                return fm;
            }
            if w < 1e-15 {
                break;
            }
        }
        lower.min(upper)
    }

    /// The scenario-file name of the shape's kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Circle { .. } => "circle",
            Shape::Sphere { .. } => "sphere",
            Shape::Hemisphere { .. } => "hemisphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Box { .. } => "box",
            Shape::Polygon { .. } => "polygon",
            Shape::Slab { .. } => "slab",
        }
    }
}

/// Why the polygon `v` is not simple and non-degenerate, or `None` when it is (see
/// [`Shape::validate`]). Edges meet only at the vertex they share: any other touch, a
/// crossing, an overlap or an edge folding back counts (tolerance 1e-12 of the polygon's
/// extent). O(n^2) edge pairs after an x-extent test.
pub fn polygon_problem(v: &[[f64; 2]]) -> Option<String> {
    let n = v.len();
    if n < 3 {
        return Some(format!("a polygon needs at least 3 vertices, got {n}"));
    }
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in v {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if ext <= 0.0 {
        return Some("all vertices coincide (zero area)".into());
    }
    let eps = 1e-12 * ext;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[0] - b[0]).abs() <= eps && (a[1] - b[1]).abs() <= eps {
            return Some(format!(
                "vertices {i} and {} repeat the same point {a:?} (a ring is not closed by repeating its first vertex)",
                (i + 1) % n
            ));
        }
    }
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| -> f64 {
        let o = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if o.abs() <= eps * ext {
            0.0
        } else {
            o.signum()
        }
    };
    // `c` on the segment `a`-`b` (collinear, within its box).
    let on = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| -> bool {
        c[0] >= a[0].min(b[0]) - eps
            && c[0] <= a[0].max(b[0]) + eps
            && c[1] >= a[1].min(b[1]) - eps
            && c[1] <= a[1].max(b[1]) + eps
    };
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        // Adjacent edges a-b, b-c: degenerate when c folds back along a-b.
        if orient(a, b, c) == 0.0 && (a[0] - b[0]) * (c[0] - b[0]) + (a[1] - b[1]) * (c[1] - b[1]) > 0.0 {
            return Some(format!("the edges at vertex {} fold back on each other (a zero-width spike)", (i + 1) % n));
        }
    }
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let (ax0, ax1) = (a[0].min(b[0]) - eps, a[0].max(b[0]) + eps);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing vertex
            }
            let (c, d) = (v[j], v[(j + 1) % n]);
            if c[0].max(d[0]) < ax0 || c[0].min(d[0]) > ax1 {
                continue;
            }
            let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
            let cross = o1 * o2 < 0.0 && o3 * o4 < 0.0;
            let touch = (o1 == 0.0 && on(a, b, c))
                || (o2 == 0.0 && on(a, b, d))
                || (o3 == 0.0 && on(c, d, a))
                || (o4 == 0.0 && on(c, d, b));
            if cross || touch {
                return Some(format!(
                    "self-intersecting: edge {i} ({a:?}-{b:?}) meets edge {j} ({c:?}-{d:?}); a polygon must be simple"
                ));
            }
        }
    }
    let area2: f64 = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            (a[0] - lo[0]) * (b[1] - lo[1]) - (b[0] - lo[0]) * (a[1] - lo[1])
        })
        .sum();
    if area2.abs() <= 1e-9 * ext * ext {
        return Some(format!("zero area ({} m^2): the vertices are collinear", 0.5 * area2.abs()));
    }
    None
}

/// True when the 1-Lipschitz clearance `f` stays `>= 0` along `a`-`b` (`fa`, `fb` its
/// end values): halves the segment until the end values prove each piece clear, at most
/// `depth` times (blocked when undecided).
pub fn segment_clear_lipschitz(f: &dyn Fn(P3) -> f64, a: P3, fa: f64, b: P3, fb: f64, depth: u32) -> bool {
    if fa < 0.0 || fb < 0.0 {
        return false;
    }
    let l = crate::geom::dist(a, b);
    if fa + fb >= l {
        return true;
    }
    if depth == 0 {
        return false;
    }
    let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])];
    let fm = f(m);
    segment_clear_lipschitz(f, a, fa, m, fm, depth - 1) && segment_clear_lipschitz(f, m, fm, b, fb, depth - 1)
}

/// A lower bound of the minimum of the 1-Lipschitz `f` along `a`-`b`: branch and bound
/// on the pieces of the segment (a piece of length `l` with end values `fa`, `fb` has
/// its minimum `>= (fa + fb - l) / 2`), refining the piece with the lowest bound until
/// it is within `tol` of the best value seen or `max_evals` evaluations are spent; the
/// bound returned is certified either way (the lowest bound of the pieces left).
pub fn segment_min_lipschitz(f: &dyn Fn(P3) -> f64, a: P3, b: P3, tol: f64, max_evals: usize) -> f64 {
    use std::cmp::Ordering;
    use std::collections::BinaryHeap;
    #[derive(PartialEq)]
    struct Piece {
        bound: f64,
        t0: f64,
        f0: f64,
        t1: f64,
        f1: f64,
    }
    impl Eq for Piece {}
    impl PartialOrd for Piece {
        fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Piece {
        // A max-heap on -bound: the lowest bound first.
        fn cmp(&self, o: &Self) -> Ordering {
            o.bound.total_cmp(&self.bound)
        }
    }
    let len = crate::geom::dist(a, b);
    let at = |t: f64| crate::geom::lerp(a, b, t);
    let (fa, fb) = (f(a), f(b));
    let mut best = fa.min(fb);
    if len == 0.0 || !best.is_finite() {
        return best;
    }
    let bound = |f0: f64, f1: f64, t0: f64, t1: f64| (0.5 * (f0 + f1 - len * (t1 - t0))).min(f0.min(f1));
    let mut heap = BinaryHeap::new();
    heap.push(Piece { bound: bound(fa, fb, 0.0, 1.0), t0: 0.0, f0: fa, t1: 1.0, f1: fb });
    let mut evals = 2;
    while let Some(p) = heap.pop() {
        if best - p.bound <= tol || evals >= max_evals {
            return p.bound;
        }
        let tm = 0.5 * (p.t0 + p.t1);
        let fm = f(at(tm));
        evals += 1;
        best = best.min(fm);
        heap.push(Piece { bound: bound(p.f0, fm, p.t0, tm), t0: p.t0, f0: p.f0, t1: tm, f1: fm });
        heap.push(Piece { bound: bound(fm, p.f1, tm, p.t1), t0: tm, f0: fm, t1: p.t1, f1: p.f1 });
    }
    best
}

/// Checks that `n` is the gradient of `d` by central differences (used by tests).
pub fn numeric_normal(s: &Shape, p: P3, dim: usize, h: f64) -> P3 {
    let mut g = [0.0; 3];
    for k in 0..dim {
        let mut a = p;
        let mut b = p;
        a[k] += h;
        b[k] -= h;
        g[k] = (s.signed_distance(a, dim).0 - s.signed_distance(b, dim).0) / (2.0 * h);
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Concave slabs on an integer lattice (collinear vertices, degenerate trapezoids):
    /// the segment test and clearance measure each convex piece whole and never recurse
    /// into it again (a CI run overflowed the stack on such a piece).
    #[test]
    fn concave_slabs_with_degenerate_pieces_terminate() {
        let mut x = 424242u64;
        let mut next = |m: u64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % m
        };
        let mut tested = 0;
        for _ in 0..3000 {
            let n = 4 + next(6) as usize;
            let vertices: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    let r = 1.0 + next(4) as f64;
                    [(10.0 + r * a.cos()).round(), (10.0 + r * a.sin()).round()]
                })
                .collect();
            let s = Shape::Slab { vertices, holes: vec![], floor: 0.0, ceiling: 5.0 };
            if s.validate("s", 3).is_err() {
                continue;
            }
            tested += 1;
            let a = [next(20) as f64, next(20) as f64, next(6) as f64];
            let b = [next(20) as f64, next(20) as f64, next(6) as f64];
            let m = s.segment_min_distance(a, b, 3);
            assert!(m.is_finite());
            let clear = s.segment_clear(a, b, 0.0, 3);
            // A positive bound means clear; a clearly negative one means blocked.
            assert!(clear || m <= 1e-9, "{s:?} {a:?}-{b:?}: min {m} but blocked");
            assert!(!clear || m >= -1e-3, "{s:?} {a:?}-{b:?}: min {m} but clear");
        }
        assert!(tested > 300, "{tested} valid slabs");
    }

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Circle { center: [5.0, 5.0, 0.0], radius: 2.0 },
            Shape::Sphere { center: [5.0, 5.0, 5.0], radius: 2.0 },
            Shape::Hemisphere { center: [5.0, 5.0, 0.0], radius: 3.0 },
            Shape::Cylinder { center: [5.0, 5.0, 0.0], radius: 2.0, height: 4.0 },
            Shape::Box { min: [2.0, 3.0, 0.0], max: [6.0, 8.0, 5.0] },
            Shape::Polygon { vertices: vec![[1.0, 1.0], [8.0, 2.0], [4.0, 9.0]], height: Some(6.0) },
            Shape::Slab { vertices: vec![[1.0, 1.0], [8.0, 2.0], [4.0, 9.0]], holes: vec![], floor: 2.0, ceiling: 6.5 },
        ]
    }

    #[test]
    fn normal_is_gradient_of_distance() {
        let pts =
            [[0.3, 0.7, 0.2], [9.1, 5.2, 7.3], [5.4, 5.1, 1.0], [4.0, 4.0, 8.0], [5.0, 6.1, 3.3], [4.6, 6.0, 5.9]];
        for s in shapes() {
            for dim in [2, 3] {
                for p0 in pts {
                    let p = if dim == 2 { [p0[0], p0[1], 0.0] } else { p0 };
                    let (_, n) = s.signed_distance(p, dim);
                    let g = numeric_normal(&s, p, dim, 1e-6);
                    for k in 0..dim {
                        assert!((n[k] - g[k]).abs() < 1e-4, "{s:?} dim {dim} at {p:?}: n {n:?} vs grad {g:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn known_distances() {
        let h = Shape::Hemisphere { center: [0.0, 0.0, 0.0], radius: 3.0 };
        assert!((h.signed_distance([0.0, 0.0, 5.0], 3).0 - 2.0).abs() < 1e-12);
        assert!((h.signed_distance([0.0, 0.0, 1.0], 3).0 + 1.0).abs() < 1e-12); // base nearer
        let b = Shape::Box { min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 2.0] };
        assert!((b.signed_distance([3.0, 3.0, 1.0], 3).0 - 2f64.sqrt()).abs() < 1e-12);
        assert!((b.signed_distance([1.0, 1.5, 1.0], 3).0 + 0.5).abs() < 1e-12);
        let poly = Shape::Polygon { vertices: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]], height: None };
        assert!((poly.signed_distance([2.0, 1.0, 50.0], 3).0 + 1.0).abs() < 1e-12);
        assert!((poly.signed_distance([6.0, 2.0, 0.0], 2).0 - 2.0).abs() < 1e-12);
        let cyl = Shape::Cylinder { center: [0.0, 0.0, 0.0], radius: 1.0, height: 2.0 };
        assert!((cyl.signed_distance([0.0, 0.0, 5.0], 3).0 - 3.0).abs() < 1e-12);
        assert!((cyl.signed_distance([4.0, 0.0, 1.0], 2).0 - 3.0).abs() < 1e-12);
    }

    #[test]
    fn segment_test_agrees_with_dense_sampling() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut concave = shapes();
        concave.push(Shape::Polygon {
            vertices: vec![[1.0, 1.0], [9.0, 1.0], [9.0, 9.0], [5.0, 3.0], [1.0, 9.0]],
            height: Some(5.0),
        });
        assert!(!concave.last().unwrap().is_convex() && concave[5].is_convex());
        // A concave slab with a hole, decided through its convex pieces.
        concave.push(Shape::Slab {
            vertices: vec![
                [0.0, 0.0],
                [10.0, 0.0],
                [10.0, 10.0],
                [7.0, 10.0],
                [7.0, 4.0],
                [3.0, 4.0],
                [3.0, 10.0],
                [0.0, 10.0],
            ],
            holes: vec![vec![[1.0, 1.0], [2.5, 1.0], [2.5, 2.5], [1.0, 2.5]]],
            floor: 1.0,
            ceiling: 6.0,
        });
        let (mut clear, mut blocked, mut grazing) = (0, 0, 0);
        for s in &concave {
            for dim in [2, 3] {
                for _ in 0..1500 {
                    let mut a: P3 =
                        [rng.random_range(-2.0..12.0), rng.random_range(-2.0..12.0), rng.random_range(-2.0..10.0)];
                    let mut b: P3 =
                        [rng.random_range(-2.0..12.0), rng.random_range(-2.0..12.0), rng.random_range(-2.0..10.0)];
                    if dim == 2 {
                        a[2] = 0.0;
                        b[2] = 0.0;
                    }
                    let infl = rng.random_range(0.0..1.5);
                    // Dense samples: the minimum signed distance along the segment.
                    let n = 2_000;
                    let min = (0..=n)
                        .map(|i| {
                            let t = i as f64 / n as f64;
                            s.signed_distance(crate::geom::lerp(a, b, t), dim).0
                        })
                        .fold(f64::INFINITY, f64::min)
                        - infl;
                    let got = s.segment_clear(a, b, infl, dim);
                    // Samples are 1e-2 m apart at most: the true minimum is within that of theirs.
                    let tol = crate::geom::dist(a, b) / n as f64;
                    if min > tol {
                        assert!(got, "{s:?} dim {dim}: {a:?}-{b:?} infl {infl}: min {min} but blocked");
                        clear += 1;
                    } else if min < 0.0 {
                        assert!(!got, "{s:?} dim {dim}: {a:?}-{b:?} infl {infl}: min {min} but clear");
                        blocked += 1;
                    } else {
                        grazing += 1;
                    }
                }
            }
        }
        assert!(clear > 2500 && blocked > 2500, "{clear} clear, {blocked} blocked, {grazing} grazing");
    }
}
