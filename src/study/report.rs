//! The shape study's report: `report.md` beside the thesis' published
//! figures, `shapes.csv`, `tine_force.csv`, `force_distribution.csv` and PNG
//! charts.

use std::fmt::Write as _;
use std::path::Path;

use super::charts;
use super::metrics::{
    force_distribution, work_over_depth, FinishedStage, GradationResult, StateMetrics,
};
use super::shapes::{
    Setup, COMPACT_MAX_TIME, CRITERIA_EVERY, FREQUENCY, INSERT_SPEED, STAGES, UNBALANCED_RATIO,
};
use crate::io::csv::number;

/// Width and end of the contact force distribution's bins, in mean forces.
const FORCE_BIN: f64 = 0.25;
const FORCE_MAX: f64 = 5.0;

/// Thesis chapter 4: the highest solid fraction and coordination number its
/// spheres and its clumps reached.
const THESIS_SPHERES: (f64, f64) = (0.6335, 6.3);
const THESIS_CLUMPS: (f64, f64) = (0.698, 10.9);

/// Writes every file of the report into `out`.
pub fn write(
    out: &Path,
    setup: &Setup,
    scale: f64,
    results: &[GradationResult],
) -> Result<(), String> {
    let save = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    save("shapes.csv", summary_csv(results))?;
    save("tine_force.csv", tine_csv(results))?;
    save("force_distribution.csv", distribution_csv(results))?;
    draw(out, results)?;
    save("report.md", markdown(setup, scale, results))
}

fn summary_csv(results: &[GradationResult]) -> String {
    let mut text = String::from(
        "gradation,bodies,spheres,dt,settled_solid_fraction,compacted_solid_fraction,\
         settled_union_fraction,compacted_union_fraction,settled_pebble_fraction,\
         compacted_pebble_fraction,settled_coordination,compacted_coordination,settled_contacts,compacted_contacts,\
         settled_wall_contacts,compacted_wall_contacts,tine_force_at_depth,peak_tine_force,\
         settle_seconds,compact_seconds,insert_seconds,settle_sim_seconds,compact_sim_seconds,\
         insert_sim_seconds,thesis_settle_hours,thesis_compact_hours,thesis_insert_hours,\
         settle_ended_by,compact_ended_by,settle_unbalanced_force,compact_unbalanced_force,\
         settled_contact_coordination,compacted_contact_coordination,tine_work,mean_tine_force,\
         insert_dt,tine_depth\n",
    );
    for r in results {
        let (s, c) = (&r.settled, r.compacted.as_ref());
        let compacted = |f: fn(&StateMetrics) -> f64| cell(c.map(f));
        let count = |n: usize| Some(n as f64);
        let mut row: Vec<String> = vec![
            r.run.gradation.name.into(),
            r.bodies.to_string(),
            r.spheres.to_string(),
            number(r.dt),
            number(s.solid.stone),
            compacted(|m| m.solid.stone),
            number(s.solid.union),
            compacted(|m| m.solid.union),
            number(s.solid.pebbles),
            compacted(|m| m.solid.pebbles),
            number(s.coordination),
            compacted(|m| m.coordination),
            s.body_contacts.to_string(),
            cell(c.and_then(|m| count(m.body_contacts))),
            s.wall_contacts.to_string(),
            cell(c.and_then(|m| count(m.wall_contacts))),
            cell(force_at_depth(r)),
            cell(peak_force(r)),
        ];
        let seconds: [fn(&FinishedStage) -> f64; 2] = [|s| s.wall_seconds, |s| s.sim_seconds];
        for of in seconds {
            row.extend((0..STAGES.len()).map(|k| cell(r.stages.get(k).map(of))));
        }
        row.extend(r.run.gradation.thesis_hours.iter().map(|&v| number(v)));
        let ends = &r.stages;
        row.extend((0..2).map(|k| ends.get(k).map_or(String::new(), |e| e.by.name().into())));
        row.extend((0..2).map(|k| cell(ends.get(k).map(|e| e.unbalanced_force))));
        row.push(number(s.contact_coordination));
        row.push(compacted(|m| m.contact_coordination));
        row.push(cell(insertion_work(r)));
        row.push(cell(mean_force(r)));
        row.push(cell(r.insert_dt));
        row.push(cell(depth_reached(r)));
        text += &row.join(",");
        text.push('\n');
    }
    text
}

/// How the settle and compact stages ended: by their criteria, or at their
/// `max_time` with the bed still moving, and how far from rest it was.
fn stage_ends_table(m: &mut String, results: &[GradationResult]) {
    let _ = writeln!(
        m,
        "How the settle and compact stages ended: by their criteria (mean unbalanced force at \
         most {UNBALANCED_RATIO} of the mean contact force, read every {CRITERIA_EVERY} steps), or at their \
         `max_time` (the compact stage's is {COMPACT_MAX_TIME} s) with the bed still moving; \
         the ratio is the one at the end.\n"
    );
    let _ = writeln!(m, "| gradation | settle | compact |");
    let _ = writeln!(m, "|---|---|---|");
    for r in results {
        let ended = |k: usize| match r.stages.get(k) {
            Some(e) => format!("{}, ratio {:.4}", e.by.name(), e.unbalanced_force),
            None => "—".into(),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            r.run.gradation.label,
            ended(0),
            ended(1)
        );
    }
    m.push('\n');
}

/// A CSV cell: empty for what a stage that has not finished would give.
fn cell(value: Option<f64>) -> String {
    value.map_or_else(String::new, number)
}

/// `value` as `show` writes it, or a dash for a stage that has not finished.
fn shown(value: Option<f64>, show: impl Fn(f64) -> String) -> String {
    value.map_or_else(|| "—".into(), show)
}

/// For the clump gradations, the solid fraction counted three ways, and
/// the coordination two. Solid fraction: the
/// table above counts stones by their own volume; the engine simulates
/// their members' union; a count that adds up member spheres counts the
/// overlaps inside each clump twice. The thesis (eq. 5.2) counts each
/// body's volume, a cut clump's share by PFC3D's voxels, without saying
/// which volume its templates carry, so its figure is of the first or the
/// second kind. Coordination: by distinct neighbours, or by member contacts
/// as PFC3D, whose contacts are between pebbles, would count them.
fn clump_counts_tables(m: &mut String, results: &[GradationResult]) {
    let clumps: Vec<&GradationResult> = results.iter().filter(|r| r.spheres > r.bodies).collect();
    if clumps.is_empty() {
        return;
    }
    let _ = writeln!(
        m,
        "Clumps' solid fraction, settled → compacted, counted three ways: by the stones' \
         volume (the table above), by the union of each clump's spheres (the solid the engine \
         simulates; the stones of the first count overlap where the union leaves gaps under \
         their surface), and by its spheres summed (overlaps inside a clump counted twice). \
         The thesis (eq. 5.2) counts each body's volume and a cut clump's share by voxels, \
         so its {:.1} % compares with the first or the second, depending on the volume its \
         clump templates carried, which it does not give.\n",
        100.0 * THESIS_CLUMPS.0
    );
    let _ = writeln!(m, "| gradation | stones | member union | pebbles summed |");
    let _ = writeln!(m, "|---|---|---|---|");
    for r in &clumps {
        let (s, c) = (&r.settled, r.compacted.as_ref());
        let pair = |a: f64, b: Option<f64>| format!("{:.2} % → {}", 100.0 * a, percent(b));
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} |",
            r.run.gradation.label,
            pair(s.solid.stone, c.map(|c| c.solid.stone)),
            pair(s.solid.union, c.map(|c| c.solid.union)),
            pair(s.solid.pebbles, c.map(|c| c.solid.pebbles))
        );
    }
    m.push('\n');
    let _ = writeln!(
        m,
        "Clumps' coordination, settled → compacted, counted two ways: distinct neighbours and \
         walls per stone (the table above), and contacts between member spheres per stone. In \
         PFC3D a contact is between pieces, a clump's pebbles, so two stones touching at three \
         pebble pairs are three contacts; the thesis' {:.1} (eq. 5.3, active contacts per body) \
         compares with the second count if it counted those.\n",
        THESIS_CLUMPS.1
    );
    let _ = writeln!(m, "| gradation | distinct neighbours | member contacts |");
    let _ = writeln!(m, "|---|---|---|");
    for r in &clumps {
        let (s, c) = (&r.settled, r.compacted.as_ref());
        let pair = |a: f64, b: Option<f64>| format!("{a:.2} → {}", shown(b, |v| format!("{v:.2}")));
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            r.run.gradation.label,
            pair(s.coordination, c.map(|c| c.coordination)),
            pair(s.contact_coordination, c.map(|c| c.contact_coordination))
        );
    }
    m.push('\n');
}

/// A fraction in percent with two decimals, or a dash.
fn percent(fraction: Option<f64>) -> String {
    shown(fraction, |f| format!("{:.2} %", 100.0 * f))
}

/// How deep the tine's tip went below the compacted surface, m (less than
/// planned where the bed is too shallow for the floor clearance).
fn depth_reached(r: &GradationResult) -> Option<f64> {
    r.insertion.as_ref()?.last().map(|p| p.0)
}

/// Filtered tine force at the end of the insertion, N.
fn force_at_depth(r: &GradationResult) -> Option<f64> {
    r.insertion.as_ref()?.last().map(|p| p.2)
}

/// Largest filtered tine force, N.
fn peak_force(r: &GradationResult) -> Option<f64> {
    let forces = r.insertion.as_ref()?.iter().map(|p| p.2);
    forces.reduce(f64::max)
}

/// Work of the vertical tine force over the insertion, J.
fn insertion_work(r: &GradationResult) -> Option<f64> {
    r.insertion.as_deref().map(work_over_depth)
}

/// The insertion's work divided by its depth: the mean resistance, N.
fn mean_force(r: &GradationResult) -> Option<f64> {
    let depth = depth_reached(r).filter(|&d| d > 0.0)?;
    insertion_work(r).map(|w| w / depth)
}

fn tine_csv(results: &[GradationResult]) -> String {
    let mut text = String::from("gradation,depth,force_z,force_z_filtered\n");
    for r in results {
        for (d, f, a) in r.insertion.iter().flatten() {
            let _ = writeln!(
                text,
                "{},{},{},{}",
                r.run.gradation.name,
                number(*d),
                number(*f),
                number(*a)
            );
        }
    }
    text
}

fn distribution_csv(results: &[GradationResult]) -> String {
    let mut text = String::from("gradation,state,bin_start,bin_end,share\n");
    for r in results {
        let states = [
            ("settled", Some(&r.settled)),
            ("compacted", r.compacted.as_ref()),
        ];
        for (state, m) in states.into_iter().filter_map(|(s, m)| Some((s, m?))) {
            for (start, share) in force_distribution(&m.forces, FORCE_BIN, FORCE_MAX) {
                let _ = writeln!(
                    text,
                    "{},{state},{},{},{}",
                    r.run.gradation.name,
                    number(start),
                    number(start + FORCE_BIN),
                    number(share)
                );
            }
        }
    }
    text
}

fn draw(out: &Path, results: &[GradationResult]) -> Result<(), String> {
    let label = |r: &GradationResult| r.run.gradation.label.to_string();
    let rows = |f: &dyn Fn(&GradationResult) -> (f64, Option<f64>)| -> Vec<charts::Span> {
        results
            .iter()
            .map(|r| {
                let (a, b) = f(r);
                (label(r), a, b)
            })
            .collect()
    };
    charts::ranges(
        &out.join("solid_fraction.png"),
        "Solid fraction: settled (colour) to compacted (black)",
        "solid fraction, %",
        &rows(&|r| {
            let compacted = r.compacted.as_ref().map(|c| 100.0 * c.solid.stone);
            (100.0 * r.settled.solid.stone, compacted)
        }),
        &[
            ("thesis spheres, highest".into(), 100.0 * THESIS_SPHERES.0),
            ("thesis clumps, highest".into(), 100.0 * THESIS_CLUMPS.0),
        ],
    )?;
    charts::ranges(
        &out.join("coordination.png"),
        "Coordination number: settled (colour) to compacted (black)",
        "contacts per particle",
        &rows(&|r| {
            let compacted = r.compacted.as_ref().map(|c| c.coordination);
            (r.settled.coordination, compacted)
        }),
        &[
            ("thesis spheres, highest".into(), THESIS_SPHERES.1),
            ("thesis clumps, highest".into(), THESIS_CLUMPS.1),
        ],
    )?;
    let total = |m: &StateMetrics| m.contacts() as f64;
    charts::ranges(
        &out.join("contacts.png"),
        "Contacts, particle–particle and particle–wall: settled (colour) to compacted (black)",
        "contacts",
        &rows(&|r| (total(&r.settled), r.compacted.as_ref().map(total))),
        &[],
    )?;
    let tine: Vec<charts::Series> = results
        .iter()
        .filter_map(|r| Some((label(r), r.insertion.as_ref()?)))
        .map(|(l, i)| (l, i.iter().map(|p| (p.0, p.2 / 1000.0)).collect()))
        .collect();
    let tine_charts = [
        (
            "tine_force.png",
            "Vertical force on the tine (averaged over one twist period)",
            charts::Layout::Overlaid,
        ),
        (
            "tine_force_panels.png",
            "Vertical force on the tine, each gradation on its own scale",
            charts::Layout::Stacked,
        ),
    ];
    for (file, title, layout) in tine_charts {
        let axes = ("depth below the compacted surface, m", "force, kN");
        charts::lines(&out.join(file), title, axes, &tine, layout)?;
    }
    let distribution: Vec<charts::Series> = results
        .iter()
        .filter_map(|r| Some((r, r.compacted.as_ref()?)))
        .map(|(r, compacted)| {
            let bins = force_distribution(&compacted.forces, FORCE_BIN, FORCE_MAX);
            let points = bins
                .iter()
                .map(|(s, p)| (s + 0.5 * FORCE_BIN, *p))
                .collect();
            (label(r), points)
        })
        .collect();
    charts::lines(
        &out.join("force_distribution.png"),
        "Contact forces after compaction",
        ("contact force / mean contact force", "share of contacts"),
        &distribution,
        charts::Layout::Overlaid,
    )
}

/// Why reduced-scale insertion forces do not compare with full scale: the
/// particles keep their size while the container shrinks, so a fast tine's
/// force chains reach the rigid floor and wall across fewer particles. A
/// bed of 344 clumps jammed at 1.2 MN; it let the twisting tine in at a
/// few kN only when pushed ten times slower (1 mm per twist instead of 11),
/// and without the twist it jammed at that speed too.
fn reduced_scale_caveat(setup: &Setup) -> String {
    let across = |radius: f64| 2.0 * radius / 0.04;
    format!(
        "At this scale the particles keep their size: the container is {:.1} diameters of 40 mm \
         across, against {:.1} at full scale, so the tine's force chains reach the floor and the \
         wall across fewer particles, and the bed may jam at forces full scale does not see. \
         Compare insertion forces at full scale only.",
        across(setup.radius),
        across(Setup::at(1.0).map_or(setup.radius, |s| s.radius))
    )
}

fn markdown(setup: &Setup, scale: f64, results: &[GradationResult]) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Shape study (thesis chapter 4)\n");
    let _ = writeln!(
        m,
        "{} particles per gradation (scale {scale}), settled in a cylinder of radius {:.3} m, \
         compacted under a {:.1} kg lid with friction 0, then a flat tine twisting ±{:.2} rad at \
         {FREQUENCY} Hz about its shaft pushed up to {:.3} m into the bed at {INSERT_SPEED} m/s (stopping 0.12 m above the floor). \
         Basalt everywhere (Table 4.1: 2750 kg/m³, E 50 GPa, ν 0.2, μ 0.6, damping ratio 0.6), Hertz–Mindlin. \
         Solid fraction and coordination are read in a measurement sphere in the middle of the bed, \
         1.5 diameters clear of the walls, the floor and the surface.\n",
        setup.count,
        setup.radius,
        setup.lid_mass,
        super::shapes::TWIST,
        setup.depth
    );
    let unfinished: Vec<String> = results
        .iter()
        .filter(|r| !r.is_complete())
        .map(|r| {
            let left = &STAGES[r.stages.len()..];
            format!("{} ({})", r.run.gradation.label, left.join(", "))
        })
        .collect();
    if !unfinished.is_empty() {
        let _ = writeln!(
            m,
            "**Not finished yet:** {}. A dash stands for what they will give; \
             `ballast study shapes` with the same options and `--resume` goes on.\n",
            unfinished.join("; ")
        );
    }
    let _ = writeln!(m, "## Compaction, coordination, contacts\n");
    let _ = writeln!(
        m,
        "| gradation | bodies | spheres | solid fraction settled → compacted | coordination settled → compacted | contacts settled → compacted |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|");
    for r in results {
        let (s, c) = (&r.settled, r.compacted.as_ref());
        let _ = writeln!(
            m,
            "| {} | {} | {} | {:.2} % → {} | {:.2} → {} | {} → {} |",
            r.run.gradation.label,
            r.bodies,
            r.spheres,
            100.0 * s.solid.stone,
            percent(c.map(|c| c.solid.stone)),
            s.coordination,
            shown(c.map(|c| c.coordination), |v| format!("{v:.2}")),
            s.contacts(),
            shown(c.map(|c| c.contacts() as f64), |v| format!("{v}"))
        );
    }
    let _ = writeln!(
        m,
        "\nThesis (PFC3D): spheres at most {:.2} % and {:.1}; clumps {:.1} % and {:.1}; \
         compacted clumps have about twice the contacts of spheres.\n",
        100.0 * THESIS_SPHERES.0,
        THESIS_SPHERES.1,
        100.0 * THESIS_CLUMPS.0,
        THESIS_CLUMPS.1
    );
    clump_counts_tables(&mut m, results);
    stage_ends_table(&mut m, results);
    let _ = writeln!(m, "![solid fraction](solid_fraction.png)\n\n![coordination](coordination.png)\n\n![contacts](contacts.png)\n");
    let _ = writeln!(m, "## Tine insertion\n");
    let _ = writeln!(
        m,
        "| gradation | depth reached, m | force at full depth, N | peak force, N | mean force, N | work, J |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|");
    for r in results {
        let force = |f: Option<f64>| shown(f, |v| format!("{v:.1}"));
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} |",
            r.run.gradation.label,
            shown(depth_reached(r), |d| format!("{d:.3}")),
            force(force_at_depth(r)),
            force(peak_force(r)),
            force(mean_force(r)),
            force(insertion_work(r))
        );
    }
    let _ = writeln!(
        m,
        "\nThe forces at full depth and at their peak are averaged over one twist period; the \
         work is the unaveraged vertical force's over the depth (what the insertion drive \
         spends against the bed, the twist's own work not counted), and the mean force is \
         that work over the depth.\n\n\
         Thesis: spheres resist much less, growing linearly with depth; clumps irregularly.\n"
    );
    if scale < 1.0 {
        let _ = writeln!(m, "{}\n", reduced_scale_caveat(setup));
    }
    let _ = writeln!(
        m,
        "![tine force](tine_force.png)\n\n\
         Each gradation on its own force scale (clumps can resist hundreds of times more than \
         spheres, which flattens the spheres' curves on shared axes):\n\n\
         ![tine force per gradation](tine_force_panels.png)\n\n\
         Contact forces after compaction, in bins of {FORCE_BIN} times the mean force; the \
         last bin holds every force from {last} times the mean up:\n\n\
         ![contact forces](force_distribution.png)\n",
        last = FORCE_MAX - FORCE_BIN
    );
    let _ = writeln!(m, "## Wall time\n");
    let _ = writeln!(
        m,
        "| gradation | time step settle / insert, µs | {} | thesis PFC3D hours |",
        STAGES
            .map(|s| format!("{s}: wall s (simulated s)"))
            .join(" | ")
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|");
    for r in results {
        let stages: Vec<String> = (0..STAGES.len())
            .map(|k| match r.stages.get(k) {
                Some(s) => format!("{:.0} ({:.3})", s.wall_seconds, s.sim_seconds),
                None => "—".into(),
            })
            .collect();
        let h = r.run.gradation.thesis_hours;
        let _ = writeln!(
            m,
            "| {} | {:.3} / {} | {} | {} / {} / {} |",
            r.run.gradation.label,
            r.dt * 1e6,
            shown(r.insert_dt, |dt| format!("{:.3}", dt * 1e6)),
            stages.join(" | "),
            h[0],
            h[1],
            h[2]
        );
    }
    let _ =
        writeln!(
        m,
        "\nWall seconds on this machine ({} worker thread{}); the thesis' hours are for its own \
         hardware and stage ends, so compare the ratios between gradations rather than the totals.",
        rayon::current_num_threads(),
        if rayon::current_num_threads() == 1 { "" } else { "s" }
    );
    m
}
