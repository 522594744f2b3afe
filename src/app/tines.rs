//! Tine design: import a tine STL (a bad file shows why and changes
//! nothing), scale and place the tines, export the placed set, or build a
//! new tine from its six dimensions into `tines/`.

use std::path::{Path, PathBuf};

use ballast::dem::WallShape;
use ballast::tamping::tine::TineDesign;
use eframe::egui;

use super::document::Document;

/// Colour of previewed tines and sleeper (sRGB): safety orange.
const PREVIEW: [f32; 4] = [0.95, 0.45, 0.1, 1.0];

/// The tine panel's state.
pub struct TineEditor {
    /// The last message: Ok(what happened) or Err(why nothing did).
    pub message: Option<Result<String, String>>,
    /// Whether the viewport shows the tines and sleeper where the scene puts them.
    pub preview: bool,
    name: String,
    design: TineDesign,
    folder: PathBuf,
}

impl Default for TineEditor {
    fn default() -> Self {
        TineEditor {
            message: None,
            preview: false,
            name: "my_tine".into(),
            design: ballast::tamping::tine::standard()[0].1,
            folder: PathBuf::from("tines"),
        }
    }
}

/// Uses the STL at `path` for the tines of `doc`, or says why it cannot.
pub fn import(doc: &mut Document, path: &Path) -> Result<String, String> {
    let absolute =
        std::path::absolute(path).map_err(|e| format!("cannot resolve {}: {e}", path.display()))?;
    let text = absolute.to_string_lossy().into_owned();
    doc.set("tamping.tines.stl", &format!("{text:?}"))
        .map_err(|e| format!("{} was not imported: {e}", path.display()))?;
    Ok(format!("tines now from {}", path.display()))
}

/// The tines and the sleeper of `doc` at their start poses, as triangles
/// to draw over the viewport (none when the scene has no tamping).
pub fn preview(doc: &Document) -> Vec<ballast::view::MeshVertex> {
    let Ok(Some(built)) = &doc.tamping else {
        return Vec::new();
    };
    std::iter::once(&built.sleeper)
        .chain(&built.tines)
        .flat_map(|w| ballast::view::mesh_triangles(w, PREVIEW))
        .collect()
}

/// Writes the placed tines of `doc` (every tine at its start pose) as one
/// binary STL in millimetres.
pub fn export(doc: &Document, path: &Path) -> Result<String, String> {
    let built = doc
        .tamping
        .as_ref()
        .map_err(Clone::clone)?
        .as_ref()
        .ok_or("the scene has no tines")?;
    let mut soup = Vec::new();
    for wall in &built.tines {
        if let WallShape::Mesh(m) = &wall.shape {
            soup.extend((0..m.triangles.len()).map(|t| m.corners(t)));
        }
    }
    std::fs::write(path, ballast::io::stl::soup_bytes(&soup, 1e3))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(format!(
        "{} tines written to {}",
        built.tines.len(),
        path.display()
    ))
}

/// Writes `design` as `folder/name.stl` and uses it for the tines of `doc`.
pub fn build(
    doc: &mut Document,
    folder: &Path,
    name: &str,
    design: &TineDesign,
) -> Result<String, String> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(format!(
            "'{name}': a tine name is letters, digits, _ and - only"
        ));
    }
    design.check()?;
    std::fs::create_dir_all(folder)
        .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    let path = folder.join(format!("{name}.stl"));
    std::fs::write(&path, design.stl_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    import(doc, &path).map(|_| format!("{} written and in use", path.display()))
}

impl TineEditor {
    /// Shows the panel; returns whether the scene changed.
    pub fn show(&mut self, ui: &mut egui::Ui, doc: &mut Document) -> bool {
        let Some(spec) = doc.loaded.scene.tamping.clone() else {
            ui.label("This scene has no tines.");
            return false;
        };
        let mut changed = false;
        ui.label(format!(
            " 2  tines: {} ({} pairs)",
            spec.tines.stl,
            spec.tines.pairs.len()
        ));
        ui.checkbox(
            &mut self.preview,
            "preview tines and sleeper in the viewport",
        );
        ui.horizontal(|ui| {
            if ui.button("Import STL…").clicked() {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("STL", &["stl"])
                    .pick_file()
                {
                    self.message = Some(import(doc, &path));
                    changed |= matches!(self.message, Some(Ok(_)));
                }
            }
            if ui.button("Export placed tines…").clicked() {
                if let Some(path) = rfd::FileDialog::new()
                    .add_filter("STL", &["stl"])
                    .set_file_name("tines.stl")
                    .save_file()
                {
                    self.message = Some(export(doc, &path));
                }
            }
        });
        egui::Grid::new("tine placement")
            .num_columns(3)
            .show(ui, |ui| {
                let mut edit = |ui: &mut egui::Ui,
                                label: &str,
                                key: &str,
                                value: f64,
                                speed: f64,
                                unit: &str| {
                    ui.label(label);
                    let mut v = value;
                    if ui
                        .add(egui::DragValue::new(&mut v).speed(speed).max_decimals(6))
                        .changed()
                    {
                        let r = doc.set(&format!("tamping.tines.{key}"), &format!("{v:?}"));
                        changed |= r.is_ok();
                        self.message = Some(r.map(|()| format!("{label} {v} {unit}")));
                    }
                    ui.label(unit);
                    ui.end_row();
                };
                edit(
                    ui,
                    "STL scale",
                    "scale",
                    spec.tines.scale,
                    1e-5,
                    "m per unit",
                );
                edit(ui, "opening", "opening", spec.tines.opening, 1e-3, "m");
                edit(
                    ui,
                    "tilt",
                    "tilt",
                    spec.tines.tilt,
                    0.5,
                    "° (top towards the sleeper)",
                );
            });
        ui.collapsing("Tine builder", |ui| {
            egui::Grid::new("tine builder")
                .num_columns(3)
                .show(ui, |ui| {
                    let d = &mut self.design;
                    for (label, value, unit) in [
                        ("blade width", &mut d.blade_width, "m"),
                        ("blade height", &mut d.blade_height, "m"),
                        ("thickness", &mut d.thickness, "m"),
                        ("plate slant", &mut d.slant, "°"),
                        ("shaft length", &mut d.shaft_length, "m"),
                        ("shaft section", &mut d.shaft_section, "m"),
                    ] {
                        ui.label(label);
                        ui.add(egui::DragValue::new(value).speed(1e-3).max_decimals(4));
                        ui.label(unit);
                        ui.end_row();
                    }
                    ui.label("name");
                    ui.text_edit_singleline(&mut self.name);
                    ui.end_row();
                });
            if ui
                .button(format!(
                    "Write {}/{}.stl and use it",
                    self.folder.display(),
                    self.name
                ))
                .clicked()
            {
                self.message = Some(build(doc, &self.folder, &self.name, &self.design));
                changed |= matches!(self.message, Some(Ok(_)));
            }
        });
        super::show_message(ui, &self.message);
        changed
    }
}
