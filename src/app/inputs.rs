//! The editor of the 13 tamping inputs (`TAMPING.md`), each with its unit;
//! a value the scene refuses shows the scene's own message and changes
//! nothing.

use ballast::scene::model::tamping::{SqueezeSpec, TampingSpec};
use eframe::egui;

use super::document::Document;

/// One numeric input: its number, label, key under `tamping.`, unit and
/// the drag speed that suits its size.
struct Numeric {
    number: u8,
    label: &'static str,
    key: &'static str,
    unit: &'static str,
    speed: f64,
    read: fn(&TampingSpec) -> f64,
}

/// The numeric inputs in the order of `TAMPING.md` (2, 3 and 4, the tines,
/// the squeeze motion and the trajectory, have editors of their own).
const NUMERIC: [Numeric; 10] = [
    Numeric {
        number: 1,
        label: "sleeper lift",
        key: "lift",
        unit: "m",
        speed: 1e-3,
        read: |t| t.lift,
    },
    Numeric {
        number: 5,
        label: "vibration frequency",
        key: "frequency",
        unit: "Hz",
        speed: 0.5,
        read: |t| t.frequency,
    },
    Numeric {
        number: 6,
        label: "vibration amplitude",
        key: "amplitude",
        unit: "m or rad",
        speed: 1e-4,
        read: |t| t.amplitude,
    },
    Numeric {
        number: 7,
        label: "insertion velocity",
        key: "insertion_velocity",
        unit: "m/s",
        speed: 0.01,
        read: |t| t.insertion_velocity,
    },
    Numeric {
        number: 8,
        label: "insertion depth",
        key: "insertion_depth",
        unit: "m",
        speed: 1e-3,
        read: |t| t.insertion_depth,
    },
    Numeric {
        number: 9,
        label: "squeeze force",
        key: "squeeze_force",
        unit: "N",
        speed: 50.0,
        read: |t| t.squeeze_force,
    },
    Numeric {
        number: 10,
        label: "squeezing limit",
        key: "squeeze_limit",
        unit: "m",
        speed: 1e-3,
        read: |t| t.squeeze_limit.unwrap_or(t.sleeper.size[0]),
    },
    Numeric {
        number: 11,
        label: "hold time",
        key: "hold_time",
        unit: "s",
        speed: 0.01,
        read: |t| t.hold_time,
    },
    Numeric {
        number: 12,
        label: "release velocity",
        key: "release_velocity",
        unit: "m/s",
        speed: 0.01,
        read: |t| t.release_velocity,
    },
    Numeric {
        number: 13,
        label: "withdrawal velocity",
        key: "withdrawal_velocity",
        unit: "m/s",
        speed: 0.01,
        read: |t| t.withdrawal_velocity,
    },
];

/// What the editor remembers between frames: the last refusal per key.
#[derive(Default)]
pub struct InputsEditor {
    problem: Option<(String, String)>,
}

impl InputsEditor {
    /// Shows the inputs of `doc`; returns whether the scene changed.
    pub fn show(&mut self, ui: &mut egui::Ui, doc: &mut Document) -> bool {
        let Some(spec) = doc.loaded.scene.tamping.clone() else {
            ui.label("This scene has no [tamping] table.");
            return false;
        };
        let mut changed = false;
        egui::Grid::new("tamping inputs")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                for n in &NUMERIC {
                    ui.label(format!("{:>2}", n.number));
                    let label = ui.label(n.label);
                    let mut value = (n.read)(&spec);
                    let response = ui
                        .add(
                            egui::DragValue::new(&mut value)
                                .speed(n.speed)
                                .max_decimals(6),
                        )
                        .labelled_by(label.id);
                    ui.label(n.unit);
                    ui.end_row();
                    if response.changed() {
                        changed |= self.apply(doc, n.key, &format!("{value:?}"));
                    }
                    self.show_problem(ui, n.key);
                }
                ui.label(" 3");
                ui.label("squeeze motion");
                let mut pivot = matches!(spec.squeeze, SqueezeSpec::Pivot { .. });
                let height = match spec.squeeze {
                    SqueezeSpec::Pivot { pivot_height } => pivot_height,
                    SqueezeSpec::Parallel => 0.5,
                };
                ui.horizontal(|ui| {
                    let before = pivot;
                    ui.radio_value(&mut pivot, false, "parallel");
                    ui.radio_value(&mut pivot, true, "about a pivot");
                    let mut h = height;
                    let drag = pivot
                        && ui
                            .add(egui::DragValue::new(&mut h).speed(0.01).prefix("height "))
                            .changed();
                    if pivot != before || drag {
                        let value = if pivot {
                            format!("{{ kind = \"pivot\", pivot_height = {h:?} }}")
                        } else {
                            "{ kind = \"parallel\" }".to_string()
                        };
                        changed |= self.apply(doc, "squeeze", &value);
                    }
                });
                ui.label("m");
                ui.end_row();
                self.show_problem(ui, "squeeze");
            });
        changed
    }

    /// Sets `tamping.KEY` and remembers a refusal.
    fn apply(&mut self, doc: &mut Document, key: &str, value: &str) -> bool {
        match doc.set(&format!("tamping.{key}"), value) {
            Ok(()) => {
                self.problem = None;
                true
            }
            Err(message) => {
                self.problem = Some((key.to_string(), message));
                false
            }
        }
    }

    /// The last refusal, under the input it concerns.
    fn show_problem(&self, ui: &mut egui::Ui, key: &str) {
        if let Some((k, message)) = &self.problem {
            if k == key {
                ui.colored_label(ui.visuals().error_fg_color, message);
                ui.end_row();
            }
        }
    }

    /// The refusal shown now, if any.
    #[cfg(test)]
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_ref().map(|(_, m)| m.as_str())
    }
}
