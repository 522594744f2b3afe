//! The app's simulation thread: an ordinary `ballast::run::run` of the
//! scene (same stages, outputs and checkpoints as the command line), paced
//! by the UI through [`Progress::allowance`] and publishing what the UI
//! shows. The UI never waits on a step.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ballast::dem::World;
use ballast::measure::MeasureSphere;
use ballast::run::estimate::Estimate;
use ballast::run::history::Marks;
use ballast::run::{Progress, RunOptions};
use ballast::scene::LoadedScene;
use ballast::view::{ClumpLook, ColourBy, Cut, Frame, FrameOptions};
use glam::DVec3;

/// Frames published per second at most while playing.
const FRAMES_PER_SECOND: f64 = 30.0;
/// Plot points kept per series; older ones are thinned to half when full.
const MAX_POINTS: usize = 4000;

/// How the run is paced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pace {
    /// Stepping only as far as `budget` allows.
    pub paused: bool,
    /// Steps granted while paused (single step, step N).
    pub budget: u64,
    /// Most steps per wall-clock second while playing (0: as fast as it goes).
    pub max_rate: f64,
    /// Pause when the stage or the tamping phase changes.
    pub to_next_stage: bool,
    /// Steps between recorded frames (0: not recording): the run stops at
    /// each multiple until the UI has taken its snapshot.
    pub record_every: u64,
}

impl Default for Pace {
    fn default() -> Self {
        Pace {
            paused: true,
            budget: 0,
            max_rate: 0.0,
            to_next_stage: false,
            record_every: 0,
        }
    }
}

/// What frames show, as the UI sets it.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewChoice {
    /// Sphere colouring.
    pub colour_by: ColourBy,
    /// Load-path threshold share, when shown.
    pub chains: Option<f64>,
    /// Drawn radius over true radius.
    pub particle_scale: f32,
    /// Section plane.
    pub cut: Option<Cut>,
    /// Clumps as stones or as members.
    pub clumps: ClumpLook,
}

impl Default for ViewChoice {
    fn default() -> Self {
        ViewChoice {
            colour_by: ColourBy::Material,
            chains: None,
            particle_scale: 1.0,
            cut: None,
            clumps: ClumpLook::Stones,
        }
    }
}

/// One plotted quantity against simulated time.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend name, with unit.
    pub name: String,
    /// (time s, value).
    pub points: Vec<[f64; 2]>,
}

/// The latest state, as the UI draws it.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// What the viewport shows.
    pub frame: Frame,
    /// Steps since the simulation began.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Stage being run (empty without stages).
    pub stage: String,
    /// Tamping phase, when the cycle is in.
    pub phase: Option<String>,
    /// Step the current stage or run ends at, when known.
    pub end_step: Option<u64>,
    /// The stage's criteria not met at its last check (empty before the
    /// first check, once they hold, and without criteria).
    pub unmet: Vec<String>,
    /// Wall seconds per part of a step (`StepTimers::NAMES`).
    pub timers: Vec<(&'static str, f64)>,
    /// Steps per wall second lately.
    pub rate: f64,
    /// Plotted quantities.
    pub series: Vec<Series>,
    /// (time, label) where a stage or phase began.
    pub markers: Vec<(f64, String)>,
    /// Why a frame could not be built, when it could not.
    pub problem: Option<String>,
}

/// What the UI and the thread share.
#[derive(Default)]
pub struct Shared {
    pace: Mutex<Pace>,
    wake: Condvar,
    view: Mutex<ViewChoice>,
    latest: Mutex<Option<Snapshot>>,
    /// Ends the run (it saves its checkpoint).
    pub stop: AtomicBool,
    repaint: Mutex<Option<eframe::egui::Context>>,
    /// What the run will cost, once its start has been estimated.
    estimate: Mutex<Option<Estimate>>,
}

/// A poisoned lock only means a panic elsewhere already ended the run; its
/// data is still the last consistent state.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A run in progress on its own thread.
pub struct Simulation {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<Result<String, String>>>,
}

impl Simulation {
    /// Starts `loaded` as `options` say, paused before its first step.
    pub fn start(loaded: LoadedScene, options: RunOptions, view: ViewChoice) -> Simulation {
        let shared = Arc::new(Shared::default());
        *lock(&shared.view) = view;
        let thread_shared = shared.clone();
        let thread = std::thread::Builder::new()
            .name("ballast simulation".into())
            .spawn(move || {
                let measures = loaded.recording().map_err(|e| e.to_string())?;
                let mut viewer = Viewer::new(thread_shared.clone(), measures);
                let summary =
                    ballast::run::run(&loaded, &options, &thread_shared.stop, &mut viewer)
                        .map_err(|e| e.to_string());
                viewer.publish_last();
                summary.map(|s| {
                    format!(
                        "{:?} at step {} (t = {:.6} s); checkpoint {}",
                        s.outcome,
                        s.step,
                        s.time,
                        s.checkpoint.display()
                    )
                })
            })
            .expect("the system can start a thread");
        Simulation {
            shared,
            thread: Some(thread),
        }
    }

    /// Asks for a repaint of `ctx` whenever a new snapshot is published.
    pub fn repaint_with(&self, ctx: &eframe::egui::Context) {
        *lock(&self.shared.repaint) = Some(ctx.clone());
    }

    /// The pacing now.
    pub fn pace(&self) -> Pace {
        *lock(&self.shared.pace)
    }

    /// Changes the pacing.
    pub fn set_pace(&self, change: impl FnOnce(&mut Pace)) {
        change(&mut lock(&self.shared.pace));
        self.shared.wake.notify_all();
    }

    /// Changes what frames show (the next published frame has it).
    pub fn set_view(&self, view: ViewChoice) {
        *lock(&self.shared.view) = view;
        // a paused run publishes nothing new, so ask it for one frame's worth
        self.shared.wake.notify_all();
    }

    /// The latest snapshot, if a new one came since the last call.
    pub fn take_snapshot(&self) -> Option<Snapshot> {
        let taken = lock(&self.shared.latest).take();
        if taken.is_some() {
            // a recording run waits for its frame to be taken
            self.shared.wake.notify_all();
        }
        taken
    }

    /// What the run will cost (the cost model's estimate at its start),
    /// once it has been made.
    pub fn estimate(&self) -> Option<Estimate> {
        lock(&self.shared.estimate).clone()
    }

    /// Whether the run has ended (finished, stopped or failed).
    pub fn ended(&self) -> bool {
        self.thread.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Stops the run (it saves its checkpoint) and returns how it ended.
    pub fn stop(&mut self) -> Result<String, String> {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.shared.wake.notify_all();
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err("the simulation thread panicked".into())),
            None => Err("the run was already collected".into()),
        }
    }

    /// How the run ended, once it has (collects the thread).
    pub fn outcome(&mut self) -> Option<Result<String, String>> {
        if self.thread.as_ref().is_some_and(JoinHandle::is_finished) {
            let t = self.thread.take().expect("checked above");
            return Some(
                t.join()
                    .unwrap_or_else(|_| Err("the simulation thread panicked".into())),
            );
        }
        None
    }
}

impl Drop for Simulation {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.stop();
        }
    }
}

/// The run's [`Progress`]: paces it and publishes snapshots.
struct Viewer {
    shared: Arc<Shared>,
    measures: Vec<MeasureSphere>,
    /// Sphere positions when the current stage began (displacement colouring).
    reference: Vec<DVec3>,
    /// Stage and phase of the last update, for markers and run-to-next-stage.
    place: Option<(String, Option<String>)>,
    last_publish: Option<Instant>,
    /// Steps granted by the last allowance, and the step it was granted at.
    granted: Option<(u64, u64)>,
    started: Instant,
    first_step: Option<u64>,
    series: Vec<Series>,
    markers: Vec<(f64, String)>,
    last: Option<Snapshot>,
    view: ViewChoice,
    /// Step of the last update.
    step: u64,
    /// The stage's criteria not met at its last check.
    unmet: Vec<String>,
    /// The world of the last update while paused, for frames of a changed view.
    paused_world: Option<(World, Marks, Option<u64>, String)>,
}

impl Viewer {
    fn new(shared: Arc<Shared>, measures: Vec<MeasureSphere>) -> Self {
        Viewer {
            shared,
            measures,
            reference: Vec::new(),
            place: None,
            last_publish: None,
            granted: None,
            started: Instant::now(),
            first_step: None,
            series: Vec::new(),
            markers: Vec::new(),
            last: None,
            view: ViewChoice::default(),
            step: 0,
            unmet: Vec::new(),
            paused_world: None,
        }
    }

    /// Appends this update's plot points.
    fn sample(&mut self, world: &World, marks: &Marks) {
        let t = world.time();
        let mut values: Vec<(String, f64)> = Vec::new();
        for (k, m) in self.measures.iter().enumerate() {
            let s = m.sample(world);
            values.push((format!("sphere {} solid fraction", k + 1), s.solid_fraction));
            values.push((format!("sphere {} coordination", k + 1), s.coordination));
        }
        if let Some(tines) = &marks.tines {
            for (k, w) in tines.clone().enumerate() {
                values.push((
                    format!("tine {} force, N", k + 1),
                    world.walls[w].force.length(),
                ));
            }
        }
        if let Some(w) = marks.sleeper {
            values.push(("sleeper z, m".into(), world.walls[w].pose.offset.z));
        }
        values.push(("contacts".into(), world.contact_count() as f64));
        for (name, v) in values {
            let series = match self.series.iter_mut().position(|s| s.name == name) {
                Some(i) => &mut self.series[i],
                None => {
                    self.series.push(Series {
                        name,
                        points: Vec::new(),
                    });
                    self.series.last_mut().expect("just pushed")
                }
            };
            if series.points.len() >= MAX_POINTS {
                let kept: Vec<[f64; 2]> = series.points.iter().step_by(2).copied().collect();
                series.points = kept;
            }
            series.points.push([t, v]);
        }
    }

    fn publish_last(&mut self) {
        if let Some(s) = self.last.take() {
            *lock(&self.shared.latest) = Some(s);
            self.repaint();
        }
    }

    fn repaint(&self) {
        if let Some(ctx) = lock(&self.shared.repaint).as_ref() {
            ctx.request_repaint();
        }
    }
}

impl Viewer {
    /// Builds and hands the UI a snapshot of `world` with the view it asks for.
    fn publish(&mut self, world: &World, marks: &Marks, end_step: Option<u64>, label: &str) {
        self.view = lock(&self.shared.view).clone();
        self.last_publish = Some(Instant::now());
        let first = self.first_step.unwrap_or(world.steps());
        let options = FrameOptions {
            colour_by: self.view.colour_by,
            chains: self.view.chains,
            particle_scale: self.view.particle_scale,
            cut: self.view.cut,
            reference: Some(&self.reference),
            clumps: self.view.clumps,
        };
        let (frame, problem) = match Frame::of_world(world, &options) {
            Ok(f) => (f, None),
            Err(e) => {
                let plain = FrameOptions {
                    colour_by: ColourBy::Material,
                    chains: None,
                    ..options
                };
                (
                    Frame::of_world(world, &plain).unwrap_or_default(),
                    Some(e.to_string()),
                )
            }
        };
        let t = &world.timers;
        let snapshot = Snapshot {
            frame,
            step: world.steps(),
            time: world.time(),
            dt: world.dt(),
            stage: label.to_string(),
            phase: marks.phase.map(|p| format!("{p:?}")),
            end_step,
            unmet: self.unmet.clone(),
            timers: (0..t.total.len())
                .map(|i| {
                    (
                        ballast::dem::timers::StepTimers::NAMES[i],
                        t.total[i].as_secs_f64(),
                    )
                })
                .collect(),
            rate: (world.steps() - first) as f64 / self.started.elapsed().as_secs_f64().max(1e-9),
            series: self.series.clone(),
            markers: self.markers.clone(),
            problem,
        };
        self.last = Some(snapshot.clone());
        *lock(&self.shared.latest) = Some(snapshot);
        self.repaint();
    }

    /// Gives back what the run did not take of the last allowance.
    fn refund(&mut self, world: &World) {
        if let Some((granted, at)) = self.granted.take() {
            let taken = world.steps().saturating_sub(at);
            let mut pace = lock(&self.shared.pace);
            if pace.paused {
                pace.budget += granted.saturating_sub(taken);
            }
        }
    }

    /// Notes a new stage or phase: a plot marker, a new displacement
    /// reference at a new stage, and a pause when the UI asked for one.
    fn note_place(&mut self, world: &World, label: &str, phase: Option<String>) {
        let place = (label.to_string(), phase);
        if self.place.as_ref() == Some(&place) {
            return;
        }
        if self.place.is_some() {
            let mut pace = lock(&self.shared.pace);
            if pace.to_next_stage {
                pace.paused = true;
                pace.budget = 0;
                pace.to_next_stage = false;
            }
        }
        if self.place.as_ref().is_none_or(|(l, _)| *l != place.0) {
            self.reference = world.spheres.position.clone();
        }
        let what = match (&place.0, &place.1) {
            (l, Some(p)) if !l.is_empty() => format!("{l}: {p}"),
            (_, Some(p)) => p.clone(),
            (l, None) => l.clone(),
        };
        if !what.is_empty() {
            self.markers.push((world.time(), what));
        }
        self.place = Some(place);
    }
}

impl Progress for Viewer {
    fn update(&mut self, world: &World, marks: &Marks, end_step: Option<u64>, label: &str) {
        self.refund(world);
        self.first_step.get_or_insert(world.steps());
        self.note_place(world, label, marks.phase.map(|p| format!("{p:?}")));
        self.sample(world, marks);
        self.step = world.steps();
        let paused = lock(&self.shared.pace).paused;
        self.paused_world =
            paused.then(|| (world.clone(), marks.clone(), end_step, label.to_string()));
        let due = self
            .last_publish
            .is_none_or(|t| t.elapsed().as_secs_f64() >= 1.0 / FRAMES_PER_SECOND);
        let every = lock(&self.shared.pace).record_every;
        let recorded = every > 0 && world.steps().is_multiple_of(every);
        if due || paused || recorded || *lock(&self.shared.view) != self.view {
            self.publish(world, marks, end_step, label);
        }
    }

    fn criteria(&mut self, unmet: &[String]) {
        self.unmet = unmet.to_vec();
    }

    fn wants_estimate(&self) -> bool {
        true
    }

    fn estimate(&mut self, estimate: &Estimate) {
        *lock(&self.shared.estimate) = Some(estimate.clone());
        self.repaint();
    }

    fn allowance(&mut self) -> u64 {
        let mut pace = lock(&self.shared.pace);
        loop {
            if self.shared.stop.load(Ordering::Relaxed) {
                return 1;
            }
            if pace.record_every > 0 && lock(&self.shared.latest).is_some() {
                pace = self
                    .shared
                    .wake
                    .wait(pace)
                    .unwrap_or_else(|p| p.into_inner());
                continue;
            }
            // a recording run stops at each multiple of its interval
            let to_frame = match pace.record_every {
                0 => u64::MAX,
                n => n - self.step % n,
            };
            if !pace.paused {
                self.paused_world = None;
                if pace.max_rate > 0.0 {
                    // a 30th of a second's worth, then wait out its time
                    let rate = pace.max_rate;
                    let steps = (rate / FRAMES_PER_SECOND).ceil().max(1.0) as u64;
                    drop(pace);
                    std::thread::sleep(Duration::from_secs_f64(steps as f64 / rate));
                    let steps = steps.min(to_frame);
                    self.granted = Some((steps, self.step));
                    return steps;
                }
                self.granted = None;
                return to_frame;
            }
            if pace.budget > 0 {
                let steps = pace.budget.min(to_frame);
                pace.budget -= steps;
                self.granted = Some((steps, self.step));
                return steps;
            }
            // a view changed while paused gets its frame without a step
            if *lock(&self.shared.view) != self.view {
                drop(pace);
                match self.paused_world.take() {
                    Some((world, marks, end_step, label)) => {
                        self.publish(&world, &marks, end_step, &label);
                        self.paused_world = Some((world, marks, end_step, label));
                    }
                    None => self.view = lock(&self.shared.view).clone(),
                }
                pace = lock(&self.shared.pace);
                continue;
            }
            pace = self
                .shared
                .wake
                .wait(pace)
                .unwrap_or_else(|p| p.into_inner());
        }
    }

    fn finish(&mut self) {}
}
