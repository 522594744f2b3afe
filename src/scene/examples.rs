//! The example scenes and the files they use, embedded in the binary so that
//! `ballast run --example NAME` works from any folder.

/// Folder of the embedded scenes, relative to the repository root.
pub const SCENE_DIR: &str = "assets/scenes";

macro_rules! asset {
    ($path:literal) => {
        (
            $path,
            include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/", $path)).as_slice(),
        )
    };
}

/// Every embedded file, by its path in the repository.
const ASSETS: &[(&str, &[u8])] = &[
    asset!("assets/scenes/drop.toml"),
    asset!("assets/scenes/settle_box.toml"),
    asset!("assets/scenes/pour_on_mesh.toml"),
    asset!("assets/scenes/stones_drop.toml"),
    asset!("assets/scenes/assorted_stones.toml"),
    asset!("assets/scenes/tamp_bed.toml"),
    asset!("assets/scenes/half_track_small.toml"),
    asset!("assets/scenes/half_track_stones.toml"),
    asset!("assets/meshes/ridge.stl"),
    asset!("assets/stones/s01.stl"),
    asset!("assets/stones/s02.stl"),
    asset!("assets/stones/s03.stl"),
    asset!("assets/stones/s04.stl"),
    asset!("assets/stones/s05.stl"),
    asset!("assets/stones/s06.stl"),
    asset!("assets/stones/s07.stl"),
    asset!("assets/stones/s08.stl"),
    asset!("assets/stones/s09.stl"),
    asset!("assets/stones/s10.stl"),
    asset!("assets/stones/s11.stl"),
    asset!("assets/stones/s12.stl"),
    asset!("assets/stones/s13.stl"),
    asset!("assets/stones/s14.stl"),
    asset!("assets/stones/s15.stl"),
    asset!("assets/stones/s16.stl"),
    asset!("assets/stones/s17.stl"),
    asset!("assets/stones/s19.stl"),
    asset!("tines/flat.stl"),
    asset!("tines/wide.stl"),
    asset!("tines/slanted.stl"),
];

/// The example the program runs when given no arguments: the reduced
/// half-track tamping scene, in the app or headless.
pub const DEFAULT: &str = "half_track_small";

/// Names of the example scenes.
pub fn names() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().filter_map(|(path, _)| {
        path.strip_prefix("assets/scenes/")
            .and_then(|p| p.strip_suffix(".toml"))
    })
}

/// Text of the example scene `name`.
pub fn scene_text(name: &str) -> Option<&'static str> {
    asset(&format!("{SCENE_DIR}/{name}.toml")).and_then(|b| std::str::from_utf8(b).ok())
}

/// Bytes of an embedded file.
pub fn asset(path: &str) -> Option<&'static [u8]> {
    ASSETS.iter().find(|(p, _)| *p == path).map(|(_, b)| *b)
}
