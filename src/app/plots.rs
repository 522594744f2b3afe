//! Live plots against simulated time, with a marker where each stage and
//! tamping phase begins: the measurement spheres' solid fraction and
//! coordination, each tine's force, the sleeper's height, the contacts.

use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use super::sim::Snapshot;

/// Plot groups, each a tab: (tab name, what a series name holds).
const GROUPS: [(&str, &str); 5] = [
    ("solid fraction", "solid fraction"),
    ("coordination", "coordination"),
    ("tine force", "tine"),
    ("sleeper", "sleeper"),
    ("contacts", "contacts"),
];

/// Which group is shown.
#[derive(Default)]
pub struct Plots {
    group: usize,
}

impl Plots {
    /// Shows the tabs and the chosen group's plot.
    pub fn show(&mut self, ui: &mut egui::Ui, snapshot: &Snapshot) {
        ui.horizontal(|ui| {
            for (i, (name, _)) in GROUPS.iter().enumerate() {
                ui.selectable_value(&mut self.group, i, *name);
            }
        });
        let key = GROUPS[self.group].1;
        Plot::new("live plot")
            .legend(Legend::default())
            .x_axis_label("t, s")
            .show(ui, |plot| {
                for s in snapshot.series.iter().filter(|s| s.name.contains(key)) {
                    plot.line(Line::new(
                        s.name.clone(),
                        PlotPoints::from(s.points.clone()),
                    ));
                }
                for (t, label) in &snapshot.markers {
                    plot.vline(VLine::new(label.clone(), *t));
                }
            });
    }
}
