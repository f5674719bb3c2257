//! The reproduced calibration report as Markdown, in the structure of the facility's report:
//! title block, contents, introduction and general setup, every day with its data table and
//! the analyses of that day (numbers printed as the report prints them, uncertainties the
//! report lacks beside them), the thermal analyses, the complete temperature profile, the
//! mathematical description and the nomenclature. Figures are linked as `figures/<name>.svg`;
//! [`super::html`] draws them inline.

mod closing;
mod common;
mod comparison;
mod frequency;
mod linear;
mod numbering;
mod offset;
mod thermal;
mod uncertainty;

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use crate::plan::document::{DayEvent, SectionDoc};
use crate::plan::{Plan, PlannedKind, PlannedStep};
use crate::results::Results;
use closing::MATHEMATICS;
use common::{Context, FigureList, UsedFile};
use numbering::{heading, section_key, section_numbers};

/// The heading of a step's section with its id and the words of its `text`, entered in the
/// contents.
fn step_heading(
    numbers: &BTreeMap<&str, (String, String)>,
    step: &PlannedStep,
    contents: &mut Vec<(usize, String)>,
) -> String {
    let (number, title) = numbers
        .get(step.id.as_str())
        .map_or(("", ""), |(n, t)| (n.as_str(), t.as_str()));
    contents.push((number.split('.').count(), format!("{number} {title}")));
    // A section titled by the step's name (a step with no section of its own) names it once.
    let mut heading_text = if title == step.id {
        heading(number, title)
    } else {
        format!("{} (`{}`)", heading(number, title), step.id)
    };
    for paragraph in &step.text {
        heading_text.push_str("\n\n");
        heading_text.push_str(paragraph);
    }
    heading_text
}

/// The results up front: each thermal fit's polynomials, coefficient by coefficient with its
/// 1σ, and the sensor temperatures it was fitted over; outside them it extrapolates.
fn summary(doc: &mut String, results: &Results) {
    use crate::report::format::precise;
    if results.thermal.is_empty() {
        return;
    }
    let _ = writeln!(
        doc,
        "## Summary of results\n\nThe instrument's temperature calibration: each quantity as `c₀ + c₁·T + …` in the mean sensor temperature `T` [°C]{}, every coefficient with its 1σ.\n\n| fit | quantity | x | y | z | fitted over |\n| --- | --- | --- | --- | --- | --- |",
        if results
            .thermal
            .iter()
            .any(|t| t.temperature_channel.is_some())
        {
            " (or the housekeeping channel that \"fitted over\" names)"
        } else {
            ""
        }
    );
    for fit in &results.thermal {
        let entry = serde_json::to_value(fit).unwrap_or_default();
        let range = crate::results::parameters::thermal_range(results, &entry)
            .map(|[lo, hi]| match &fit.temperature_channel {
                Some(channel) => format!("{lo:.1} … {hi:.1} °C of {channel}"),
                None => format!("{lo:.1} … {hi:.1} °C"),
            })
            .unwrap_or_else(|| "–".to_owned());
        // (key of the 1σ, label, polynomials per axis, decimals of c₀)
        type Row<'a> = (&'a str, &'a str, Option<&'a Vec<Vec<f64>>>, usize);
        let quantities: [Row<'_>; 5] = [
            ("sigma", "σ", fit.sigma.as_ref(), 6),
            (
                "misalignment_deg",
                "ξ_xy, ξ_xz, ξ_yz [deg]",
                fit.misalignment_deg.as_ref(),
                4,
            ),
            ("b_or_ent", "B^or [enT]", fit.b_or_ent.as_ref(), 3),
            ("b_off_ent", "B_off [enT]", fit.b_off_ent.as_ref(), 3),
            ("f3db_hz", "f_3dB [Hz]", fit.f3db_hz.as_ref(), 2),
        ];
        for (key, label, polynomials, decimals) in quantities {
            let Some(polynomials) = polynomials else {
                continue;
            };
            let stds = fit.coefficient_std.get(key);
            let cells: Vec<String> = polynomials
                .iter()
                .enumerate()
                .map(|(axis, coefficients)| {
                    coefficients
                        .iter()
                        .enumerate()
                        .map(|(k, c)| {
                            let digits = decimals + 2 * k;
                            let std = stds
                                .and_then(|s| s.get(axis))
                                .and_then(|s| s.get(k))
                                .map(|s| format!(" ± {}", precise(*s, digits)))
                                .unwrap_or_default();
                            const SUBSCRIPTS: [&str; 6] = ["₀", "₁", "₂", "₃", "₄", "₅"];
                            let k = SUBSCRIPTS.get(k).copied().unwrap_or("ₙ");
                            format!("c{k} {}{std}", precise(*c, digits))
                        })
                        .collect::<Vec<_>>()
                        .join("<br>")
                })
                .collect();
            let _ = writeln!(
                doc,
                "| {} | {label} | {} | {} | {} | {range} |",
                fit.id, cells[0], cells[1], cells[2]
            );
        }
        if let Some(rate) = fit.sample_rate_mean_hz {
            let _ = writeln!(
                doc,
                "| {} | f_s mean [Hz] | {} | | | {range} |",
                fit.id,
                precise(rate, 6)
            );
        }
    }
    doc.push('\n');
}

/// Renders the reproduced report with the seed's structure: title block, contents,
/// introduction, one chapter per day (its events, its data table and the analyses the report
/// gives that day), the combined thermal analyses with the complete temperature profile, the
/// mathematical description and the nomenclature. `figures` lists (name, caption) of every
/// figure drawn; each is linked as `figures/<name>.svg` where its section shows it.
pub fn render_markdown(plan: &Plan, results: &Results, figures: &[(&str, &str)]) -> String {
    let document = &plan.report;
    let channels = super::figures::ChannelNames::of(plan);
    let context = Context {
        plan,
        results,
        sensor_channel: channels.sensor,
        coil_channel: channels.coil,
    };
    let mut figures = FigureList::new(figures);
    let mut body = String::new();
    let mut contents: Vec<(usize, String)> = Vec::new();
    let chapter =
        |out: &mut String, contents: &mut Vec<(usize, String)>, number: &str, title: &str| {
            let depth = number.split('.').count();
            contents.push((depth, format!("{number} {title}")));
            let _ = writeln!(out, "{}\n", heading(number, title));
        };
    let out = &mut body;

    // Introduction and general setup.
    chapter(out, &mut contents, "1", "Introduction");
    if let Some((facility, report)) = &document.facility {
        let _ = writeln!(
            out,
            "Facility: {facility}{}\n",
            report
                .as_ref()
                .map(|r| format!(" (calibrated as described in {r})"))
                .unwrap_or_default()
        );
    }
    if let Some((sensor, electronics)) = &document.parts {
        let _ = writeln!(
            out,
            "Part identification: sensor {sensor}, electronics {electronics}\n"
        );
    }
    if !document.personnel.is_empty() {
        let _ = writeln!(out, "Key personnel:\n");
        for (name, role) in &document.personnel {
            let _ = writeln!(out, "- {name}: {}", role.as_deref().unwrap_or(""));
        }
        let _ = writeln!(out);
    }
    if !document.notes.is_empty() {
        let _ = writeln!(out, "General setup:\n");
        for n in &document.notes {
            let _ = writeln!(out, "- {n}");
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "Mounting positions (`R_nom` derived from the axis mapping):\n"
    );
    for p in &document.positions {
        let _ = writeln!(
            out,
            "- Position {}{}: {}{}",
            p.name,
            p.title
                .as_ref()
                .map(|t| format!(" — {t}"))
                .unwrap_or_default(),
            p.mapping,
            match p.elevation_azimuth_deg {
                Some((e, a)) => format!(". Elevation = {e}°, Azimuth = {a}°"),
                None => String::new(),
            }
        );
    }
    let _ = writeln!(out);

    // The analyses the report gives a section of its own, by chapter.
    let mut own: Vec<_> = plan
        .steps
        .iter()
        .filter(|s| s.file().is_some() && plan.reports_separately(s))
        .collect();
    let thermal: Vec<&PlannedStep> = plan.steps.iter().filter(|s| s.file().is_none()).collect();
    let words = document.wording.words();
    let numbers = section_numbers(document, &own, &thermal);
    // An automatic heading whose number the campaign gives one of its own sections keeps its
    // title but loses its number, so that no number is printed twice (`check` warns of it).
    let taken: BTreeSet<&str> = numbers
        .values()
        .map(|(n, _)| n.as_str())
        .chain(
            document
                .days
                .iter()
                .flat_map(|d| &d.sections)
                .map(|s| s.number.as_str()),
        )
        .collect();
    let layout = crate::plan::document::Layout::new(
        document.days.len(),
        !thermal.is_empty(),
        words,
        taken.iter().copied(),
    );
    let automatic =
        |out: &mut String, contents: &mut Vec<(usize, String)>, number: &str, title: &str| {
            if taken.contains(number) {
                let depth = number.split('.').count();
                contents.push((depth, title.to_string()));
                let _ = writeln!(out, "{} {title}\n", "#".repeat((depth + 1).min(4)));
            } else {
                chapter(out, contents, number, title);
            }
        };
    let number_of = |s: &PlannedStep| -> Vec<u32> {
        numbers
            .get(s.id.as_str())
            .map_or_else(|| vec![u32::MAX], |(n, _)| section_key(Some(n)))
    };
    own.sort_by_key(|s| number_of(s));
    let measurement_section = |out: &mut String,
                               contents: &mut Vec<(usize, String)>,
                               figures: &mut FigureList,
                               step: &PlannedStep| {
        let title = step_heading(&numbers, step, contents);
        let rows = step
            .files()
            .into_iter()
            .map(|f| {
                let row = document
                    .days
                    .iter()
                    .flat_map(|d| &d.rows)
                    .find(|r| r.file == f);
                (
                    f,
                    row.map(|r| r.program.as_str()),
                    row.and_then(|r| r.remark.as_deref()),
                )
            })
            .collect();
        let used = UsedFile {
            words,
            parameter: step.parameter_file.as_deref(),
            rows,
            facility: match &step.kind {
                PlannedKind::Linear { facility, .. } => Some(facility),
                _ => None,
            },
        };
        if let Some(r) = results.linear.iter().find(|r| r.id == step.id) {
            linear::linear_section(out, &title, &used, r);
        } else if let Some(r) = results.offset.iter().find(|r| r.id == step.id) {
            offset::offset_section(out, &title, &used, r);
        } else if let Some(r) = results.frequency.iter().find(|r| r.id == step.id) {
            let setup = match &step.kind {
                PlannedKind::Frequency { setup, .. } => Some(setup),
                _ => None,
            };
            frequency::frequency_section(out, &title, &used, r, setup);
        } else {
            let _ = writeln!(
                out,
                "{title}\n\nNot computed: see \"Steps that could not be computed\".\n"
            );
        }
        figures.place_rest(out, &step.id);
    };

    // Days.
    for (k, day) in document.days.iter().enumerate() {
        let number = (k + 2).to_string();
        chapter(
            out,
            &mut contents,
            &number,
            &format!("Measurements on {}", day.date),
        );
        for (time, event) in &day.events {
            let at = time.as_ref().map(|t| format!("{t}: ")).unwrap_or_default();
            let line = match event {
                DayEvent::Note(n) => n.clone(),
                DayEvent::Readings(r) => format!(
                    "Thermistors: {}",
                    r.iter()
                        .map(|(channel, c)| format!("{channel} = {c}°C"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                DayEvent::Target(c) => format!("Temperature set-point {c} °C"),
                DayEvent::TargetOff => "Heating and cooling switched off".to_string(),
                DayEvent::Position(p) => format!("Sensor in position {p}"),
                DayEvent::Phase => "Phase settings changed".to_string(),
            };
            let _ = writeln!(out, "- {at}{line}");
        }
        let _ = writeln!(out);
        if layout.data_numbered {
            automatic(out, &mut contents, &format!("{number}.1"), "Data");
        } else {
            // Unnumbered: every number of the chapter is the campaign's.
            contents.push((2, "Data".to_string()));
            let _ = writeln!(out, "### Data\n");
        }
        let _ = writeln!(out, "{}\n| --- | --- | --- |", words.data_columns);
        for row in &day.rows {
            let remark = row
                .remark
                .clone()
                .or_else(|| row.no_data.as_ref().map(|r| format!("no data: {r}")))
                .or_else(|| row.assumed.as_ref().map(|r| format!("assumed: {r}")))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "| {} | {} | {} |",
                common::code(&row.file),
                common::cell(&row.program),
                common::cell(&remark)
            );
        }
        let _ = writeln!(out);
        // The day's own sections and its analyses, in the order of their numbers.
        let chapter_number = (k + 2) as u32;
        let mut items: Vec<(Vec<u32>, Option<&SectionDoc>, Option<&PlannedStep>)> = own
            .iter()
            .filter(|s| number_of(s).first() == Some(&chapter_number))
            .map(|s| (number_of(s), None, Some(*s)))
            .collect();
        for section in &day.sections {
            items.push((section_key(Some(&section.number)), Some(section), None));
        }
        items.sort_by(|a, b| a.0.cmp(&b.0));
        for (_, section, step) in items {
            if let Some(section) = section {
                chapter(out, &mut contents, &section.number, &section.title);
                for paragraph in &section.paragraphs {
                    let _ = writeln!(out, "{paragraph}\n");
                }
            }
            if let Some(step) = step {
                measurement_section(out, &mut contents, &mut figures, step);
            }
        }
    }

    // Combined measurements: the thermal analyses and the complete temperature profile.
    let combined = layout.combined;
    let day_chapters = 2..combined;
    let elsewhere: Vec<_> = own
        .iter()
        .filter(|s| {
            !number_of(s)
                .first()
                .is_some_and(|c| day_chapters.contains(c))
        })
        .collect();
    let period = match (document.days.first(), document.days.last()) {
        (Some(a), Some(b)) if a.date != b.date => format!(" from {} – {}", a.date, b.date),
        (Some(a), _) => format!(" of {}", a.date),
        _ => String::new(),
    };
    chapter(
        out,
        &mut contents,
        &combined.to_string(),
        &format!("Combined Measurements{period}"),
    );
    // The measurement steps of no day's chapter, then the thermal fits (under the thermal
    // analysis where the wording has one); in plain words all of them in the order of their
    // numbers.
    let mut combined_steps: Vec<(&PlannedStep, bool)> = elsewhere
        .into_iter()
        .map(|s| (*s, false))
        .chain(thermal.iter().map(|s| (*s, true)))
        .collect();
    if layout.thermal_analysis.is_none() {
        combined_steps.sort_by_key(|(s, _)| number_of(s));
    }
    let profile_number = layout.profile.clone();
    let mut thermal_analysis = layout.thermal_analysis.as_deref();
    for (step, is_thermal) in combined_steps {
        if !is_thermal {
            measurement_section(out, &mut contents, &mut figures, step);
            continue;
        }
        if let Some(number) = thermal_analysis.take() {
            automatic(out, &mut contents, number, "Thermal-Analysis");
        }
        let title = step_heading(&numbers, step, &mut contents);
        match results.thermal.iter().find(|r| r.id == step.id) {
            Some(r) => thermal::thermal_section(
                out,
                &title,
                step.parameter_file.as_deref(),
                r,
                &context,
                &mut figures,
            ),
            None => {
                let _ = writeln!(
                    out,
                    "{title}\n\nNot computed: see \"Steps that could not be computed\".\n"
                );
            }
        }
    }
    automatic(
        out,
        &mut contents,
        &profile_number,
        "Complete Temperature Profile",
    );
    let _ = writeln!(
        out,
        "The complete thermal cycle of the sensor with all cooling and heating phases: the nominal set-points in green, the sensor temperature measured in every file this run read in red, and the thermistor readings the campaign logs as circles. Between the files the recorder's temperature is not part of the data.\n"
    );
    figures.place(out, "complete", "temperature-profile");
    if !results.failures.is_empty() {
        let _ = writeln!(out, "**Steps that could not be computed**\n");
        for f in &results.failures {
            let _ = writeln!(
                out,
                "- `{}`{}: {}",
                f.step,
                f.file
                    .as_deref()
                    .map(|x| format!(" (`{x}`)"))
                    .unwrap_or_default(),
                f.error
            );
        }
        let _ = writeln!(out);
    }
    automatic(
        out,
        &mut contents,
        &layout.mathematics,
        "Mathematical Description of the Calibration",
    );
    let _ = writeln!(out, "{MATHEMATICS}");
    automatic(out, &mut contents, &layout.nomenclature, "Nomenclature");
    let _ = writeln!(out, "| Item | Meaning |\n| --- | --- |");
    for (item, meaning) in closing::nomenclature(plan) {
        let _ = writeln!(out, "| {item} | {meaning} |");
    }
    let _ = writeln!(out);
    // After the report's own chapters, so that their numbers stay the printed ones.
    let comparison_number = layout.next_chapter.to_string();
    if !results.comparison.is_empty() {
        automatic(
            out,
            &mut contents,
            &comparison_number,
            "Comparison with the Printed Report",
        );
        comparison::comparison_chapter(out, results);
    }
    if uncertainty::has_chapter(results, plan.facility.as_ref()) {
        let number = (layout.next_chapter + u32::from(!results.comparison.is_empty())).to_string();
        automatic(out, &mut contents, &number, "The Parts of the Uncertainty");
        uncertainty::uncertainty_chapter(out, results, plan.facility.as_ref());
    }

    // Title block, contents, then the body.
    let mut doc = String::new();
    let _ = writeln!(doc, "# {}\n", plan.name);
    if let Some(d) = &document.id {
        let _ = writeln!(
            doc,
            "**{}** · Issue {} · Revision {}{}\n",
            d.id,
            d.issue.map_or("–".to_string(), |v| v.to_string()),
            d.revision.map_or("–".to_string(), |v| v.to_string()),
            d.date
                .as_ref()
                .map(|v| format!(" · {v}"))
                .unwrap_or_default()
        );
    }
    for a in &document.authors {
        let _ = writeln!(doc, "{a}  ");
    }
    for i in &document.institute {
        let _ = writeln!(doc, "{i}  ");
    }
    let _ = writeln!(
        doc,
        "\n_Reproduced by fluxcamp from {} (campaign sha256 `{}`)._\n",
        results.campaign.data_source, results.campaign.source_sha256
    );
    match &results.campaign.data {
        Some(crate::data::source::Provenance::Twin { name, seed }) => {
            let _ = writeln!(
                doc,
                "> **Simulated data.** Every number in this report was computed from the digital twin \"{name}\" (seed {seed}), not from measurements. It shows what the campaign's method gives; it calibrates no instrument.\n"
            );
        }
        Some(p @ crate::data::source::Provenance::SimulatedFiles { .. }) => {
            let _ = writeln!(
                doc,
                "> **Simulated data.** The measurement files this report was computed from were written by the {}, as their headers say, not recorded. It shows what the campaign's method gives; it calibrates no instrument.\n",
                p.simulated_by().unwrap_or_default()
            );
        }
        _ => {}
    }
    summary(&mut doc, results);
    if let Some(line) = comparison::summary_line(results, &comparison_number) {
        let _ = writeln!(doc, "{line}");
    }
    if !results.failures.is_empty() {
        let _ = writeln!(
            doc,
            "**{} step(s) could not be computed**; they are listed at the end of section {profile_number}, and every result that needs them says so.\n",
            results.failures.len()
        );
    }
    let _ = writeln!(doc, "## Contents\n");
    for (depth, line) in &contents {
        let _ = writeln!(doc, "{}- {line}", "  ".repeat(depth.saturating_sub(1)));
    }
    let _ = writeln!(doc);
    doc.push_str(&body);
    doc
}
