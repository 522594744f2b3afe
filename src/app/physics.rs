//! Editors of the physics: the effects switches, the materials and the
//! interactions between them. Each change goes through the scene's own
//! checks; a refused one is reported and changes nothing.

use eframe::egui;

use super::document::Document;

/// Sets `key` to `value`, reporting a refusal in `message`; whether it took.
fn apply(
    doc: &mut Document,
    message: &mut Option<Result<String, String>>,
    key: &str,
    value: &str,
) -> bool {
    match doc.set(key, value) {
        Ok(()) => true,
        Err(e) => {
            *message = Some(Err(e));
            false
        }
    }
}

/// The effects switches: what is simulated at all.
pub fn effects(
    ui: &mut egui::Ui,
    doc: &mut Document,
    message: &mut Option<Result<String, String>>,
) -> bool {
    let e = doc.loaded.scene.effects.clone();
    let mut changed = false;
    for (label, key, mut on) in [
        ("friction", "friction", e.friction),
        (
            "rolling resistance",
            "rolling_resistance",
            e.rolling_resistance,
        ),
        ("bonds", "bonds", e.bonds),
        ("viscous damping", "viscous_damping", e.viscous_damping),
    ] {
        if ui.checkbox(&mut on, label).changed() {
            changed |= apply(doc, message, &format!("effects.{key}"), &on.to_string());
        }
    }
    let mut local = e.local_damping;
    if ui
        .add(egui::Slider::new(&mut local, 0.0..=0.99).text("local damping"))
        .changed()
    {
        changed |= apply(doc, message, "effects.local_damping", &format!("{local:?}"));
    }
    changed
}

/// A number field for scene value `key` (named by `label` where the grid's
/// column header does not say what it is); whether an edit took.
fn number(
    ui: &mut egui::Ui,
    doc: &mut Document,
    message: &mut Option<Result<String, String>>,
    key: &str,
    (mut value, speed): (f64, f64),
    label: Option<egui::Id>,
) -> bool {
    let field = ui.add(egui::DragValue::new(&mut value).speed(speed));
    let field = match label {
        Some(id) => field.labelled_by(id),
        None => field,
    };
    field.changed() && apply(doc, message, key, &format!("{value:?}"))
}

/// The materials (density, Young's modulus, Poisson's ratio) and the
/// interactions (friction, restitution or damping ratios, rolling friction).
pub fn materials(
    ui: &mut egui::Ui,
    doc: &mut Document,
    message: &mut Option<Result<String, String>>,
) -> bool {
    let mut changed = false;
    let materials = doc.loaded.scene.materials.clone();
    egui::Grid::new("materials")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.label("material");
            ui.label("density, kg/m³");
            ui.label("E, Pa");
            ui.label("ν");
            ui.end_row();
            for (i, m) in materials.iter().enumerate() {
                ui.label(&m.name);
                for (key, v, speed) in [
                    ("density", m.density, 10.0),
                    ("youngs_modulus", m.youngs_modulus, 1e8),
                    ("poisson", m.poisson, 0.005),
                ] {
                    let key = format!("materials[{i}].{key}");
                    changed |= number(ui, doc, message, &key, (v, speed), None);
                }
                ui.end_row();
            }
        });
    ui.add_space(6.0);
    let interactions = doc.loaded.scene.interactions.clone();
    egui::Grid::new("interactions")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.label("between");
            ui.label("friction μ");
            ui.label("restitution e, or damping ratios β_n β_s");
            ui.label("rolling μr");
            ui.end_row();
            for (i, it) in interactions.iter().enumerate() {
                let key = |name: &str| format!("interactions[{i}].{name}");
                ui.label(format!("{} – {}", it.between[0], it.between[1]));
                let friction = (it.friction, 0.01);
                changed |= number(ui, doc, message, &key("friction"), friction, None);
                // a scene damps by restitution or by both damping ratios (never both)
                if let Some(e) = it.restitution {
                    changed |= number(ui, doc, message, &key("restitution"), (e, 0.01), None);
                } else {
                    ui.horizontal(|ui| {
                        for (label, name, ratio) in [
                            ("β_n", "damping_normal", it.damping_normal),
                            ("β_s", "damping_shear", it.damping_shear),
                        ] {
                            let label = ui.label(label).id;
                            if let Some(beta) = ratio {
                                let key = key(name);
                                changed |=
                                    number(ui, doc, message, &key, (beta, 0.01), Some(label));
                            }
                        }
                    });
                }
                let rolling = (it.rolling_friction, 0.005);
                changed |= number(ui, doc, message, &key("rolling_friction"), rolling, None);
                ui.end_row();
            }
        });
    changed
}
