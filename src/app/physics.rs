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

/// The materials (density, Young's modulus, Poisson's ratio) and the
/// interactions (friction, restitution, rolling friction).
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
                for (key, mut v, speed) in [
                    ("density", m.density, 10.0),
                    ("youngs_modulus", m.youngs_modulus, 1e8),
                    ("poisson", m.poisson, 0.005),
                ] {
                    if ui.add(egui::DragValue::new(&mut v).speed(speed)).changed() {
                        changed |= apply(
                            doc,
                            message,
                            &format!("materials[{i}].{key}"),
                            &format!("{v:?}"),
                        );
                    }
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
            ui.label("restitution e");
            ui.label("rolling μr");
            ui.end_row();
            for (i, it) in interactions.iter().enumerate() {
                ui.label(format!("{} – {}", it.between[0], it.between[1]));
                let mut mu = it.friction;
                if ui.add(egui::DragValue::new(&mut mu).speed(0.01)).changed() {
                    changed |= apply(
                        doc,
                        message,
                        &format!("interactions[{i}].friction"),
                        &format!("{mu:?}"),
                    );
                }
                match it.restitution {
                    Some(mut e) => {
                        if ui.add(egui::DragValue::new(&mut e).speed(0.01)).changed() {
                            changed |= apply(
                                doc,
                                message,
                                &format!("interactions[{i}].restitution"),
                                &format!("{e:?}"),
                            );
                        }
                    }
                    None => {
                        ui.label("(damping ratio)");
                    }
                }
                let mut mu_r = it.rolling_friction;
                if ui
                    .add(egui::DragValue::new(&mut mu_r).speed(0.005))
                    .changed()
                {
                    changed |= apply(
                        doc,
                        message,
                        &format!("interactions[{i}].rolling_friction"),
                        &format!("{mu_r:?}"),
                    );
                }
                ui.end_row();
            }
        });
    changed
}
