//! The example scenes and the files they use, embedded in the binary so that
//! `ballast run --example NAME` works from any folder.

/// Folder of the embedded scenes, relative to `assets/`.
pub const SCENE_DIR: &str = "scenes";

macro_rules! asset {
    ($path:literal) => {
        (
            $path,
            include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/", $path)).as_slice(),
        )
    };
}

/// Every embedded file, by its path under `assets/`.
const ASSETS: &[(&str, &[u8])] = &[
    asset!("scenes/drop.toml"),
    asset!("scenes/settle_box.toml"),
    asset!("scenes/pour_on_mesh.toml"),
    asset!("scenes/stones_drop.toml"),
    asset!("scenes/assorted_stones.toml"),
    asset!("meshes/ridge.stl"),
    asset!("stones/s01.stl"),
    asset!("stones/s02.stl"),
    asset!("stones/s03.stl"),
    asset!("stones/s04.stl"),
    asset!("stones/s05.stl"),
    asset!("stones/s06.stl"),
    asset!("stones/s07.stl"),
    asset!("stones/s08.stl"),
    asset!("stones/s09.stl"),
    asset!("stones/s10.stl"),
    asset!("stones/s11.stl"),
    asset!("stones/s12.stl"),
    asset!("stones/s13.stl"),
    asset!("stones/s14.stl"),
    asset!("stones/s15.stl"),
    asset!("stones/s16.stl"),
    asset!("stones/s17.stl"),
    asset!("stones/s19.stl"),
];

/// The example the program runs when given no arguments.
pub const DEFAULT: &str = "settle_box";

/// Names of the example scenes.
pub fn names() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().filter_map(|(path, _)| {
        path.strip_prefix("scenes/")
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
