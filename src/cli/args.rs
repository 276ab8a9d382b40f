//! Argument value parsers shared by the subcommands.

use glam::{DVec2, DVec3};

/// `X,Y,Z` as three finite numbers.
pub(crate) fn vec3(s: &str) -> Result<DVec3, String> {
    let v = numbers(s)?;
    match v[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("expected X,Y,Z (three numbers), got \"{s}\"")),
    }
}

/// `X,Y` as two finite numbers.
pub(crate) fn vec2(s: &str) -> Result<DVec2, String> {
    let v = numbers(s)?;
    match v[..] {
        [x, y] => Ok(DVec2::new(x, y)),
        _ => Err(format!("expected X,Y (two numbers), got \"{s}\"")),
    }
}

fn numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|p| match p.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!("\"{}\" is not a finite number", p.trim())),
        })
        .collect()
}
