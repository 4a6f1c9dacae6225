//! Small vector helpers. Points are always `[f64; 3]`; a 2D world keeps `z = 0`, so one
//! code path serves both dimensions.

/// A point or vector: x east, y north, z up (metres).
pub type P3 = [f64; 3];

/// `a + b`.
#[inline]
pub fn add(a: P3, b: P3) -> P3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// `a - b`.
#[inline]
pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `a * s`.
#[inline]
pub fn scale(a: P3, s: f64) -> P3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// The dot product.
#[inline]
pub fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// The Euclidean length.
#[inline]
pub fn norm(a: P3) -> f64 {
    dot(a, a).sqrt()
}
/// The Euclidean distance.
#[inline]
pub fn dist(a: P3, b: P3) -> f64 {
    norm(sub(a, b))
}
/// `a + s * b`.
#[inline]
pub fn axpy(a: P3, s: f64, b: P3) -> P3 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// The point `a + t (b - a)`.
#[inline]
pub fn lerp(a: P3, b: P3, t: f64) -> P3 {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]
}

/// The part of the ray `o + t d`, `0 <= t <= t_max`, inside the box `[lo, hi]` over the
/// first `dim` axes (Liang-Barsky clipping), as `(t0, t1)`; `None` when it misses the box.
/// The one box clipping of the core: the segment tests of the shape index and the
/// sight lines (`t_max = 1`, `d = b - a`), the session's ray clipping and the depth
/// camera's box hits (`t_max = inf`).
///
/// ```
/// use skyroute_core::geom::clip_ray;
/// let (t0, t1) = clip_ray([-1.0, 0.5, 0.5], [4.0, 0.0, 0.0], [0.0; 3], [1.0; 3], 1.0, 3).unwrap();
/// assert_eq!((t0, t1), (0.25, 0.5));
/// assert!(clip_ray([-1.0, 2.0, 0.5], [4.0, 0.0, 0.0], [0.0; 3], [1.0; 3], 1.0, 3).is_none());
/// // In 2D the third axis is not tested.
/// assert!(clip_ray([-1.0, 0.5, 9.0], [4.0, 0.0, 0.0], [0.0; 3], [1.0; 3], 1.0, 2).is_some());
/// ```
#[inline]
pub fn clip_ray(o: P3, d: P3, lo: P3, hi: P3, t_max: f64, dim: usize) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, t_max);
    for k in 0..dim {
        if d[k] == 0.0 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (mut u, mut v) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        if u > v {
            std::mem::swap(&mut u, &mut v);
        }
        t0 = t0.max(u);
        t1 = t1.min(v);
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// The parameter `t` in `[0, 1]` of the point of the segment `a`-`b` nearest `p`
/// (0 for a segment of length zero): that point is `lerp(a, b, t)`.
#[inline]
pub fn segment_param(p: P3, a: P3, b: P3) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The unit vector along `a`, or `None` for a (near) zero vector.
#[inline]
pub fn unit(a: P3) -> Option<P3> {
    let n = norm(a);
    if n > 1e-12 {
        Some(scale(a, 1.0 / n))
    } else {
        None
    }
}

/// Length of a polyline.
pub fn polyline_length(path: &[P3]) -> f64 {
    path.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Pads a 2- or 3-vector to a point (z = 0 in 2D).
pub fn to_p3(v: &[f64]) -> P3 {
    [v.first().copied().unwrap_or(0.0), v.get(1).copied().unwrap_or(0.0), v.get(2).copied().unwrap_or(0.0)]
}
