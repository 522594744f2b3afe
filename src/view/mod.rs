//! What a picture of a world shows, as plain data: spheres, stones, wall
//! meshes and load-path segments with their colours, and the camera that looks at them.
//! Built from the World here; drawn by the renderer of the binary (the core
//! never sees the GPU), so the app's viewport and headless frames show the
//! same thing.

/// `Display` and `FromStr` for an enum of named choices (its `ALL` and
/// `name()`), so that the command line, scenes and menus spell them alike
/// and a wrong name is answered with the list of right ones.
macro_rules! named_choices {
    ($t:ty, $kind:literal) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::ALL
                    .into_iter()
                    .find(|c| c.name() == s)
                    .ok_or_else(|| {
                        let names: Vec<_> = Self::ALL.iter().map(|c| c.name()).collect();
                        format!(
                            concat!("no ", $kind, " '{}'; the choices are {}"),
                            s,
                            names.join(", ")
                        )
                    })
            }
        }
    };
}

pub mod camera;
pub mod colour;
pub mod frame;
pub mod stones;

pub use camera::{Camera, NamedView};

/// Sides a frame may have, pixels: below 16 nothing in it is legible, and
/// 8192 is the largest texture side GPUs and lavapipe promise.
pub const FRAME_SIDES: std::ops::RangeInclusive<u32> = 16..=8192;

/// Whether a frame of `width` × `height` pixels may be rendered.
pub fn frame_size_allowed(width: u32, height: u32) -> bool {
    FRAME_SIDES.contains(&width) && FRAME_SIDES.contains(&height)
}

/// `FRAME_SIDES` in words, for messages.
pub fn frame_sides_text() -> String {
    format!(
        "each {} to {} pixels",
        FRAME_SIDES.start(),
        FRAME_SIDES.end()
    )
}

/// How a run's headless frames look (`[output.frames]`, checked).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameStyle {
    /// The named view (fixed for the whole sequence).
    pub view: NamedView,
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// Sphere colouring.
    pub colour_by: ColourBy,
    /// Load-path threshold share, when shown.
    pub chains: Option<f64>,
    /// Clumps as stones or as members.
    pub clumps: ClumpLook,
}
pub use colour::ColourBy;
pub use frame::{
    default_particle_scale, mesh_triangles, Cut, Frame, FrameError, FrameOptions, Legend,
    MeshVertex, SegmentInstance, SphereInstance, CHAIN_PARTICLE_SCALE,
};
pub use stones::{ClumpLook, StoneBatch, StoneInstance, Stones};
