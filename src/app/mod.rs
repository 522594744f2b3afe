//! The desktop app: the scene's simulation on a background thread, the
//! viewport, editors for the tamping inputs, the trajectory and the tines,
//! live plots and a status bar. Same core and renderer as the command line.

mod document;
mod inputs;
mod physics;
mod plots;
mod recent;
mod record;
mod sim;
mod tines;
mod trajectory;
mod viewport;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ballast::run::estimate::{duration, wall_time, Estimate};
use ballast::run::RunOptions;
use ballast::scene::SceneSource;
use ballast::view::{default_particle_scale, ClumpLook, ColourBy, Cut, NamedView};
use eframe::egui;
use glam::DVec3;

use document::Document;
use sim::{Simulation, Snapshot, ViewChoice};

/// Whether a window can be opened here (an X11 or Wayland display).
pub fn has_display() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|d| !d.is_empty()))
}

/// Opens the app on the scene or checkpoint at `path`, or on the embedded
/// default example.
pub fn run(path: Option<PathBuf>) -> ExitCode {
    let doc = match &path {
        Some(p) => Document::open_any(p),
        None => SceneSource::example(ballast::scene::examples::DEFAULT)
            .map_err(|e| e.to_string())
            .and_then(|source| Document::open(source, None)),
    };
    let doc = match doc {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Ballast")
            .with_inner_size([1400.0, 900.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    match eframe::run_native(
        "Ballast",
        options,
        Box::new(|cc| Ok(Box::new(BallastApp::new(cc, doc)))),
    ) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: the app could not start: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A question the app waits on before it discards unsaved changes.
enum Pending {
    Open(PathBuf),
    Quit,
}

/// The display settings of the viewport panel.
struct Display {
    colour_by: ColourBy,
    clumps: ClumpLook,
    chains: bool,
    threshold: f64,
    cut: bool,
    cut_axis: usize,
    cut_at: f64,
    cut_flip: bool,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            colour_by: ColourBy::Material,
            clumps: ClumpLook::Stones,
            chains: false,
            threshold: 0.1,
            cut: false,
            cut_axis: 0,
            cut_at: 0.0,
            cut_flip: false,
        }
    }
}

impl Display {
    fn choice(&self) -> ViewChoice {
        let axis = [DVec3::X, DVec3::Y, DVec3::Z][self.cut_axis];
        ViewChoice {
            colour_by: self.colour_by,
            chains: self.chains.then_some(self.threshold),
            particle_scale: default_particle_scale(self.chains),
            clumps: self.clumps,
            cut: self.cut.then(|| Cut {
                point: axis * self.cut_at,
                normal: if self.cut_flip { -axis } else { axis },
            }),
        }
    }
}

/// The app.
pub struct BallastApp {
    doc: Document,
    sim: Option<Simulation>,
    /// Output folder of this session's runs.
    out: PathBuf,
    snapshot: Snapshot,
    viewport: Option<viewport::Viewport>,
    display: Display,
    inputs: inputs::InputsEditor,
    trajectory: trajectory::TrajectoryEditor,
    tines: tines::TineEditor,
    plots: plots::Plots,
    recording: Option<record::Recording>,
    record_every: u64,
    step_n: u64,
    max_rate: f64,
    /// What happened last (the status bar's message), Err for a problem.
    message: Option<Result<String, String>>,
    recent: Vec<PathBuf>,
    pending: Option<Pending>,
    /// The scene changed since the run started.
    stale: bool,
    /// When the last UI frame began, and the intervals between the last ones.
    frame_clock: Option<std::time::Instant>,
    frame_intervals: std::collections::VecDeque<f64>,
    /// The tines and sleeper as the scene places them, drawn over the
    /// viewport while previewing (rebuilt when the scene changes).
    preview: Option<Vec<ballast::view::MeshVertex>>,
}

/// UI frames the frame-time median is taken over.
const FRAME_WINDOW: usize = 60;

impl BallastApp {
    /// The app on `doc`, its run started and paused, writing into a new
    /// session folder under the scene's output folder.
    pub fn new(cc: &eframe::CreationContext<'_>, doc: Document) -> Self {
        let out = session_folder(&doc);
        BallastApp::writing_to(cc, doc, out)
    }

    /// The app on `doc`, its runs writing into `out`.
    pub fn writing_to(cc: &eframe::CreationContext<'_>, doc: Document, out: PathBuf) -> Self {
        let mut app = BallastApp {
            out,
            doc,
            sim: None,
            snapshot: Snapshot::default(),
            viewport: cc.wgpu_render_state.as_ref().map(viewport::Viewport::new),
            display: Display::default(),
            inputs: Default::default(),
            trajectory: Default::default(),
            tines: Default::default(),
            plots: Default::default(),
            recording: None,
            record_every: 100,
            step_n: 100,
            max_rate: 0.0,
            message: None,
            recent: recent::load(),
            pending: None,
            stale: false,
            frame_clock: None,
            frame_intervals: Default::default(),
            preview: None,
        };
        app.restart(None, &cc.egui_ctx);
        app
    }

    /// (Re)starts the run of the scene, from a stage checkpoint when given.
    fn restart(&mut self, from: Option<PathBuf>, ctx: &egui::Context) {
        if let Some(mut old) = self.sim.take() {
            let _ = old.stop();
        }
        let resume = if from.is_none() {
            self.doc.checkpoint.clone()
        } else {
            None
        };
        let options = RunOptions {
            out: self.out.clone(),
            end: ballast::run::End::SceneDuration,
            resume,
            from,
            stage: None,
            overwrite: true,
        };
        let sim = Simulation::start(self.doc.loaded.clone(), options, self.display.choice());
        sim.repaint_with(ctx);
        sim.set_pace(|p| p.max_rate = self.max_rate);
        self.sim = Some(sim);
        self.stale = false;
    }

    /// Stage checkpoints this session's runs have written, in stage order.
    fn stage_checkpoints(&self) -> Vec<PathBuf> {
        let mut found: Vec<PathBuf> = std::fs::read_dir(&self.out)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "ckpt")
                    && p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.as_bytes().first().is_some_and(u8::is_ascii_digit))
            })
            .collect();
        found.sort();
        found
    }

    fn open(&mut self, path: &Path, ctx: &egui::Context) {
        match Document::open_any(path) {
            Ok(doc) => {
                recent::remember(&mut self.recent, path);
                self.doc = doc;
                self.out = session_folder(&self.doc);
                self.viewport.iter_mut().for_each(|v| v.camera = None);
                self.restart(None, ctx);
                self.message = Some(Ok(format!("opened {}", path.display())));
            }
            Err(e) => self.message = Some(Err(e)),
        }
    }

    fn save_as(&mut self) {
        if let Some(path) = rfd::FileDialog::new()
            .add_filter("scene", &["toml"])
            .set_file_name("scene.toml")
            .save_file()
        {
            self.save_to(&path);
        }
    }

    fn save_to(&mut self, path: &Path) {
        self.message = Some(
            self.doc
                .save(path)
                .map(|()| format!("saved {}", path.display())),
        );
        if self.message.as_ref().is_some_and(Result::is_ok) {
            recent::remember(&mut self.recent, path);
        }
    }

    /// Stops the run (it saves its state), copies that state to `path`,
    /// and continues from it, paused.
    fn save_checkpoint(&mut self, path: &Path, ctx: &egui::Context) {
        let Some(mut sim) = self.sim.take() else {
            return;
        };
        let saved = self.out.join(ballast::run::CHECKPOINT);
        let result = sim
            .stop()
            .and_then(|_| {
                std::fs::copy(&saved, path).map_err(|e| {
                    format!("cannot copy {} to {}: {e}", saved.display(), path.display())
                })
            })
            .map(|_| format!("state saved to {}", path.display()));
        if result.is_ok() {
            self.doc.checkpoint = Some(path.to_path_buf());
        }
        self.message = Some(result);
        self.restart(None, ctx);
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open scene or checkpoint…").clicked() {
                    if let Some(p) = rfd::FileDialog::new()
                        .add_filter("scene or checkpoint", &["toml", "ckpt"])
                        .pick_file()
                    {
                        self.pending = Some(Pending::Open(p));
                    }
                }
                ui.menu_button("Open recent", |ui| {
                    for p in self.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() {
                            self.pending = Some(Pending::Open(p));
                        }
                    }
                });
                if ui.button("Save scene").clicked() {
                    match self.doc.path.clone() {
                        Some(p) => self.save_to(&p),
                        None => self.save_as(),
                    }
                }
                if ui.button("Save scene as…").clicked() {
                    self.save_as();
                }
                if ui.button("Save checkpoint…").clicked() {
                    if let Some(p) = rfd::FileDialog::new()
                        .add_filter("checkpoint", &["ckpt"])
                        .set_file_name("state.ckpt")
                        .save_file()
                    {
                        let ctx = ui.ctx().clone();
                        self.save_checkpoint(&p, &ctx);
                    }
                }
                if ui.button("Quit").clicked() {
                    self.pending = Some(Pending::Quit);
                }
            });
            ui.menu_button("View", |ui| {
                for v in NamedView::ALL {
                    if ui.button(v.name()).clicked() {
                        if let Some(vp) = self.viewport.as_mut() {
                            vp.look(&self.snapshot.frame, v);
                        }
                    }
                }
            });
        });
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        ui.horizontal_wrapped(|ui| {
            let Some(sim) = self.sim.as_ref() else {
                return;
            };
            let pace = sim.pace();
            let ended = sim.ended();
            ui.add_enabled_ui(!ended, |ui| {
                if ui
                    .button(if pace.paused { "Play" } else { "Pause" })
                    .clicked()
                {
                    sim.set_pace(|p| p.paused = !p.paused);
                }
                if ui.button("Step").clicked() {
                    sim.set_pace(|p| {
                        p.paused = true;
                        p.budget += 1;
                    });
                }
                ui.add(
                    egui::DragValue::new(&mut self.step_n)
                        .range(1..=10_000_000)
                        .suffix(" steps"),
                );
                if ui.button("Step N").clicked() {
                    let n = self.step_n;
                    sim.set_pace(|p| {
                        p.paused = true;
                        p.budget += n;
                    });
                }
                if ui.button("To next stage").clicked() {
                    sim.set_pace(|p| {
                        p.paused = false;
                        p.to_next_stage = true;
                    });
                }
                ui.label("speed");
                if ui
                    .add(
                        egui::DragValue::new(&mut self.max_rate)
                            .range(0.0..=1e7)
                            .speed(10.0)
                            .suffix(" steps/s (0: all)"),
                    )
                    .changed()
                {
                    let rate = self.max_rate;
                    sim.set_pace(|p| p.max_rate = rate);
                }
            });
            ui.separator();
            let checkpoints = self.stage_checkpoints();
            ui.menu_button("Reset", |ui| {
                if ui.button("to the start").clicked() {
                    self.restart(None, &ctx);
                }
                for c in checkpoints {
                    let name = c
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    if ui.button(format!("to {name}")).clicked() {
                        self.restart(Some(c), &ctx);
                    }
                }
            });
            if self.stale && ui.button("Rerun with the changed scene").clicked() {
                self.restart(None, &ctx);
            }
            ui.separator();
            let mut recording = self.recording.is_some();
            ui.add(
                egui::DragValue::new(&mut self.record_every)
                    .range(1..=1_000_000)
                    .prefix("every ")
                    .suffix(" steps"),
            );
            if ui.checkbox(&mut recording, "Record").changed() {
                self.toggle_recording(recording);
            }
        });
    }

    fn toggle_recording(&mut self, on: bool) {
        let every = if on { self.record_every } else { 0 };
        if on {
            let folder = self.out.join("frames");
            match record::Recording::start(folder, every) {
                Ok(r) => self.recording = Some(r),
                Err(e) => {
                    self.message = Some(Err(e));
                    return;
                }
            }
        } else if let Some(r) = self.recording.take() {
            self.message = Some(Ok(r.finish()));
        }
        if let Some(sim) = &self.sim {
            sim.set_pace(|p| p.record_every = every);
        }
    }

    fn display_panel(&mut self, ui: &mut egui::Ui) {
        let before = self.display.choice();
        let d = &mut self.display;
        egui::ComboBox::from_label("colour by")
            .selected_text(d.colour_by.name())
            .show_ui(ui, |ui| {
                for c in ColourBy::ALL {
                    ui.selectable_value(&mut d.colour_by, c, c.name());
                }
            });
        ui.horizontal(|ui| {
            ui.label("clumps as");
            for c in ClumpLook::ALL {
                ui.radio_value(&mut d.clumps, c, c.name());
            }
        });
        ui.checkbox(&mut d.chains, "force chains");
        ui.add_enabled(
            d.chains,
            egui::Slider::new(&mut d.threshold, 0.0..=1.0).text("show above share of max"),
        );
        ui.checkbox(&mut d.cut, "section plane");
        ui.add_enabled_ui(d.cut, |ui| {
            ui.horizontal(|ui| {
                for (i, a) in ["x", "y", "z"].iter().enumerate() {
                    ui.radio_value(&mut d.cut_axis, i, *a);
                }
                ui.checkbox(&mut d.cut_flip, "hide below");
            });
            let (lo, hi) = self.snapshot.frame.bounds;
            let (lo, hi) = (lo[d.cut_axis] as f64, hi[d.cut_axis] as f64);
            ui.add(egui::Slider::new(&mut d.cut_at, lo.min(hi)..=hi.max(lo)).text("at, m"));
        });
        let after = self.display.choice();
        if after != before {
            if let Some(sim) = &self.sim {
                sim.set_view(after);
            }
        }
        if let Some(p) = &self.snapshot.problem {
            ui.colored_label(ui.visuals().error_fg_color, p);
        }
        let f = &self.snapshot.frame;
        for l in [&f.sphere_legend, &f.chain_legend].into_iter().flatten() {
            legend(ui, l);
        }
    }

    fn status_bar(&self, ui: &mut egui::Ui) {
        let s = &self.snapshot;
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "step {}  t = {:.6} s  dt = {:.3e} s",
                s.step, s.time, s.dt
            ));
            if !s.stage.is_empty() {
                ui.label(format!("stage {}", s.stage));
            }
            if !s.unmet.is_empty() {
                ui.label(format!("not yet: {}", s.unmet.join(", ")));
            }
            if let Some(p) = &s.phase {
                ui.label(format!("phase {p}"));
            }
            ui.label(format!("{:.0} steps/s", s.rate));
            let stage_left = s
                .end_step
                .filter(|_| s.rate > 0.0)
                .map(|end| end.saturating_sub(s.step) as f64 / s.rate);
            if let Some(left) = stage_left {
                ui.label(format!("to the end of the stage: {}", duration(left)));
            }
            if let Some(e) = self.sim.as_ref().and_then(Simulation::estimate) {
                ui.label(estimate_label(&e, s, stage_left));
            }
            let timers: Vec<String> = s
                .timers
                .iter()
                .map(|(n, t)| format!("{n} {t:.2} s"))
                .collect();
            ui.label(timers.join(" · "));
            if self.frame_intervals.len() == FRAME_WINDOW {
                let mut sorted: Vec<f64> = self.frame_intervals.iter().copied().collect();
                sorted.sort_by(f64::total_cmp);
                ui.label(format!("UI frame {:.1} ms", 1e3 * sorted[FRAME_WINDOW / 2]));
            }
            show_message(ui, &self.message);
        });
    }

    /// Files dropped on the window: a scene opens, a tine STL is imported.
    fn dropped(&mut self, ctx: &egui::Context) {
        let files: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        for path in files {
            let ext = path
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase());
            match ext.as_deref() {
                Some("stl") => {
                    let result = tines::import(&mut self.doc, &path);
                    if result.is_ok() {
                        self.stale = true;
                        self.preview = None;
                    }
                    self.tines.message = Some(result.clone());
                    self.message = Some(result);
                }
                Some("toml" | "ckpt") => self.pending = Some(Pending::Open(path)),
                _ => {
                    self.message = Some(Err(format!(
                        "{}: drop a scene (.toml), a checkpoint (.ckpt) or a tine (.stl)",
                        path.display()
                    )))
                }
            }
        }
    }

    /// Takes a new snapshot from the run; whether one came.
    fn receive(&mut self) -> bool {
        let Some(sim) = self.sim.as_mut() else {
            return false;
        };
        if let Some(outcome) = sim.outcome() {
            self.message = Some(outcome);
        }
        match sim.take_snapshot() {
            Some(s) => {
                self.snapshot = s;
                true
            }
            None => false,
        }
    }

    /// Records what the viewport has just drawn, when recording and the
    /// snapshot is at a multiple of the interval.
    fn record_shown(&mut self, frame: &eframe::Frame) {
        let (Some(rec), Some(vp), Some(rs)) = (
            self.recording.as_mut(),
            self.viewport.as_ref(),
            frame.wgpu_render_state(),
        ) else {
            return;
        };
        if !self.snapshot.step.is_multiple_of(rec.every) {
            return;
        }
        if let Some(t) = vp.target() {
            if let Err(e) = rec.capture(rs, t, self.snapshot.step) {
                self.message = Some(Err(e));
            }
        }
    }

    fn confirm(&mut self, ctx: &egui::Context) {
        let Some(pending) = &self.pending else {
            return;
        };
        if !self.doc.dirty {
            self.resolve(ctx, true);
            return;
        }
        let what = match pending {
            Pending::Open(p) => format!("open {}", p.display()),
            Pending::Quit => "quit".to_string(),
        };
        let mut answer = None;
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.label(format!(
                    "The scene has changes that are not saved. Save them before you {what}?"
                ));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        answer = Some("save");
                    }
                    if ui.button("Discard").clicked() {
                        answer = Some("discard");
                    }
                    if ui.button("Cancel").clicked() {
                        answer = Some("cancel");
                    }
                });
            });
        match answer {
            Some("save") => {
                match self.doc.path.clone() {
                    Some(p) => self.save_to(&p),
                    None => self.save_as(),
                }
                if !self.doc.dirty {
                    self.resolve(ctx, true);
                }
            }
            Some("discard") => self.resolve(ctx, true),
            Some(_) => self.resolve(ctx, false),
            None => {}
        }
    }

    fn resolve(&mut self, ctx: &egui::Context, go: bool) {
        let Some(pending) = self.pending.take() else {
            return;
        };
        if !go {
            return;
        }
        match pending {
            Pending::Open(p) => self.open(&p, ctx),
            Pending::Quit => {
                self.doc.dirty = false;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }
}

impl eframe::App for BallastApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if ctx.input(|i| i.viewport().close_requested()) && self.doc.dirty {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.pending = Some(Pending::Quit);
        }
        let now = std::time::Instant::now();
        if let Some(before) = self.frame_clock.replace(now) {
            if self.frame_intervals.len() == FRAME_WINDOW {
                self.frame_intervals.pop_front();
            }
            self.frame_intervals.push_back((now - before).as_secs_f64());
        }
        self.dropped(&ctx);
        let fresh = self.receive();
        egui::Panel::top("menu").show(ui, |ui| {
            self.menu(ui);
            self.controls(ui);
        });
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size(220.0)
            .show(ui, |ui| self.plots.show(ui, &self.snapshot));
        egui::Panel::left("editors")
            .resizable(true)
            .default_size(380.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui.heading(self.doc.name().to_string());
                    let mut changed = false;
                    egui::CollapsingHeader::new("Display")
                        .default_open(true)
                        .show(ui, |ui| self.display_panel(ui));
                    egui::CollapsingHeader::new("Tamping inputs")
                        .default_open(true)
                        .show(ui, |ui| {
                            changed |= self.inputs.show(ui, &mut self.doc);
                            changed |= self.trajectory.show(ui, &mut self.doc);
                        });
                    egui::CollapsingHeader::new("Tines")
                        .show(ui, |ui| changed |= self.tines.show(ui, &mut self.doc));
                    egui::CollapsingHeader::new("Effects").show(ui, |ui| {
                        changed |= physics::effects(ui, &mut self.doc, &mut self.message)
                    });
                    egui::CollapsingHeader::new("Materials").show(ui, |ui| {
                        changed |= physics::materials(ui, &mut self.doc, &mut self.message)
                    });
                    if changed {
                        self.stale = true;
                        self.preview = None;
                    }
                });
            });
        if self.tines.preview && self.preview.is_none() {
            self.preview = Some(tines::preview(&self.doc));
        }
        let previewed;
        let shown = match (&self.preview, self.tines.preview) {
            (Some(extra), true) => {
                let mut f = self.snapshot.frame.clone();
                f.triangles.extend_from_slice(extra);
                previewed = f;
                &previewed
            }
            _ => &self.snapshot.frame,
        };
        egui::CentralPanel::default().show(ui, |ui| {
            match (self.viewport.as_mut(), frame.wgpu_render_state()) {
                (Some(vp), Some(rs)) => vp.show(ui, rs, shown),
                _ => {
                    ui.label("No GPU render state: the viewport needs the wgpu renderer.");
                }
            }
        });
        if fresh {
            self.record_shown(frame);
        }
        self.confirm(&ctx);
    }

    fn on_exit(&mut self) {
        if let Some(r) = self.recording.take() {
            eprintln!("{}", r.finish());
        }
        if let Some(mut sim) = self.sim.take() {
            let _ = sim.stop();
        }
    }
}

/// The cost model's word on the run: its whole before the first step, then
/// what is left to the end: the current stage's rest (from the steps left
/// at the speed lately, else the estimate's) and the later stages' estimates.
fn estimate_label(e: &Estimate, s: &Snapshot, stage_left: Option<f64>) -> String {
    if s.step == 0 {
        return wall_time(e.total);
    }
    let current = e.stages.iter().position(|st| st.name == s.stage);
    let later: f64 = match current {
        Some(k) => e.stages[k + 1..].iter().map(|st| st.seconds.likely).sum(),
        None => 0.0,
    };
    let here = stage_left.or_else(|| current.map(|k| e.stages[k].seconds.likely));
    format!(
        "to the end of the run: about {}",
        duration(here.unwrap_or(0.0) + later)
    )
}

/// What happened last: plain, or in the error colour for a problem.
fn show_message(ui: &mut egui::Ui, message: &Option<Result<String, String>>) {
    match message {
        Some(Ok(m)) => {
            ui.label(m);
        }
        Some(Err(m)) => {
            ui.colored_label(ui.visuals().error_fg_color, m);
        }
        None => {}
    }
}

/// The colour ramp with its range.
fn legend(ui: &mut egui::Ui, l: &ballast::view::Legend) {
    ui.horizontal(|ui| {
        ui.label(format!("{} {:.3} {}", l.quantity, l.min, l.unit));
        let (rect, _) = ui.allocate_exact_size(egui::vec2(120.0, 12.0), egui::Sense::hover());
        let painter = ui.painter();
        for k in 0..60 {
            let c = ballast::view::colour::ramp(k as f32 / 59.0);
            let x0 = rect.left() + rect.width() * k as f32 / 60.0;
            painter.rect_filled(
                egui::Rect::from_min_max(
                    egui::pos2(x0, rect.top()),
                    egui::pos2(x0 + rect.width() / 60.0 + 0.5, rect.bottom()),
                ),
                0.0,
                egui::Color32::from_rgb(
                    (c[0] * 255.0) as u8,
                    (c[1] * 255.0) as u8,
                    (c[2] * 255.0) as u8,
                ),
            );
        }
        ui.label(format!("{:.3} {}", l.max, l.unit));
    });
}

/// This session's output folder: `app-<unix seconds>` under the scene's
/// output folder, so the app never overwrites a run's results.
fn session_folder(doc: &Document) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    PathBuf::from(&doc.loaded.scene.output.dir).join(format!("app-{secs}"))
}
