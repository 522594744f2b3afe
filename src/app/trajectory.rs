//! Input 4, the vibration trajectory: a preset (linear, elliptical,
//! torsional) or expressions of t, with a live plot of the tine tip's path
//! over one period at the frequency and amplitude of inputs 5 and 6.

use ballast::scene::model::tamping::VibrationSpec;
use ballast::tamping::{CycleInputs, Vibration};
use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints};

use super::document::Document;

/// Points per period in the plot.
const SAMPLES: usize = 200;

/// The tip's motion over one period.
#[derive(Debug, Clone, PartialEq)]
pub struct TipPath {
    /// One period, s.
    pub period: f64,
    /// Offsets x, y, z of the tip (tine frame, x towards the sleeper): (ms, mm).
    pub offsets: [Vec<[f64; 2]>; 3],
    /// Angle about the vibration axis: (ms, mrad); zero for translations.
    pub angle: Vec<[f64; 2]>,
    /// Largest offset magnitude, m.
    pub peak_offset: f64,
    /// Largest angle magnitude, rad.
    pub peak_angle: f64,
}

/// Samples the tip path of `inputs`' vibration over one period.
pub fn tip_path(inputs: &CycleInputs) -> TipPath {
    let period = 1.0 / inputs.frequency;
    let axis = match &inputs.vibration {
        Vibration::Torsional { axis, .. } | Vibration::Angle { axis, .. } => Some(*axis),
        _ => None,
    };
    let mut path = TipPath {
        period,
        offsets: Default::default(),
        angle: Vec::with_capacity(SAMPLES + 1),
        peak_offset: 0.0,
        peak_angle: 0.0,
    };
    for k in 0..=SAMPLES {
        let t = period * k as f64 / SAMPLES as f64;
        let shake = inputs.vibration.at(t, inputs.frequency, inputs.amplitude);
        let ms = 1e3 * t;
        for (i, series) in path.offsets.iter_mut().enumerate() {
            series.push([ms, 1e3 * shake.offset[i]]);
        }
        let angle = axis.map_or(0.0, |a| shake.rotation.to_scaled_axis().dot(a));
        path.angle.push([ms, 1e3 * angle]);
        path.peak_offset = path.peak_offset.max(shake.offset.length());
        path.peak_angle = path.peak_angle.max(angle.abs());
    }
    path
}

/// The one-line summary under the plot.
pub fn summary(path: &TipPath) -> String {
    format!(
        "period {:.2} ms · peak offset {:.2} mm · peak angle {:.2} mrad",
        1e3 * path.period,
        1e3 * path.peak_offset,
        1e3 * path.peak_angle
    )
}

/// Preset kinds of the trajectory editor.
const KINDS: [&str; 4] = ["linear", "elliptical", "torsional", "expression"];

/// The trajectory editor's state: the kind and expression being typed.
pub struct TrajectoryEditor {
    kind: usize,
    expression: [String; 4],
    problem: Option<String>,
}

impl Default for TrajectoryEditor {
    fn default() -> Self {
        TrajectoryEditor {
            kind: 0,
            expression: [
                "a*sin(2*PI*f*t)".into(),
                String::new(),
                String::new(),
                String::new(),
            ],
            problem: None,
        }
    }
}

impl TrajectoryEditor {
    /// Shows the editor and the plot; returns whether the scene changed.
    pub fn show(&mut self, ui: &mut egui::Ui, doc: &mut Document) -> bool {
        let Some(spec) = doc.loaded.scene.tamping.as_ref() else {
            return false;
        };
        let current = match &spec.vibration {
            VibrationSpec::Linear { .. } => 0,
            VibrationSpec::Elliptical { .. } => 1,
            VibrationSpec::Torsional { .. } => 2,
            VibrationSpec::Expression { .. } => 3,
        };
        let mut changed = false;
        let mut kind = current;
        ui.horizontal(|ui| {
            ui.label(" 4");
            egui::ComboBox::from_label("trajectory")
                .selected_text(KINDS[kind])
                .show_ui(ui, |ui| {
                    for (i, k) in KINDS.iter().enumerate() {
                        ui.selectable_value(&mut kind, i, *k);
                    }
                });
        });
        if kind != current && kind != 3 {
            let value = match kind {
                0 => "{ kind = \"linear\" }".to_string(),
                1 => "{ kind = \"elliptical\", axes = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], amplitudes = [0.004, 0.002], phase = 1.5707963 }".to_string(),
                _ => "{ kind = \"torsional\" }".to_string(),
            };
            changed |= self.apply(doc, &value);
        }
        self.kind = kind;
        if kind == 3 {
            egui::Grid::new("trajectory expressions").show(ui, |ui| {
                for (i, name) in ["x(t), m", "y(t), m", "z(t), m", "angle(t), rad"]
                    .iter()
                    .enumerate()
                {
                    ui.label(*name);
                    ui.text_edit_singleline(&mut self.expression[i]);
                    ui.end_row();
                }
            });
            if ui.button("Apply expression").clicked() {
                let mut fields = Vec::new();
                for (i, key) in ["x", "y", "z", "angle"].iter().enumerate() {
                    let e = self.expression[i].trim();
                    if !e.is_empty() {
                        fields.push(format!("{key} = {e:?}"));
                    }
                }
                let value = format!("{{ kind = \"expression\", {} }}", fields.join(", "));
                changed |= self.apply(doc, &value);
            }
        }
        if let Some(p) = &self.problem {
            ui.colored_label(ui.visuals().error_fg_color, p);
        }
        match &doc.tamping {
            Ok(Some(built)) => {
                let path = tip_path(built.inputs());
                Plot::new("tip path")
                    .legend(Legend::default())
                    .height(150.0)
                    .x_axis_label("t, ms")
                    .show(ui, |plot| {
                        for (i, name) in ["x, mm", "y, mm", "z, mm"].iter().enumerate() {
                            plot.line(Line::new(*name, PlotPoints::from(path.offsets[i].clone())));
                        }
                        if path.peak_angle > 0.0 {
                            plot.line(Line::new(
                                "angle, mrad",
                                PlotPoints::from(path.angle.clone()),
                            ));
                        }
                    });
                ui.label(summary(&path));
            }
            Ok(None) => {}
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
        }
        changed
    }

    fn apply(&mut self, doc: &mut Document, value: &str) -> bool {
        match doc.set("tamping.vibration", value) {
            Ok(()) => {
                self.problem = None;
                true
            }
            Err(e) => {
                self.problem = Some(e);
                false
            }
        }
    }
}
