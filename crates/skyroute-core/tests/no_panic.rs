//! No panic on any input (issue 16): every value of the TOML data model in every kind of
//! field loads or is a typed error that names the field; corrupt MovingAI files are typed
//! errors, never a panic or an allocation of what their header claims; grids whose size
//! overflows or exceeds the memory budget are errors raised before allocating.

use skyroute_core::error::Error;
use skyroute_core::grid::Grid;
use skyroute_core::movingai;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use skyroute_core::termination::MemoryBudget;
use std::panic::{catch_unwind, AssertUnwindSafe};

const BASE: &str = r#"
name = "base"
[world]
bounds = [[0, 20], [0, 20]]
resolution = 1.0
[[world.obstacles]]
kind = "circle"
center = [10, 10]
radius = 2
[mission]
start = [1, 1]
goal = [18, 18]
[planner]
name = "astar"
[planner.params]
heuristic_weight = 1.0
"#;

/// Every kind of TOML value, as text.
const VALUES: &[&str] = &[
    "\"text\"",
    "\"🚁🚁🚁\"",
    "\"\"",
    "0",
    "-1",
    "9223372036854775807",
    "-9223372036854775808",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "true",
    "1979-05-27T07:32:00Z",
    "1979-05-27",
    "07:32:00",
    "1979-05-27T07:32:00",
    "[]",
    "[[]]",
    "[1, 2]",
    "[1, 2, 3, 4]",
    "[\"a\", \"b\"]",
    "[1979-05-27, 1979-05-28]",
    "{}",
    "{ a = 1 }",
    "[[1, 2], [3, 4]]",
];

/// The `key = value` lines of BASE that the mutation replaces, with the field each names.
const FIELDS: &[(&str, &str)] = &[
    ("name = \"base\"", "name"),
    ("bounds = [[0, 20], [0, 20]]", "bounds"),
    ("resolution = 1.0", "resolution"),
    ("kind = \"circle\"", "kind"),
    ("center = [10, 10]", "center"),
    ("radius = 2", "radius"),
    ("start = [1, 1]", "start"),
    ("goal = [18, 18]", "goal"),
    ("name = \"astar\"", "name"),
    ("heuristic_weight = 1.0", "heuristic_weight"),
];

fn load(text: &str) -> Result<Scenario, Error> {
    match catch_unwind(AssertUnwindSafe(|| Scenario::from_toml_str(text, None))) {
        Ok(r) => r,
        Err(_) => panic!("the loader panicked on:\n{text}"),
    }
}

#[test]
fn every_toml_value_in_every_field_loads_or_names_the_field() {
    let (mut ok, mut err) = (0, 0);
    let e = load(&BASE.replace("name = \"base\"", "name = 1979-05-27T07:32:00Z")).unwrap_err();
    assert!(e.to_string().contains("line 2"), "{e}");
    for (line, key) in FIELDS {
        for v in VALUES {
            let new_line = format!("{} = {v}", line.split(" = ").next().unwrap_or(key));
            let text = BASE.replacen(line, &new_line, 1);
            match load(&text) {
                Ok(scn) => {
                    ok += 1;
                    // A loaded scenario plans or is a typed error, never a panic.
                    let r = catch_unwind(AssertUnwindSafe(|| planners::plan(&scn, &scn.planner)));
                    assert!(r.is_ok(), "planning panicked for {key} = {v}");
                }
                Err(e) => {
                    err += 1;
                    let msg = e.to_string();
                    if let Error::Syntax { line: at, .. } = e {
                        // A value of the wrong type: the message names the key, or the
                        // error gives the value's line.
                        let line_no = BASE.lines().position(|l| l.trim() == *line).map(|i| i + 1);
                        assert!(
                            msg.contains(key) || Some(at) == line_no,
                            "{key} = {v}: the error names neither the field nor its line: {msg}"
                        );
                    } else {
                        // A value of the right type outside its domain, or one that makes
                        // another field invalid (a circle moved onto the start): typed,
                        // naming a field.
                        assert!(!e.field().is_empty(), "{key} = {v}: {msg}");
                    }
                }
            }
        }
    }
    assert!(ok > 10 && err > 100, "{ok} loaded, {err} errors");
}

#[test]
fn unknown_keys_with_odd_values_and_unicode_are_typed() {
    for v in VALUES {
        let text = BASE.replace("[mission]", &format!("[mission]\n\"kéy🚁\" = {v}"));
        let e = load(&text).unwrap_err();
        assert!(matches!(e, Error::UnknownKey { .. } | Error::Syntax { .. }), "{e:?}");
    }
    // A value of 60 helicopters (240 bytes): the message is cut on a character boundary.
    let kind = "🚁".repeat(60);
    let text = BASE.replace("kind = \"circle\"", &format!("kind = \"{kind}\""));
    let e = load(&text).unwrap_err();
    assert_eq!(e.field(), "world.obstacles[0].kind");
    assert!(e.to_string().contains("..."), "{e}");
    let random = format!("[world.random]\nseed = 1\ncount = 1\nkind = \"{kind}\"\nradius = [1, 2]\n[mission]");
    let text = BASE.replace("[mission]", &random);
    let e = load(&text).unwrap_err();
    assert!(e.field().starts_with("world.random"), "{e}");
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for depth in [100, 1000, 100_000] {
        let v = format!("{}1{}", "[".repeat(depth), "]".repeat(depth));
        let text = BASE.replace("[planner.params]", &format!("[planner.params]\ndeep = {v}"));
        let e = load(&text).unwrap_err();
        assert!(matches!(e, Error::Syntax { .. }), "{depth}: {e:?}");
        let t = format!("{}1{}", "{a = ".repeat(depth), "}".repeat(depth));
        let text = BASE.replace("[planner.params]", &format!("[planner.params]\ndeep = {t}"));
        assert!(load(&text).is_err());
        let json = format!("{{\"world\": {}1{}}}", "[".repeat(depth), "]".repeat(depth));
        assert!(Scenario::from_json_str(&json, None).is_err());
    }
}

#[test]
fn grid_sizes_are_checked_before_allocating() {
    let budget = MemoryBudget::default();
    // The wrap of the issue: 2^32 * 2^32 * 1 nodes was length 0.
    let e = Grid::with_budget(3, [1 << 32, 1 << 32, 1], [0.0; 3], 1.0, &budget, "map").unwrap_err();
    assert!(matches!(e, Error::Memory { .. }), "{e:?}");
    let e = Grid::with_budget(3, [usize::MAX, 3, 1], [0.0; 3], 1.0, &budget, "map").unwrap_err();
    assert!(matches!(e, Error::Memory { .. }));
    // The issue's world: 667^3 nodes at resolution 1.5 is a typed error, quickly.
    let text = BASE
        .replace("bounds = [[0, 20], [0, 20]]", "bounds = [[0, 1000], [0, 1000], [0, 1000]]")
        .replace("resolution = 1.0", "resolution = 1.5")
        .replace("center = [10, 10]", "center = [10, 10, 0]")
        .replace("start = [1, 1]", "start = [1, 1, 1]")
        .replace("goal = [18, 18]", "goal = [18, 18, 1]")
        .replace("[planner]", "[planner]\nmax_memory_mb = 2000");
    let scn = load(&text).unwrap();
    let t = std::time::Instant::now();
    for planner in ["astar", "theta_star", "hybrid"] {
        let mut cfg = PlannerConfig { name: planner.into(), ..scn.planner.clone() };
        // The dense grid: `grid = "auto"` plans a world this large on the sparse lattice.
        cfg.params.insert("grid".into(), skyroute_core::params::ParamValue::Str("dense".into()));
        let e = planners::plan(&scn, &cfg).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Memory { .. }), "{planner}: {msg}");
        assert!(msg.contains("296740963 nodes") && msg.contains("bytes"), "{msg}");
        assert_eq!(e.field(), "world.resolution");
    }
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
    // The budget is a scenario key, checked.
    let bad = load(&text.replace("max_memory_mb = 2000", "max_memory_mb = -3")).unwrap_err();
    assert_eq!(bad.field(), "planner.max_memory_mb");
}

/// A small xorshift: the corruption loop is seeded and needs no crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn small_maps() -> Vec<(&'static str, Vec<u8>)> {
    let mut map2 = b"type octile\nheight 6\nwidth 8\nmap\n".to_vec();
    for y in 0..6 {
        for x in 0..8 {
            map2.push(if (x + y) % 5 == 0 { b'@' } else { b'.' });
        }
        map2.push(b'\n');
    }
    let mut map3 = b"voxel 6 5 4\n".to_vec();
    for i in 0..20 {
        map3.extend_from_slice(format!("{} {} {}\n", i % 6, i % 5, i % 4).as_bytes());
    }
    vec![("m.map", map2), ("m.3dmap", map3)]
}

/// Mutations a fuzzer makes: flipped and inserted bytes, huge, negative and zero numbers
/// in the header, truncation, binary garbage.
fn corrupt(rng: &mut Rng, data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    match rng.below(7) {
        0 => {
            let i = rng.below(d.len());
            d[i] = rng.next() as u8;
        }
        1 => d.truncate(rng.below(d.len())),
        2 => {
            let junk: Vec<u8> = (0..rng.below(64) + 1).map(|_| rng.next() as u8).collect();
            let i = rng.below(d.len());
            d.splice(i..i, junk);
        }
        _ => {
            let text = String::from_utf8_lossy(&d).into_owned();
            let nums = ["4294967297", "18446744073709551615", "-5", "0", "99999999999999999999", "1e9", "65536"];
            let n = nums[rng.below(nums.len())];
            let mut words: Vec<String> = text.split(' ').map(String::from).collect();
            let lines: Vec<&str> = text.lines().collect();
            if rng.below(2) == 0 && lines.len() > 2 {
                // A header number.
                let l = rng.below(3.min(lines.len()));
                let mut ls: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                let mut ws: Vec<String> = ls[l].split(' ').map(String::from).collect();
                let k = ws.len() - 1;
                ws[k] = n.into();
                ls[l] = ws.join(" ");
                return ls.join("\n").into_bytes();
            }
            let i = rng.below(words.len());
            words[i] = n.into();
            d = words.join(" ").into_bytes();
        }
    }
    d
}

#[test]
fn corrupt_movingai_maps_are_typed_errors() {
    let dir = std::env::temp_dir().join(format!("skyroute-corrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let budget = MemoryBudget::from_mb(Some(64.0)).unwrap();
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let (mut ok, mut err) = (0, 0);
    let t = std::time::Instant::now();
    for (name, data) in small_maps() {
        let path = dir.join(name);
        for _ in 0..400 {
            let bytes = corrupt(&mut rng, &data);
            std::fs::write(&path, &bytes).unwrap();
            let r = catch_unwind(AssertUnwindSafe(|| movingai::load_map_within(&path, &budget)));
            match r {
                Ok(Ok(g)) => {
                    ok += 1;
                    assert_eq!(g.blocked.len(), g.size.iter().product::<usize>());
                }
                Ok(Err(e)) => {
                    err += 1;
                    assert!(matches!(e, Error::Syntax { .. } | Error::Memory { .. } | Error::Io { .. }), "{e:?}");
                }
                Err(_) => panic!("load_map panicked on {:?}", String::from_utf8_lossy(&bytes)),
            }
        }
    }
    assert!(ok > 0 && err > 100, "{ok} loaded, {err} errors");
    assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
    // The issue's headers.
    let path = dir.join("big.3dmap");
    std::fs::write(&path, "voxel 4294967296 4294967296 1\n1 1 0\n").unwrap();
    assert!(matches!(movingai::load_map_within(&path, &budget), Err(Error::Memory { .. })));
    std::fs::write(&path, "voxel 100000 100000 1000\n").unwrap();
    let e = movingai::load_map_within(&path, &budget).unwrap_err();
    assert!(e.to_string().contains("10000000000000 nodes"), "{e}");
    let path = dir.join("big.map");
    std::fs::write(&path, "type octile\nheight 60000\nwidth 60000\nmap\n...\n").unwrap();
    let e = movingai::load_map_within(&path, &budget).unwrap_err();
    assert!(e.to_string().contains("do not fit"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn costs_stay_finite_or_are_flagged() {
    // Bounds whose squared diagonal would overflow are refused, naming the field.
    let text = BASE
        .replace("bounds = [[0, 20], [0, 20]]", "bounds = [[0, 1e200], [0, 1e200]]")
        .replace("resolution = 1.0", "resolution = 1e199");
    let e = load(&text).unwrap_err();
    assert_eq!(e.field(), "world.bounds[0]");
    // A fuel price near the largest float overflows the cost: the plan says so.
    let text = BASE.replace("[mission]", "[cost]\nfuel_per_m = 1e308\n[mission]");
    let scn = load(&text).unwrap();
    let plan = planners::plan(&scn, &scn.planner).unwrap();
    assert!(!plan.cost.total.is_finite());
    assert!(plan.events.iter().any(|e| e.kind == "non_finite_cost"), "{:?}", plan.events);
}

#[test]
fn devices_and_lying_npy_headers_are_refused() {
    use skyroute_core::terrain::Terrain;
    // A device never ends: refused before a byte is read.
    let e = movingai::load_map(std::path::Path::new("/dev/zero")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }) && e.to_string().contains("not a regular file"), "{e}");
    let e = Terrain::load_npy(std::path::Path::new("/dev/zero"), [0.0, 0.0], 1.0).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    // A .npy header claiming 10^10 values in a file of a few bytes.
    let dir = std::env::temp_dir().join(format!("skyroute-npy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut header = "{'descr': '<f8', 'fortran_order': False, 'shape': (100000, 100000), }".to_string();
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    bytes.extend_from_slice(&[0u8; 64]);
    let p = dir.join("t.npy");
    std::fs::write(&p, &bytes).unwrap();
    let e = Terrain::load_npy(&p, [0.0, 0.0], 1.0).unwrap_err();
    assert!(matches!(e, Error::Shape { .. }), "{e:?}");
    std::fs::remove_dir_all(&dir).ok();
}
