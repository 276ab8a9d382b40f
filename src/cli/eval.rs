//! `phong-oracle eval SCENE --point X,Y,Z [--normal X,Y,Z] [--json]`.

use super::{Outcome, args};
use anyhow::{Context, bail};
use glam::DVec3;
use phong_oracle::reference::{Deviations, Lighting, point};
use phong_oracle::scene;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The scene file (TOML).
    scene: PathBuf,
    /// The surface point, world coordinates.
    #[arg(long, value_parser = args::vec3, allow_hyphen_values = true)]
    point: DVec3,
    /// The surface normal (normalised here). Without it the point must lie on a triangle of the
    /// scene (within 8.7e-4, three-decimal input) and that triangle's shading normal is used.
    #[arg(long, value_parser = args::vec3, allow_hyphen_values = true)]
    normal: Option<DVec3>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: Args) -> anyhow::Result<Outcome> {
    let scene = scene::load_scene(&a.scene)?;
    let (normal, material, on) = match a.normal {
        Some(n) => {
            let Some(n) = n.try_normalize() else {
                bail!("--normal must be a non-zero vector")
            };
            // The material: the triangle under the point if there is one, else the only material.
            let m = match point::surface_at(&scene, a.point) {
                Ok(s) => scene.triangles[s.triangle].material,
                Err(_) if scene.materials.len() == 1 => 0,
                Err(_) => bail!(
                    "{}: the point is on no triangle and the scene has {} materials: cannot tell which to use",
                    a.scene.display(),
                    scene.materials.len()
                ),
            };
            (n, m, None)
        }
        None => {
            let s = point::surface_at(&scene, a.point).map_err(|nearest| {
                let near = nearest.map_or("the scene has no triangles".to_string(), |d| {
                    format!("the nearest is {d:.3e} away")
                });
                anyhow::anyhow!(
                    "{}: point {} lies on no triangle (within {:.2e}; {near}); give --normal",
                    a.scene.display(),
                    fmt3(a.point),
                    point::ON_SURFACE_TOL
                )
            })?;
            (s.normal, scene.triangles[s.triangle].material, Some(s))
        }
    };
    let lighting = Lighting::new(&scene, Deviations::NONE);
    let b = lighting.breakdown(a.point, normal, &scene.materials[material]);
    if a.json {
        let lights: Vec<_> = b
            .lights
            .iter()
            .map(|t| serde_json::json!({"diffuse": t.diffuse.to_array(), "specular": t.specular.to_array()}))
            .collect();
        let out = serde_json::json!({
            "point": a.point.to_array(),
            "normal": b.normal.to_array(),
            "material": scene.materials[material].name,
            "triangle": on.map(|s| s.triangle),
            "ambient": b.ambient.to_array(),
            "lights": lights,
            "total": b.total.to_array(),
        });
        println!("{}", serde_json::to_string_pretty(&out).context("JSON")?);
        return Ok(Outcome::Pass);
    }
    println!("point    {}", fmt3(a.point));
    match on {
        Some(s) => {
            let t = &scene.triangles[s.triangle];
            println!(
                "normal   {}  ({:?} shading normal of triangle {} of object {})",
                fmt3(b.normal),
                t.shading,
                s.triangle,
                t.object
            );
        }
        None => println!("normal   {}  (given)", fmt3(b.normal)),
    }
    println!("material {}", scene.materials[material].name);
    println!();
    println!("{:<22}{:>12}{:>12}{:>12}", "term", "R", "G", "B");
    let row = |name: &str, v: DVec3| println!("{name:<22}{:>12.6}{:>12.6}{:>12.6}", v.x, v.y, v.z);
    row("ambient", b.ambient);
    for (i, t) in b.lights.iter().enumerate() {
        row(&format!("light {i} diffuse"), t.diffuse);
        row(&format!("light {i} specular"), t.specular);
    }
    let clamp = if lighting.model.clamp {
        "total (clamped)"
    } else {
        "total"
    };
    row(clamp, b.total);
    Ok(Outcome::Pass)
}

fn fmt3(v: DVec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}
