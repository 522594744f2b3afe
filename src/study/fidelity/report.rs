//! The fidelity study's report: each level's errors against the reference
//! beside the reference's own scatter, `report.md`, `fidelity.csv` and PNG
//! charts (error against wall time per metric, the tine force histories).

use std::fmt::Write as _;
use std::path::Path;

use super::levels::Level;
use super::reading::{interpolate, l2_distance, mean, Values, METRICS};
use super::results::{LevelResult, RunResult, State, THROWN_SPEED};
use super::retime::Retimed;
use super::scenes::{Reference, StudyRun};
use crate::io::csv::number;
use crate::study::charts;

/// A level is good enough for a quick design study when every error is
/// within the scatter or under this share of the reference's value.
pub const QUICK_TOLERANCE: f64 = 0.25;

/// A run whose peak tine force is more than this many times the median of
/// the reference's fills jammed: a stone caught under or between tines that
/// follow a prescribed path is pressed into the floor or the next tine with
/// whatever force it takes (the reference's fills read 64 to 75 kN where
/// one jammed read 1.25 MN), so its force and work metrics measure the jam,
/// not the ballast.
pub const JAM_FACTOR: f64 = 10.0;

/// Index of the peak tine force in [`METRICS`].
const PEAK_FORCE: usize = 8;

/// The runs of `peaks` (peak tine forces) that jammed against `reference`,
/// the peaks of the reference's fills: those above [`JAM_FACTOR`] times
/// their median.
fn jammed(peaks: &[f64], reference: &[f64]) -> Vec<bool> {
    let mut sorted = reference.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = match sorted.len() {
        0 => return vec![false; peaks.len()],
        n => sorted[n / 2],
    };
    peaks.iter().map(|&p| p > JAM_FACTOR * median).collect()
}

/// The reference's values and scatter, and each finished run's errors.
struct Analysis<'a> {
    /// Mean over the reference's seeds.
    reference: Values,
    /// The largest distance of one seed from the mean of the others, per
    /// metric (NaN with one seed).
    scatter: Values,
    /// Mean tine-force history of the reference's seeds.
    history: Vec<(f64, f64)>,
    /// The same scatter for the histories' L2 distance.
    history_scatter: f64,
    /// Whether the times compared are those of one `--retime` call (every
    /// finished run holds one) rather than the runs' own.
    sampled: bool,
    /// Mean seconds of the reference's seeds.
    wall: f64,
    /// Finished runs and their errors (value − reference) and L2 distance.
    rows: Vec<Row<'a>>,
}

struct Row<'a> {
    run: &'a StudyRun,
    result: &'a LevelResult,
    /// Its tines jammed ([`JAM_FACTOR`]).
    jammed: bool,
    errors: Values,
    l2: f64,
}

impl Analysis<'_> {
    /// The seconds of `f` that the report compares: its sampled time when
    /// every run was re-timed in one call, else its own wall time.
    fn seconds(&self, f: &LevelResult) -> f64 {
        compared_seconds(f, self.sampled)
    }

    /// How many times faster than the reference `f` ran.
    fn speed_up(&self, f: &LevelResult) -> f64 {
        self.wall / self.seconds(f)
    }
}

/// The seconds of `f` a report compares: sampled, or its own wall time.
fn compared_seconds(f: &LevelResult, sampled: bool) -> f64 {
    match (&f.retimed, sampled) {
        (Some(t), true) => t.seconds(),
        _ => f.wall_seconds(),
    }
}

/// Whether every finished run was re-timed, all in one `--retime` call.
fn one_retime(finished: &[&LevelResult]) -> bool {
    let calls: Vec<Option<u64>> = finished
        .iter()
        .map(|f| f.retimed.as_ref().map(|t| t.at))
        .collect();
    calls.first().is_some_and(|c| c.is_some()) && calls.iter().all(|c| *c == calls[0])
}

impl Row<'_> {
    /// Whether every metric is within the scatter, or (with a tolerance)
    /// within that share of the reference.
    fn passes(&self, a: &Analysis, tolerance: f64) -> bool {
        let metric_ok = (0..METRICS.len())
            .all(|m| verdict_ok(self.errors[m], a.scatter[m], a.reference[m], tolerance));
        metric_ok && verdict_ok(self.l2, a.history_scatter, 1.0, tolerance)
    }
}

/// Whether `error` is within `scatter`, or within `tolerance` of `reference`.
fn verdict_ok(error: f64, scatter: f64, reference: f64, tolerance: f64) -> bool {
    error.abs() <= scatter || error.abs() <= tolerance * reference.abs()
}

/// Reads every run in `runs`, writes the report into `out` and returns what
/// each run gave.
pub fn write(
    out: &Path,
    reference: &Reference,
    runs: &[StudyRun],
) -> Result<Vec<RunResult>, String> {
    let results: Vec<RunResult> = runs
        .iter()
        .map(|r| RunResult::read(r, reference))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let save = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    let analysis = analyse(&results);
    save("fidelity.csv", csv(&results, analysis.as_ref()))?;
    if let Some(a) = &analysis {
        draw(out, a)?;
    }
    save(
        "report.md",
        markdown(reference, &results, analysis.as_ref()),
    )?;
    Ok(results)
}

fn analyse(results: &[RunResult]) -> Option<Analysis<'_>> {
    let finished: Vec<&LevelResult> = results
        .iter()
        .filter(|r| r.run.is_reference())
        .filter_map(RunResult::finished)
        .collect();
    let peaks = |runs: &[&LevelResult]| -> Vec<f64> {
        runs.iter().map(|r| r.reading.values[PEAK_FORCE]).collect()
    };
    let fill_peaks = peaks(&finished);
    let fill_jammed = jammed(&fill_peaks, &fill_peaks);
    // a seed that threw a stone or jammed is no reference while another is left
    let clean: Vec<&LevelResult> = finished
        .iter()
        .zip(&fill_jammed)
        .filter(|(s, &j)| s.thrown().is_none() && !j)
        .map(|(s, _)| *s)
        .collect();
    let seeds = if clean.is_empty() { finished } else { clean };
    if seeds.is_empty() {
        return None;
    }
    let values = |m: usize| -> Vec<f64> { seeds.iter().map(|s| s.reading.values[m]).collect() };
    let reference: Values = std::array::from_fn(|m| mean(&values(m)));
    let scatter: Values = std::array::from_fn(|m| {
        leave_one_out(&values(m), |one, others| (one - mean(others)).abs())
    });
    let histories: Vec<&[(f64, f64)]> = seeds.iter().map(|s| &s.reading.tine_force[..]).collect();
    let history = mean_history(&histories);
    let history_scatter = leave_one_out(&histories, |one, others| {
        l2_distance(one, &mean_history(others))
    });
    let every: Vec<&LevelResult> = results.iter().filter_map(RunResult::finished).collect();
    let sampled = one_retime(&every);
    let jam = jammed(&peaks(&every), &fill_peaks);
    let wall = mean(
        &seeds
            .iter()
            .map(|s| compared_seconds(s, sampled))
            .collect::<Vec<_>>(),
    );
    let rows = results
        .iter()
        .filter_map(|r| Some((&r.run, r.finished()?)))
        .zip(jam)
        .map(|((run, result), jammed)| Row {
            run,
            result,
            jammed,
            errors: std::array::from_fn(|m| result.reading.values[m] - reference[m]),
            l2: l2_distance(&result.reading.tine_force, &history),
        })
        .collect();
    Some(Analysis {
        reference,
        scatter,
        history,
        history_scatter,
        sampled,
        wall,
        rows,
    })
}

/// The largest `distance(one, others)` over the values, each against the
/// rest (NaN for one value): a metric's or a history's seed scatter.
fn leave_one_out<T: Copy>(values: &[T], distance: impl Fn(T, &[T]) -> f64) -> f64 {
    if values.len() < 2 {
        return f64::NAN;
    }
    (0..values.len())
        .map(|k| {
            let others: Vec<T> = (0..values.len())
                .filter(|&j| j != k)
                .map(|j| values[j])
                .collect();
            distance(values[k], &others)
        })
        .fold(0.0, f64::max)
}

/// The mean of histories on the first one's times, where all of them cover.
fn mean_history(histories: &[&[(f64, f64)]]) -> Vec<(f64, f64)> {
    let Some(first) = histories.first() else {
        return Vec::new();
    };
    first
        .iter()
        .filter_map(|&(t, _)| {
            let at: Option<Vec<f64>> = histories.iter().map(|h| interpolate(h, t)).collect();
            at.map(|v| (t, mean(&v)))
        })
        .collect()
}

/// A metric's value in its shown unit.
fn show(m: usize, v: f64) -> String {
    let x = v * METRICS[m].shown;
    if !x.is_finite() {
        return "—".into();
    }
    match x.abs() {
        a if a >= 100.0 => format!("{x:.0}"),
        a if a >= 1.0 => format!("{x:.2}"),
        _ => format!("{x:.3}"),
    }
}

/// An error in words: within the scatter, or its signed size.
fn verdict(error: f64, scatter: f64, reference: f64, unit: (f64, &str)) -> String {
    if !error.is_finite() {
        return "—".into();
    }
    if error.abs() <= scatter {
        return "within the scatter".into();
    }
    let relative = match reference.abs() > 0.0 {
        true => format!(" ({:+.0} %)", 100.0 * error / reference.abs()),
        false => String::new(),
    };
    format!("{:+.3} {}{relative}", error * unit.0, unit.1)
}

fn csv(results: &[RunResult], a: Option<&Analysis>) -> String {
    let mut header: Vec<String> = [
        "run",
        "level",
        "family",
        "changes",
        "state",
        "why",
        "bodies",
        "spheres",
        "members_per_stone",
        "template_volume_error",
        "template_inertia_error",
        "tamp_dt",
        "wall_seconds",
        "sampled_seconds",
        "estimated_seconds",
        "model_over_sampled",
        "steps",
        "particle_steps_per_second",
        "speed_up",
        "thrown_speed",
    ]
    .map(String::from)
    .to_vec();
    header.extend(METRICS.iter().map(|m| m.key.to_string()));
    header.extend(METRICS.iter().map(|m| format!("{}_error", m.key)));
    header.extend(METRICS.iter().map(|m| format!("{}_scatter", m.key)));
    header.extend(["tine_force_l2", "tine_force_l2_scatter"].map(String::from));
    let stage_names: Vec<String> = results
        .iter()
        .filter_map(RunResult::finished)
        .next()
        .map(|r| r.stages.iter().map(|s| s.name.clone()).collect())
        .unwrap_or_default();
    for s in &stage_names {
        header.push(format!("{s}_wall_seconds"));
        header.push(format!("{s}_steps"));
    }
    let mut text = header.join(",") + "\n";
    for r in results {
        let (state, why) = match &r.state {
            State::Finished(_) => ("finished", String::new()),
            State::Failed(w) => ("failed", w.clone()),
            State::NotApplicable(w) => ("not_applicable", w.clone()),
            State::Pending => ("pending", String::new()),
        };
        let mut row = vec![
            r.run.name.clone(),
            r.run.level.name.clone(),
            r.run.level.family().into(),
            quoted(&r.run.level.describe()),
            state.into(),
            quoted(why.lines().next().unwrap_or("")),
        ];
        let row_of = a.and_then(|a| a.rows.iter().find(|row| row.run == &r.run));
        match r.finished() {
            Some(f) => {
                let fit = f.template;
                row.extend([
                    f.bodies.to_string(),
                    f.spheres.to_string(),
                    cell(fit.map(|t| t.members)),
                    cell(fit.map(|t| t.volume_error)),
                    cell(fit.map(|t| t.inertia_error)),
                    number(f.tamp_dt),
                    number(f.wall_seconds()),
                    cell(f.retimed.as_ref().map(Retimed::seconds)),
                    cell(f.estimated_seconds),
                    cell(f.retimed.as_ref().map(Retimed::model_ratio)),
                    f.steps().to_string(),
                    number(f.particle_steps_per_second()),
                    cell(a.map(|a| a.speed_up(f))),
                    cell(f.thrown().map(|t| t.1)),
                ]);
                row.extend(f.reading.values.iter().map(|&v| number(v)));
            }
            None => row.extend(std::iter::repeat_n(String::new(), 14 + METRICS.len())),
        }
        match (row_of, a) {
            (Some(x), Some(a)) => {
                row.extend(x.errors.iter().map(|&v| number(v)));
                row.extend(a.scatter.iter().map(|&v| number(v)));
                row.extend([number(x.l2), number(a.history_scatter)]);
            }
            _ => row.extend(std::iter::repeat_n(String::new(), 2 * METRICS.len() + 2)),
        }
        let stages = r.finished().map(|f| &f.stages[..]).unwrap_or(&[]);
        for k in 0..stage_names.len() {
            let s = stages.get(k);
            row.push(cell(s.map(|s| s.wall_seconds)));
            row.push(s.map_or(String::new(), |s| s.steps.to_string()));
        }
        text += &row.join(",");
        text.push('\n');
    }
    text
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), number)
}

/// A CSV field in quotes (it may hold commas), inner quotes doubled.
fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\""))
}

fn draw(out: &Path, a: &Analysis) -> Result<(), String> {
    let wall = |row: &Row| a.seconds(row.result);
    for (m, metric) in METRICS.iter().enumerate() {
        let points: Vec<charts::Cost> = a
            .rows
            .iter()
            .filter(|r| !r.run.is_reference())
            .map(|r| {
                (
                    r.run.name.clone(),
                    wall(r),
                    r.errors[m].abs() * metric.shown,
                )
            })
            .collect();
        let unit = match metric.unit {
            "" => String::new(),
            u => format!(", {u}"),
        };
        charts::error_against_time(
            &out.join(format!("error_{}.png", metric.key)),
            &format!("Error in {} against wall time", metric.label),
            &format!("|error|{unit}"),
            &points,
            Some(a.scatter[m] * metric.shown).filter(|s| s.is_finite()),
        )?;
    }
    let points: Vec<charts::Cost> = a
        .rows
        .iter()
        .filter(|r| !r.run.is_reference())
        .map(|r| (r.run.name.clone(), wall(r), r.l2))
        .collect();
    charts::error_against_time(
        &out.join("error_tine_force_l2.png"),
        "Distance of the tine force history from the reference's against wall time",
        "relative L2 distance",
        &points,
        Some(a.history_scatter).filter(|s| s.is_finite()),
    )?;
    let mut series: Vec<charts::Series> = vec![(
        "reference (mean of seeds)".into(),
        a.history.iter().map(|p| (p.0, p.1 / 1e3)).collect(),
    )];
    series.extend(a.rows.iter().filter(|r| !r.run.is_reference()).map(|r| {
        (
            r.run.name.clone(),
            r.result
                .reading
                .tine_force
                .iter()
                .map(|p| (p.0, p.1 / 1e3))
                .collect(),
        )
    }));
    charts::lines(
        &out.join("tine_force.png"),
        "Mean tine force, averaged over one vibration period",
        ("time since the tamping began, s", "force, kN"),
        &series,
        charts::Layout::Overlaid,
    )
}

fn markdown(reference: &Reference, results: &[RunResult], a: Option<&Analysis>) -> String {
    let mut m = String::new();
    let seeds = results.iter().filter(|r| r.run.is_reference()).count();
    let _ = writeln!(m, "# Fidelity study: what accuracy costs in time\n");
    let _ = writeln!(
        m,
        "Reference: {} at scale {} (of its stones; sizes times {:.3}), all {} stages, run at {} \
         seed{} of its fills for the scatter. Each level changes one knob of the reference and \
         runs every stage; its errors are against the mean of the reference's seeds. The scatter \
         of a metric is the largest distance of one reference seed from the mean of the others: \
         an error below it is reported as within the scatter, not as a number that means more \
         than it does.\n",
        reference.source.name,
        reference.scale,
        reference.scale.powf(-1.0 / 3.0),
        reference.scene.stages.len(),
        seeds,
        if seeds == 1 { "" } else { "s" }
    );
    let pending: Vec<&str> = results
        .iter()
        .filter(|r| r.state == State::Pending)
        .map(|r| r.run.name.as_str())
        .collect();
    if !pending.is_empty() {
        let _ = writeln!(
            m,
            "**Not run yet:** {}. `ballast study fidelity` with the same options and `--resume` goes on.\n",
            pending.join(", ")
        );
    }
    let Some(a) = a else {
        let _ = writeln!(
            m,
            "The reference has not finished yet, so no level can be compared."
        );
        return m;
    };
    suspect(&mut m, a);
    recommendation(&mut m, a);
    cost_table(&mut m, a);
    cost_model(&mut m, a);
    error_table(&mut m, a);
    template_table(&mut m, a);
    unfinished(&mut m, results);
    let _ = writeln!(m, "## Charts\n");
    let _ = writeln!(
        m,
        "Each metric's absolute error against wall time, log axes, the Pareto front in red, the \
         scatter as a grey line (errors of zero are drawn at the bottom):\n"
    );
    for metric in &METRICS {
        let _ = writeln!(m, "![{}](error_{}.png)\n", metric.label, metric.key);
    }
    let _ = writeln!(
        m,
        "![tine force L2](error_tine_force_l2.png)\n\n![tine force](tine_force.png)\n"
    );
    m
}

/// Warns of the runs in which a body was thrown or the tines jammed.
fn suspect(m: &mut String, a: &Analysis) {
    let left_out = |r: &Row| match r.run.is_reference() {
        true => "; left out of the reference's mean and scatter while a seed without one is left",
        false => "",
    };
    let mut lines: Vec<String> = a
        .rows
        .iter()
        .filter_map(|r| {
            let (stage, speed) = r.result.thrown()?;
            Some(format!(
                "- **{}**: a body left stage {stage} at {speed:.1} m/s (above {THROWN_SPEED} m/s): a \
                 stone caught and thrown, so its metrics and its time are suspect{}",
                r.run.name,
                left_out(r)
            ))
        })
        .collect();
    lines.extend(a.rows.iter().filter(|r| r.jammed).map(|r| {
        format!(
            "- **{}**: its peak tine force, {:.0} kN, is more than {JAM_FACTOR} times the median \
             of the reference's fills: a stone jammed under or between the tines, which follow \
             their path whatever it takes, so its force and work metrics measure the jam{}",
            r.run.name,
            r.result.reading.values[PEAK_FORCE] / 1e3,
            left_out(r)
        )
    }));
    if !lines.is_empty() {
        let _ = writeln!(
            m,
            "## Runs with a thrown body or jammed tines\n\n{}\n",
            lines.join("\n")
        );
    }
}

fn recommendation(m: &mut String, a: &Analysis) {
    let _ = writeln!(m, "## Recommendation\n");
    let candidates: Vec<&Row> = {
        // a level whose tines jammed is never recommended, whatever its errors
        let mut c: Vec<&Row> = a
            .rows
            .iter()
            .filter(|r| !r.run.is_reference() && !r.jammed)
            .collect();
        c.sort_by(|x, y| a.seconds(x.result).total_cmp(&a.seconds(y.result)));
        c
    };
    let speed = |r: &Row| a.speed_up(r.result);
    let say = |r: Option<&&Row>, what: &str| match r {
        Some(r) => format!(
            "- {what}: **{}** ({}), {:.1}× faster than the reference.",
            r.run.name,
            r.run.level.describe(),
            speed(r)
        ),
        None => format!("- {what}: the reference itself; no cheaper level qualifies."),
    };
    let quick = candidates.iter().find(|r| r.passes(a, QUICK_TOLERANCE));
    let last = candidates.iter().find(|r| r.passes(a, 0.0));
    let _ = writeln!(
        m,
        "{}\n{}\n",
        say(quick, &format!(
            "For a quick design study (every metric within the scatter or within {:.0} % of the reference)",
            100.0 * QUICK_TOLERANCE
        )),
        say(last, "For a final answer (every metric within the scatter)")
    );
    if a.scatter.iter().all(|s| !s.is_finite()) {
        let _ = writeln!(m, "With one seed the scatter is unknown, so no level can be within it; run with --seeds 3.\n");
    }
    let _ = writeln!(
        m,
        "Levels change one knob each (but those named a+b); their speed-ups roughly multiply \
         when knobs are combined, their errors do not simply add: measure a pair with \
         `--levels a+b` (the study's other levels stay in its report) before trusting it.\n"
    );
    let quick: Vec<(&Level, f64, bool)> = candidates
        .iter()
        .map(|r| (&r.run.level, speed(r), r.passes(a, QUICK_TOLERANCE)))
        .collect();
    let tried = |name: &str| a.rows.iter().any(|r| r.run.level.name == name);
    if let Some((pair, speedup)) = untried_pair(&quick, tried) {
        let _ = writeln!(
            m,
            "Worth measuring next: **{pair}**, the fastest quick-study levels of two kinds \
             together (about {speedup:.0}× if their speed-ups multiply): \
             `ballast study fidelity --levels {pair} --out <this study>`.\n"
        );
    }
}

/// The two fastest single-knob levels of different kinds that each pass as
/// a quick design study, joined, with the product of their speed-ups, when
/// `tried` says that pair has not been run. `candidates` are (level,
/// speed-up, passes), fastest first.
fn untried_pair(
    candidates: &[(&Level, f64, bool)],
    tried: impl Fn(&str) -> bool,
) -> Option<(String, f64)> {
    let mut kinds: Vec<(&Level, f64)> = Vec::new();
    for &(level, speedup, passes) in candidates {
        let new_kind = kinds.iter().all(|(k, _)| k.family() != level.family());
        if level.rungs.len() == 1 && new_kind && passes {
            kinds.push((level, speedup));
        }
    }
    let [(first, a), (second, b), ..] = kinds[..] else {
        return None;
    };
    let mut rungs = [first.rungs[0], second.rungs[0]];
    rungs.sort_by_key(|r| super::LADDER.iter().position(|l| l == r));
    let pair = format!("{}+{}", rungs[0].name, rungs[1].name);
    (!tried(&pair)).then_some((pair, a * b))
}

fn cost_table(m: &mut String, a: &Analysis) {
    let _ = writeln!(m, "## Cost\n");
    let _ = writeln!(
        m,
        "| run | changes | spheres | tamping dt, µs | steps | wall time, s | sampled, s | estimated, s | speed-up | M particle-steps/s |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|");
    let seconds = |v: Option<f64>| v.map_or("—".into(), |e| format!("{e:.0}"));
    for r in &a.rows {
        let f = r.result;
        let _ = writeln!(
            m,
            "| {} | {} | {} | {:.3} | {} | {:.0} | {} | {} | {:.2} | {:.2} |",
            r.run.name,
            r.run.level.describe(),
            f.spheres,
            f.tamp_dt * 1e6,
            f.steps(),
            f.wall_seconds(),
            seconds(f.retimed.as_ref().map(Retimed::seconds)),
            seconds(f.estimated_seconds),
            a.speed_up(f),
            f.spheres as f64 * f.steps() as f64 / a.seconds(f) / 1e6
        );
    }
    let threads = rayon::current_num_threads();
    let _ = writeln!(
        m,
        "\nWall time: each run's own, on the worker threads it was given (RAYON_NUM_THREADS, or \
         every core; this report was written with {threads} thread{}), on a machine it may have \
         shared. Sampled: each stage's first {} steps (all of a shorter stage) timed {} times \
         from the state the run saved, every run one after another in one `--retime` call, the \
         median pace times the stage's steps. {} The estimate is the cost model's (`--estimate`) \
         before the run.\n",
        if threads == 1 { "" } else { "s" },
        super::retime::SAMPLE_STEPS,
        super::retime::REPEATS,
        match a.sampled {
            true => "The speed-ups and particle-steps/s are of the sampled times, the reference timed in the same call.",
            false => "The speed-ups and particle-steps/s are of the wall times: not every finished run was sampled in one call (`ballast study fidelity --out <this study> --retime` samples them all).",
        }
    );
}

/// The cost model, and how far its per-step cost is from the sampled one
/// in each stage of each run (these scenes were not among those it was
/// fitted on).
fn cost_model(m: &mut String, a: &Analysis) {
    let _ = writeln!(m, "## Cost model\n");
    let model = crate::run::estimate::FITTED;
    let terms: Vec<String> = crate::run::estimate::TERM_NAMES
        .iter()
        .zip(model.terms())
        .map(|(name, c)| format!("{name} {c:.3e} s"))
        .collect();
    let _ = writeln!(
        m,
        "A step costs, on one thread of the machine `ballast bench --cost` fitted it on, \
         {}, each per unit per step; a probe of a few seconds, cached per machine and build, \
         scales it to the machine and threads an estimate is made for (README, \"What a run \
         costs\"). Steps come from each stage's criteria and its time step.\n",
        terms.join(", ")
    );
    let timed: Vec<(&Row, &Retimed)> = a
        .rows
        .iter()
        .filter_map(|r| Some((r, r.result.retimed.as_ref()?)))
        .collect();
    if timed.is_empty() {
        let _ = writeln!(
            m,
            "No run has been sampled yet, so the model's per-step cost cannot be checked here \
             (`--retime`).\n"
        );
        return;
    }
    let stages: Vec<&str> = timed[0].1.stages.iter().map(|s| s.name.as_str()).collect();
    let _ = writeln!(
        m,
        "The model's seconds per step for the state each stage starts from, over the sampled \
         ones (1 is exact; the study's scenes are held out of the fit):\n"
    );
    let _ = writeln!(m, "| run | {} | whole run |", stages.join(" | "));
    let _ = writeln!(m, "|---|{}---|", "---|".repeat(stages.len()));
    let mut worst: f64 = 1.0;
    for (r, t) in &timed {
        let ratios: Vec<String> = t
            .stages
            .iter()
            .map(|s| {
                let ratio = s.estimated_per_step / s.seconds_per_step;
                worst = worst.max(ratio.max(1.0 / ratio));
                format!("{ratio:.2}")
            })
            .collect();
        let _ = writeln!(
            m,
            "| {} | {} | {:.2} |",
            r.run.name,
            ratios.join(" | "),
            t.model_ratio()
        );
    }
    let _ = writeln!(
        m,
        "\nThe farthest stage is {worst:.2} times off; the model's target is within 1.5 times.\n"
    );
}

fn error_table(m: &mut String, a: &Analysis) {
    let _ = writeln!(m, "## Accuracy\n");
    let _ = writeln!(m, "| metric | reference | scatter |");
    let _ = writeln!(m, "|---|---|---|");
    for (k, metric) in METRICS.iter().enumerate() {
        let _ = writeln!(
            m,
            "| {} ({}) | {} | {} |",
            metric.label,
            if metric.unit.is_empty() {
                "per body"
            } else {
                metric.unit
            },
            show(k, a.reference[k]),
            show(k, a.scatter[k])
        );
    }
    let _ = writeln!(
        m,
        "| tine force history, relative L2 | 0 | {} |\n",
        if a.history_scatter.is_finite() {
            format!("{:.3}", a.history_scatter)
        } else {
            "—".into()
        }
    );
    let mut header = String::from("| run |");
    let mut rule = String::from("|---|");
    for metric in &METRICS {
        let _ = write!(header, " {} |", metric.label);
        rule += "---|";
    }
    let _ = writeln!(m, "{header} tine force L2 |\n{rule}---|");
    for r in a.rows.iter().filter(|r| !r.run.is_reference()) {
        let _ = write!(m, "| {} |", r.run.name);
        for (k, metric) in METRICS.iter().enumerate() {
            let v = verdict(
                r.errors[k],
                a.scatter[k],
                a.reference[k],
                (metric.shown, metric.unit),
            );
            let _ = write!(m, " {v} |");
        }
        let l2 = match r.l2 <= a.history_scatter {
            true => "within the scatter".into(),
            false => format!("{:.3}", r.l2),
        };
        let _ = writeln!(m, " {l2} |");
    }
    m.push('\n');
}

fn template_table(m: &mut String, a: &Analysis) {
    let fits: Vec<&Row> = a
        .rows
        .iter()
        .filter(|r| r.result.template.is_some())
        .collect();
    if fits.is_empty() {
        return;
    }
    let _ = writeln!(m, "## Stone templates\n");
    let _ = writeln!(
        m,
        "| run | spheres per stone | volume error | inertia error |"
    );
    let _ = writeln!(m, "|---|---|---|---|");
    for r in fits {
        let Some(t) = r.result.template else { continue };
        let _ = writeln!(
            m,
            "| {} | {:.1} | {:.1} % | {:.1} % |",
            r.run.name,
            t.members,
            100.0 * t.volume_error,
            100.0 * t.inertia_error
        );
    }
    let _ = writeln!(
        m,
        "\nMeans over the stones the fills name; errors of the sphere union against the stone.\n"
    );
}

fn unfinished(m: &mut String, results: &[RunResult]) {
    let lines: Vec<String> = results
        .iter()
        .filter_map(|r| match &r.state {
            State::Failed(why) => Some(format!(
                "- {} failed: {}",
                r.run.name,
                why.lines().next().unwrap_or("")
            )),
            State::NotApplicable(why) => Some(format!("- {} does not apply: {why}", r.run.name)),
            _ => None,
        })
        .collect();
    if !lines.is_empty() {
        let _ = writeln!(m, "## Levels without a result\n\n{}\n", lines.join("\n"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::fidelity::levels::chosen;

    #[test]
    fn the_peak_force_index_names_the_peak_tine_force() {
        assert_eq!(METRICS[PEAK_FORCE].key, "peak_tine_force");
    }

    #[test]
    fn a_run_whose_peak_tine_force_is_ten_times_the_fills_median_jammed() {
        // the full-scale reference's three fills, then two levels
        let fills = [64e3, 1254e3, 75e3];
        assert_eq!(jammed(&fills, &fills), [false, true, false]);
        assert_eq!(jammed(&[749e3, 751e3, 5e6], &fills), [false, true, true]);
        assert_eq!(jammed(&[1e9], &[]), [false], "no fill, no median");
    }

    #[test]
    fn the_pair_worth_measuring_is_the_fastest_passing_level_of_each_of_two_kinds() {
        let names = ["spheres", "clumps_8", "e_0.1", "dt_0.4", "clumps_16"];
        let levels = chosen(&names.map(String::from)).unwrap();
        let level = |n: &str| levels.iter().find(|l| l.name == n).unwrap();
        // fastest first: spheres fails, clumps_8 and e_0.1 pass, clumps_16 is
        // the same kind as clumps_8 and dt_0.4 slower than both
        let candidates = [
            (level("spheres"), 30.0, false),
            (level("clumps_8"), 4.0, true),
            (level("e_0.1"), 2.5, true),
            (level("clumps_16"), 2.0, true),
            (level("dt_0.4"), 1.8, true),
        ];
        let (pair, speedup) = untried_pair(&candidates, |_| false).unwrap();
        assert_eq!(pair, "clumps_8+e_0.1");
        assert_eq!(speedup, 10.0);
        assert!(untried_pair(&candidates, |n| n == "clumps_8+e_0.1").is_none());
        // one kind alone passes: no pair
        assert!(untried_pair(&candidates[..2], |_| false).is_none());
    }
}
