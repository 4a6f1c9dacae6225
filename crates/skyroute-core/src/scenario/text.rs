//! Reading scenario text: TOML errors with their line, and the nesting limit checked
//! before the parser recurses.

use crate::error::{Error, Result};

/// Maps a toml error to [`Error`], with a 1-based line where the error has a span.
/// An unknown field becomes [`Error::UnknownKey`] naming the key and its table.
pub(super) fn toml_error(e: toml::de::Error, text: &str, source_name: &str) -> Error {
    let line =
        e.span().map_or(0, |s| text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&c| c == b'\n').count() + 1);
    let message = e.message().to_string();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some(end) = rest.find('`') {
            // The table is the last `[header]` at or above the offending line.
            let section = text
                .lines()
                .take(line.max(1))
                .filter_map(|l| l.trim().strip_prefix('[').and_then(|h| h.split(']').next()))
                .last()
                .map_or(String::new(), |h| h.trim_matches(|c| c == '[' || c == ' ').to_string());
            return Error::UnknownKey { section, key: rest[..end].to_string(), line };
        }
    }
    Error::Syntax { source_name: source_name.into(), line, message }
}

/// The deepest nesting of arrays and inline tables a scenario may have: the format needs
/// 3 (`vertices = [[x, y], ...]`); the parser recurses per level, so a hostile file of
/// 100,000 brackets would overflow the stack (an abort, not an error).
pub const MAX_NESTING: usize = 64;

/// Fails with [`Error::Syntax`] (with the line) when arrays or inline tables nest deeper
/// than [`MAX_NESTING`]. Skips strings and comments; a table header's brackets count
/// as one level.
pub(super) fn check_nesting(text: &str, source_name: &str) -> Result<()> {
    let b = text.as_bytes();
    let (mut depth, mut line, mut i) = (0usize, 1usize, 0usize);
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            q @ (b'"' | b'\'') => {
                let triple = b.len() >= i + 3 && b[i + 1] == q && b[i + 2] == q;
                let step = if triple { 3 } else { 1 };
                i += step;
                while i < b.len() {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    if q == b'"' && b[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if b[i] == q && (!triple || (b.len() >= i + 3 && b[i + 1] == q && b[i + 2] == q)) {
                        i += step;
                        break;
                    }
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Error::Syntax {
                        source_name: source_name.into(),
                        line,
                        message: format!("arrays or tables nested deeper than {MAX_NESTING} levels"),
                    });
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}
