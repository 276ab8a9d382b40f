//! The mistake catalogue (docs/mistakes.md): named deviations from the correct model that the
//! reference can be asked to commit on purpose, so the grader can render a mistake and match a
//! student's image or numbers against it.
//!
//! Each deviation is applied where the mistake is made: illumination-level ones in
//! [`super::illumination`], geometry/shading/raster-level ones in the renderer, image-level ones
//! (`y_flipped`, `srgb_*`) on the finished image.

use std::fmt;
use std::str::FromStr;

macro_rules! deviations {
    ($($variant:ident => $id:literal: $doc:literal,)*) => {
        /// One entry of the mistake catalogue.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum Deviation {
            $(#[doc = $doc] $variant,)*
        }

        impl Deviation {
            /// Every deviation, in catalogue order.
            pub const ALL: &'static [Deviation] = &[$(Deviation::$variant,)*];

            /// The diagnosis ID of docs/mistakes.md.
            pub fn id(self) -> &'static str {
                match self { $(Deviation::$variant => $id,)* }
            }

            /// One sentence for people: what the mistake is.
            pub fn explanation(self) -> &'static str {
                match self { $(Deviation::$variant => $doc,)* }
            }
        }

        impl FromStr for Deviation {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($id => Ok(Deviation::$variant),)*
                    _ => Err(format!("unknown mistake id \"{s}\"")),
                }
            }
        }
    };
}

deviations! {
    LvInsteadOfRv => "lv_instead_of_rv": "The specular term uses L.V instead of R.V (the tutorial's slip).",
    BlinnInsteadOfPhong => "blinn_instead_of_phong": "The specular term uses Blinn's N.H where the scene asks for Phong's R.V.",
    PhongInsteadOfBlinn => "phong_instead_of_blinn": "The specular term uses Phong's R.V where the scene asks for Blinn's N.H.",
    UnnormalizedNormals => "unnormalized_normals": "Phong shading without renormalizing the interpolated normal.",
    NoDiffuseClamp => "no_diffuse_clamp": "N.L is not clamped at 0, so surfaces facing away from a light are darkened.",
    SpecularNotGated => "specular_not_gated": "The specular term is added even where N.L <= 0 (the light is behind the surface).",
    LightVectorReversed => "light_vector_reversed": "The light vector points from the light to the surface (L = P - light).",
    ViewFromOrigin => "view_from_origin": "The view vector points toward the world origin instead of the eye.",
    FlippedNormals => "flipped_normals": "Face normals come from the opposite cross-product order.",
    YFlipped => "y_flipped": "Image rows are upside down.",
    SrgbMissing => "srgb_missing": "The sRGB output encoding was not applied.",
    SrgbTwice => "srgb_twice": "The sRGB output encoding was applied twice.",
    ShadingFlat => "shading_flat": "Flat shading was used instead of the scene's shading mode.",
    ShadingGouraud => "shading_gouraud": "Gouraud shading was used instead of the scene's shading mode.",
    ShadingPhong => "shading_phong": "Phong shading was used instead of the scene's shading mode.",
    AffineInterpolation => "affine_interpolation": "Attributes are interpolated in screen space, not perspective-correctly.",
    MissingAmbient => "missing_ambient": "The ambient term is left out.",
    MissingDiffuse => "missing_diffuse": "The diffuse term is left out.",
    MissingSpecular => "missing_specular": "The specular term is left out.",
    AmbientPerLight => "ambient_per_light": "The ambient term is added once per light instead of once.",
    NoClamp => "no_clamp": "Results are not clamped to [0, 1].",
    PixelCornerSampling => "pixel_corner_sampling": "Pixels are sampled at their corners instead of their centres.",
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

/// A set of deviations (empty = the correct model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Deviations(u32);

impl Deviations {
    pub const NONE: Deviations = Deviations(0);

    pub fn with(self, d: Deviation) -> Self {
        Deviations(self.0 | 1 << d as u8)
    }

    pub fn has(self, d: Deviation) -> bool {
        self.0 & (1 << d as u8) != 0
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub fn iter(self) -> impl Iterator<Item = Deviation> {
        Deviation::ALL.iter().copied().filter(move |d| self.has(*d))
    }
}

impl From<Deviation> for Deviations {
    fn from(d: Deviation) -> Self {
        Deviations::NONE.with(d)
    }
}

impl FromIterator<Deviation> for Deviations {
    fn from_iter<I: IntoIterator<Item = Deviation>>(it: I) -> Self {
        it.into_iter().fold(Deviations::NONE, Deviations::with)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_fit_the_set() {
        assert!(Deviation::ALL.len() <= 32);
        for &d in Deviation::ALL {
            assert_eq!(d.id().parse::<Deviation>(), Ok(d));
            assert!(Deviations::from(d).has(d));
            assert_eq!(Deviations::from(d).iter().collect::<Vec<_>>(), vec![d]);
        }
    }
}
