//! The session's insert costs, split into the map's part and the distance field's part:
//! `FlightSession::insert_points` of 10,000 points in a 15 m ball (uniform directions,
//! range 2 .. 15 m, as `skyroute.bench.session_bench` draws them) and
//! `FlightSession::insert_depth` of a 160 x 120 image of the paper-3d truth, each into a
//! session with `defer_field` so that the map's insert and the field's update
//! (`update_field`) are timed apart. Prints a table and one JSON line.
//!
//! `cargo bench -p skyroute-core --bench session_insert -- [repeat]` (default 50).

use skyroute_core::geom::P3;
use skyroute_core::params::{ParamValue, Params};
use skyroute_core::scenario::Scenario;
use skyroute_core::session::depth::{Intrinsics, Pose};
use skyroute_core::session::render::render_depth_over;
use skyroute_core::session::{FlightSession, SessionParams};
use std::path::Path;
use std::time::Instant;

fn pct(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    if s.is_empty() {
        return f64::NAN;
    }
    let x = q / 100.0 * (s.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    s[i] + (s[(i + 1).min(s.len() - 1)] - s[i]) * f
}

fn session(scn: &Scenario) -> FlightSession {
    let mut raw = Params::new();
    raw.insert("defer_field".to_string(), ParamValue::Bool(true));
    let params = SessionParams::read(&raw).expect("session params");
    FlightSession::new(scn, &params).expect("session")
}

/// Times `insert` then `update_field` per scan; (map ms, field ms, total ms) per scan
/// and the mean of the map's changes and the field's updated cells per scan.
fn timed(
    s: &mut FlightSession,
    scans: usize,
    mut insert: impl FnMut(&mut FlightSession, usize),
) -> ([Vec<f64>; 3], [f64; 2]) {
    let (mut m, mut f, mut t) = (vec![], vec![], vec![]);
    let (mut changes, mut updated) = (0.0, 0.0);
    for i in 0..scans {
        let a = Instant::now();
        insert(s, i);
        let b = Instant::now();
        changes += s.known().map.pending_changes() as f64 / scans as f64;
        s.update_field();
        let c = Instant::now();
        m.push((b - a).as_secs_f64() * 1e3);
        f.push((c - b).as_secs_f64() * 1e3);
        t.push((c - a).as_secs_f64() * 1e3);
        updated += s.known().df.last_updated() as f64 / scans as f64;
    }
    ([m, f, t], [changes, updated])
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let repeat: usize = args.iter().filter_map(|a| a.parse().ok()).next().unwrap_or(50);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml");
    let scn = Scenario::load(&file).expect("paper-3d");

    // Clouds of 10,000 points in a 15 m ball around the sensor.
    let mut rng = 1u64;
    let mut r = || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let origin = [30.0, 30.0, 20.0];
    let clouds: Vec<Vec<P3>> = (0..repeat)
        .map(|_| {
            (0..10_000)
                .map(|_| loop {
                    let d = [2.0 * r() - 1.0, 2.0 * r() - 1.0, 2.0 * r() - 1.0];
                    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    if n > 1e-3 && n <= 1.0 {
                        let l = 2.0 + 13.0 * r();
                        break [origin[0] + d[0] / n * l, origin[1] + d[1] / n * l, origin[2] + d[2] / n * l];
                    }
                })
                .collect()
        })
        .collect();
    let mut s = session(&scn);
    let points = timed(&mut s, repeat, |s, i| s.insert_points(&clouds[i], origin, 15.0).expect("insert"));

    // Depth images of the truth from poses along the first half of the start-goal line.
    let (w, h) = (160, 120);
    let k = Intrinsics::from_fov(w, h, 90.0, 60.0).expect("intrinsics");
    let (a, b) = ([scn.start[0], scn.start[1], 10.0], [scn.goal[0], scn.goal[1], 10.0]);
    let images: Vec<(Pose, Vec<f32>)> = (0..repeat)
        .map(|i| {
            let t = 0.5 * i as f64 / (repeat.max(2) - 1) as f64;
            let p = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2]];
            let pose = Pose::looking_along(p, [b[0] - a[0], b[1] - a[1], 0.0]).expect("pose");
            let mut d = vec![];
            render_depth_over(&scn.world.obstacles, scn.world.terrain.as_ref(), &pose, &k, w, h, 15.0, &mut d);
            (pose, d)
        })
        .collect();
    let mut s = session(&scn);
    let depth = timed(&mut s, repeat, |s, i| {
        s.insert_depth(&images[i].1, w, h, &images[i].0, &k, 15.0).expect("insert");
    });

    println!(
        "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "what", "map p50", "map p95", "df p50", "df p95", "all p50", "all p95", "changes", "df cells"
    );
    let mut json = vec![];
    for (name, ([m, f, t], [ch, up])) in [("insert_points", &points), ("insert_depth", &depth)] {
        println!(
            "{:<14} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.0} {:>8.0}",
            name,
            pct(m, 50.0),
            pct(m, 95.0),
            pct(f, 50.0),
            pct(f, 95.0),
            pct(t, 50.0),
            pct(t, 95.0),
            ch,
            up
        );
        json.push(format!(
            "\"{name}\": {{\"repeat\": {repeat}, \"map_p50_ms\": {:.4}, \"map_p95_ms\": {:.4}, \"field_p50_ms\": {:.4}, \"field_p95_ms\": {:.4}, \"p50_ms\": {:.4}, \"p95_ms\": {:.4}, \"changes\": {ch:.0}, \"field_cells_updated\": {up:.0}}}",
            pct(m, 50.0),
            pct(m, 95.0),
            pct(f, 50.0),
            pct(f, 95.0),
            pct(t, 50.0),
            pct(t, 95.0)
        ));
    }
    println!("{{{}}}", json.join(", "));
}
