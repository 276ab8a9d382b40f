//! The scene file as written (SPEC section 1): serde structures mirroring the TOML tables, with
//! spans kept so that validation can name the line of every field. Nothing here is trusted yet;
//! `load.rs` turns it into a validated [`super::Scene`].

use serde::Deserialize;
use toml::Spanned;

pub(crate) type S<T> = Spanned<T>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFile {
    pub camera: Option<S<RawCamera>>,
    pub ambient: Option<S<RawAmbient>>,
    #[serde(default)]
    pub light: Vec<S<RawLight>>,
    #[serde(default)]
    pub material: Vec<S<RawMaterial>>,
    #[serde(default)]
    pub object: Vec<S<RawObject>>,
    pub render: Option<S<RawRender>>,
    #[serde(default)]
    pub segment: Vec<S<RawSegment>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCamera {
    pub eye: S<[f64; 3]>,
    pub target: S<[f64; 3]>,
    pub up: S<[f64; 3]>,
    pub fov_y_deg: Option<S<f64>>,
    pub ortho_height: Option<S<f64>>,
    pub width: S<i64>,
    pub height: S<i64>,
    pub near: Option<S<f64>>,
    pub far: Option<S<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAmbient {
    pub intensity: S<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLight {
    pub kind: S<String>,
    pub position: Option<S<[f64; 3]>>,
    pub direction: Option<S<[f64; 3]>>,
    pub intensity: S<[f64; 3]>,
    pub attenuation: Option<S<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub name: S<String>,
    pub ka: Option<S<f64>>,
    pub kd: Option<S<f64>>,
    pub ks: Option<S<f64>>,
    pub n: Option<S<f64>>,
    pub albedo: Option<S<[f64; 3]>>,
    pub specular_color: Option<S<[f64; 3]>>,
    #[serde(rename = "Ka")]
    pub ka_rgb: Option<S<[f64; 3]>>,
    #[serde(rename = "Kd")]
    pub kd_rgb: Option<S<[f64; 3]>>,
    #[serde(rename = "Ks")]
    pub ks_rgb: Option<S<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObject {
    pub triangles: Option<S<Vec<[[f64; 3]; 3]>>>,
    pub mesh: Option<S<String>>,
    pub material: Option<S<String>>,
    pub shading: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRender {
    pub shading: Option<S<String>>,
    pub visibility: Option<S<String>>,
    pub specular: Option<S<String>>,
    pub clamp: Option<S<bool>>,
    pub two_sided: Option<S<bool>>,
    pub background: Option<S<[f64; 3]>>,
    pub encoding: Option<S<String>>,
    pub samples_per_pixel: Option<S<i64>>,
    pub flat_color: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSegment {
    pub name: S<String>,
    pub a: S<[f64; 2]>,
    pub b: S<[f64; 2]>,
}
