//! MovingAI benchmark files: 2D `.map` / `.scen` and 3D (Warframe) `.3dmap` / `.3dscen`.

use crate::error::{Error, Result};
use crate::grid::Grid;
use std::path::Path;

/// One benchmark problem: start and goal cells and the optimal path length.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub bucket: u32,
    pub start: [usize; 3],
    pub goal: [usize; 3],
    pub optimal: f64,
    /// The unit of the last digit `optimal` is printed with in the file (`1e-8` for
    /// `94.58554144`, `1e-4` for `61.3259`, `1` for `4`): the files round the optimal
    /// length, so a check against it can only be this precise.
    pub optimal_precision: f64,
}

/// The unit of the last printed digit of a decimal number (`"61.3259"` -> `1e-4`,
/// `"4"` -> `1`, `"1.5e2"` -> `10`).
pub fn printed_precision(text: &str) -> f64 {
    let (mantissa, exp) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], text[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let decimals = mantissa.find('.').map_or(0, |i| (mantissa.len() - i - 1) as i32);
    10f64.powi(exp - decimals)
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.display().to_string(), message: e.to_string() })
}

fn syntax(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::Syntax { source_name: path.display().to_string(), line, message: message.into() }
}

/// Loads a `.map` (2D) or `.3dmap` (3D) file as a grid (origin 0, resolution 1).
pub fn load_map(path: &Path) -> Result<Grid> {
    let text = read(path)?;
    if text.starts_with("voxel") {
        parse_3dmap(&text, path)
    } else {
        parse_map(&text, path)
    }
}

/// Parses a 2D octile map. `@`, `O`, `T` and `W` are blocked; `.`, `G`, `S` are free.
pub fn parse_map(text: &str, path: &Path) -> Result<Grid> {
    let mut lines = text.lines().enumerate();
    let (mut w, mut h) = (None, None);
    for (n, line) in lines.by_ref() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("type") => {}
            Some("height") => h = it.next().and_then(|v| v.parse::<usize>().ok()),
            Some("width") => w = it.next().and_then(|v| v.parse::<usize>().ok()),
            Some("map") => break,
            Some(other) => return Err(syntax(path, n + 1, format!("unexpected header line starting with {other:?}"))),
            None => {}
        }
    }
    let (w, h) = match (w, h) {
        (Some(w), Some(h)) if w > 0 && h > 0 => (w, h),
        _ => return Err(syntax(path, 0, "missing or invalid width/height header")),
    };
    let mut g = Grid::new(2, [w, h, 1], [0.0; 3], 1.0);
    let mut y = 0;
    for (n, line) in lines {
        let row = line.trim_end_matches('\r');
        if row.is_empty() {
            continue;
        }
        if y >= h {
            return Err(syntax(path, n + 1, format!("more than height = {h} rows")));
        }
        if row.len() != w {
            return Err(syntax(path, n + 1, format!("row has {} cells, width = {w}", row.len())));
        }
        for (x, ch) in row.bytes().enumerate() {
            let blocked = match ch {
                b'.' | b'G' | b'S' => false,
                b'@' | b'O' | b'T' | b'W' => true,
                other => return Err(syntax(path, n + 1, format!("unknown terrain {:?} at column {x}", other as char))),
            };
            let i = g.index([x, y, 0]);
            g.blocked[i] = blocked;
        }
        y += 1;
    }
    if y != h {
        return Err(syntax(path, 0, format!("{y} rows, height = {h}")));
    }
    Ok(g)
}

/// Parses a 3D voxel map: `voxel X Y Z` then one blocked voxel `x y z` per line.
pub fn parse_3dmap(text: &str, path: &Path) -> Result<Grid> {
    let mut lines = text.lines().enumerate();
    let (_, head) = lines.next().ok_or_else(|| syntax(path, 1, "empty file"))?;
    let dims: Vec<usize> = head.split_whitespace().skip(1).filter_map(|v| v.parse().ok()).collect();
    if dims.len() != 3 || dims.contains(&0) {
        return Err(syntax(path, 1, format!("expected `voxel X Y Z`, got {head:?}")));
    }
    let mut g = Grid::new(3, [dims[0], dims[1], dims[2]], [0.0; 3], 1.0);
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let v: Vec<usize> = line.split_whitespace().filter_map(|t| t.parse().ok()).collect();
        if v.len() != 3 {
            return Err(syntax(path, n + 1, format!("expected `x y z`, got {line:?}")));
        }
        if v[0] >= dims[0] || v[1] >= dims[1] || v[2] >= dims[2] {
            return Err(syntax(path, n + 1, format!("voxel {v:?} outside {dims:?}")));
        }
        let i = g.index([v[0], v[1], v[2]]);
        g.blocked[i] = true;
    }
    Ok(g)
}

/// Loads a `.scen` (2D) or `.3dscen` (3D) file.
pub fn load_scenarios(path: &Path) -> Result<Vec<Problem>> {
    let text = read(path)?;
    let mut out = Vec::new();
    let three_d = path.extension().is_some_and(|e| e == "3dscen");
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("version") {
            continue;
        }
        let t: Vec<&str> = line.split_whitespace().collect();
        if three_d {
            if t.len() == 1 {
                continue; // the map name line
            }
            if t.len() < 7 {
                return Err(syntax(path, n + 1, "expected `sx sy sz gx gy gz optimal [ratio]`"));
            }
            let p =
                |i: usize| t[i].parse::<usize>().map_err(|_| syntax(path, n + 1, format!("bad integer {:?}", t[i])));
            let optimal = t[6].parse::<f64>().map_err(|_| syntax(path, n + 1, format!("bad length {:?}", t[6])))?;
            out.push(Problem {
                bucket: 0,
                start: [p(0)?, p(1)?, p(2)?],
                goal: [p(3)?, p(4)?, p(5)?],
                optimal,
                optimal_precision: printed_precision(t[6]),
            });
        } else {
            if t.len() < 9 {
                return Err(syntax(path, n + 1, "expected `bucket map w h sx sy gx gy optimal`"));
            }
            let p =
                |i: usize| t[i].parse::<usize>().map_err(|_| syntax(path, n + 1, format!("bad integer {:?}", t[i])));
            let optimal = t[8].parse::<f64>().map_err(|_| syntax(path, n + 1, format!("bad length {:?}", t[8])))?;
            out.push(Problem {
                bucket: p(0)? as u32,
                start: [p(4)?, p(5)?, 0],
                goal: [p(6)?, p(7)?, 0],
                optimal,
                optimal_precision: printed_precision(t[8]),
            });
        }
    }
    Ok(out)
}
