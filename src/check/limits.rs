//! The engine's limits ([`crate::engine::limits`]) applied to the campaign's declarations: a
//! step that the engine would refuse at run time, whatever the data, is an error here, on the
//! declaration that makes it so.
//!
//! The trend order and the thermal order are range-checked where they are read (lowering and
//! the thermal rules); this module checks what needs a step and its program together.

use crate::diagnostic::Diagnostic;
use crate::engine::CoilAxis;
use crate::engine::frequency::{Normalisation, PLATEAU_FREQUENCIES};
use crate::engine::limits::{
    FREQUENCY_SETTLE_S, MAX_PROGRAM_DURATION_S, MAX_PROGRAM_STEPS, MAX_RECORDING_SAMPLES,
    MIN_CYCLES, MIN_SEGMENT_SAMPLES, OFFSET_SETTLE_S, linear_min_samples, segment_limit,
};
use crate::syntax::{Campaign, Program, ProgramKind, Quantity, Spanned, StepKind};

/// Number of field blocks a linearity program plays: a zero block first, then every level on
/// every axis (with both signs where written with `±`), each followed by a zero block when the
/// program zeroes between steps, and a closing zero block when it does not.
pub fn linearity_blocks(program: &Program) -> Option<usize> {
    let steps = if program.vectors.is_empty() {
        let levels = program.levels.as_ref()?;
        // Saturating: a count beyond any program is refused, never allocated.
        let count = levels.count()?;
        let axes = if program.axes.is_empty() {
            3
        } else {
            program.axes.len()
        };
        axes.saturating_mul(count)
    } else {
        program.vectors.len()
    };
    Some(if program.zero_between.is_some() {
        1 + 2 * steps
    } else {
        2 + steps
    })
}

/// A number of seconds rounded to a microsecond, for messages and for counting samples
/// without a float's tail (1 s − 0.9 s is 0.1 s, not 0.09999999999999998 s).
fn round6(seconds: f64) -> f64 {
    (seconds * 1e6).round() / 1e6
}

/// Whole samples in `seconds` at `rate_hz`.
fn whole_samples(seconds: f64, rate_hz: f64) -> usize {
    (round6(seconds) * rate_hz + 1e-9).floor().max(0.0) as usize
}

/// The field steps a program plays and how long it records \[s\], where it says.
fn program_length(program: &Program) -> Option<(usize, f64)> {
    let dwell = program.dwell.as_ref()?.value.value;
    let steps = match program.kind.value {
        ProgramKind::Linearity => linearity_blocks(program)?,
        ProgramKind::Offset => program.visits.len(),
        ProgramKind::Frequency => program.frequencies.len(),
        ProgramKind::ZeroField => return None,
    };
    Some((steps, steps as f64 * dwell))
}

/// Checks every program against the longest recording the engine and the twin take.
fn check_programs(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    for program in &c.programs {
        let Some((steps, duration_s)) = program_length(program) else {
            continue;
        };
        if steps > MAX_PROGRAM_STEPS || duration_s > MAX_PROGRAM_DURATION_S {
            let mut d = Diagnostic::error(
                "camp::program::too_long",
                format!(
                    "{} would play {steps} steps over {:.0} h; a program records at most {MAX_PROGRAM_STEPS} steps and {:.0} h",
                    program.name.value,
                    duration_s / 3600.0,
                    MAX_PROGRAM_DURATION_S / 3600.0
                ),
            )
            .label(program.name.span, "this program");
            if let Some(levels) = &program.levels {
                d = d.label(levels.span, "its levels");
            }
            if let Some(dwell) = &program.dwell {
                d = d.label(dwell.span, "its dwell per step");
            }
            diags.push(d.help(
                "check the levels, the step and the dwell: the report's programs last minutes",
            ));
        }
    }
}

/// `None` where `fields` span the three coil axes (a linear fit can determine `Φ` from them);
/// otherwise the coil axes no field has a component on, none where they lie in one plane.
fn unexcited_axes(fields: &[nalgebra::Vector3<f64>]) -> Option<Vec<String>> {
    let scatter: nalgebra::Matrix3<f64> = fields.iter().map(|v| v * v.transpose()).sum();
    let eigen = scatter.symmetric_eigenvalues();
    let (smallest, largest) = (eigen.min(), eigen.max());
    if largest > 0.0 && smallest > 1e-6 * largest {
        return None;
    }
    Some(
        CoilAxis::ALL
            .into_iter()
            .filter(|a| fields.iter().all(|v| v[a.index()] == 0.0))
            .map(|a| a.to_string())
            .collect(),
    )
}

/// A linear step on a program of field vectors that do not span the three coil axes
/// (`camp::step::axis_not_excited`): `Φ` has a column no field determines.
fn check_vectors_excite(
    step: &crate::syntax::Step,
    file_span: crate::syntax::Span,
    program: &Program,
    diags: &mut Vec<Diagnostic>,
) {
    let vectors: Vec<nalgebra::Vector3<f64>> = program
        .vectors
        .iter()
        .map(|v| nalgebra::Vector3::from(v.value))
        .collect();
    let Some(unexcited) = unexcited_axes(&vectors) else {
        return;
    };
    let what = if unexcited.is_empty() {
        "its field vectors lie in one plane".to_owned()
    } else {
        format!("{} never carries a field", unexcited.join(" and "))
    };
    let (first, last) = (
        &program.vectors[0],
        &program.vectors[program.vectors.len() - 1],
    );
    diags.push(
        Diagnostic::error(
            "camp::step::axis_not_excited",
            format!(
                "`{}` cannot determine Φ: {what} in {}",
                step.name.value, program.name.value
            ),
        )
        .label(file_span, "recorded with that program")
        .label(first.span.to(last.span), "the fields it plays")
        .help("a linear calibration needs fields along all three coil axes: turn the field in a second plane, like `rotate 2000 nT in Y_c Z_c step 30 deg`"),
    );
}

/// A linear step whose program, at its rate, leaves fewer settled samples than its offset
/// trend needs (`camp::step::too_few_samples`).
fn check_linear_samples(
    step: &crate::syntax::Step,
    file: &Spanned<String>,
    own: &crate::syntax::LinearSettings,
    defaults: Option<&crate::syntax::LinearSettings>,
    program: &Program,
    rate_hz: Option<f64>,
    diags: &mut Vec<Diagnostic>,
) {
    let settings = own.merged(defaults);
    if let (Some(rate), Some(blocks), Some(dwell), Some(order)) = (
        rate_hz,
        linearity_blocks(program),
        program.dwell.as_ref(),
        settings.trend_order.as_ref(),
    ) {
        let settle_s = settings.settle.as_ref().map_or(0.0, |s| s.value.value);
        let settled_s = round6(dwell.value.value - settle_s);
        let needed = linear_min_samples(order.value.max(0) as usize);
        let available = blocks * whole_samples(settled_s, rate);
        if settled_s > 0.0 && available < needed {
            diags.push(
                    Diagnostic::error(
                        "camp::step::too_few_samples",
                        format!(
                            "`{}` would fit {available} samples, but an offset trend of order {} needs at least {needed}",
                            step.name.value, order.value
                        ),
                    )
                    .label(file.span, format!("{blocks} blocks of {settled_s} s at {rate} Hz"))
                    .label(dwell.span, "the program's dwell")
                    .help("dwell longer, settle for less, or lower the trend order"),
                );
        }
    }
}

/// A program within its own limits may still record more samples than any file holds at a
/// high rate: the twin would refuse it and the analyses could not hold it
/// (`camp::step::too_many_samples`). False when the recording is too long.
fn recording_fits(
    step: &crate::syntax::Step,
    file: &Spanned<String>,
    program: &Program,
    rate_hz: Option<f64>,
    diags: &mut Vec<Diagnostic>,
) -> bool {
    if let (Some(rate), Some((_, duration_s))) = (rate_hz, program_length(program))
        && duration_s * rate > MAX_RECORDING_SAMPLES as f64
    {
        diags.push(
                Diagnostic::error(
                    "camp::step::too_many_samples",
                    format!(
                        "`{}` would read at least {:.1e} samples ({} lasts {:.0} s at {rate} Hz); a recording holds at most {MAX_RECORDING_SAMPLES}",
                        step.name.value,
                        duration_s * rate,
                        program.name.value,
                        duration_s
                    ),
                )
                .label(file.span, "recorded with that program")
                .help("check the sample rate of the instrument or of the step's mode, and the program's dwell and steps"),
            );
        return false;
    }
    true
}

/// The runs of a linear step over several files that together leave a coil axis without
/// field, or whose fields lie in one plane (`camp::step::axis_not_excited`): each run may
/// drive one axis only, but `Φ` needs all three from the runs together.
fn check_runs_excite(
    step: &crate::syntax::Step,
    runs: &[(&Spanned<String>, &Program)],
    diags: &mut Vec<Diagnostic>,
) {
    let mut directions: Vec<nalgebra::Vector3<f64>> = Vec::new();
    for (_, program) in runs {
        if program.vectors.is_empty() {
            let axes: Vec<CoilAxis> = if program.axes.is_empty() {
                CoilAxis::ALL.to_vec()
            } else {
                program.axes.iter().map(|a| a.value).collect()
            };
            directions.extend(axes.iter().map(|a| nalgebra::Vector3::ith(a.index(), 1.0)));
        } else {
            directions.extend(
                program
                    .vectors
                    .iter()
                    .map(|v| nalgebra::Vector3::from(v.value)),
            );
        }
    }
    let Some(unexcited) = unexcited_axes(&directions) else {
        return;
    };
    let what = if unexcited.is_empty() {
        "their fields lie in one plane".to_owned()
    } else {
        format!(
            "{} never carries a field in any of them",
            unexcited.join(" and ")
        )
    };
    let mut d = Diagnostic::error(
        "camp::step::axis_not_excited",
        format!(
            "`{}` cannot determine Φ from its {} runs: {what}",
            step.name.value,
            runs.len()
        ),
    );
    for (file, program) in runs {
        d = d.label(file.span, format!("recorded with {}", program.name.value));
    }
    diags.push(d.help(
        "the runs of one calibration together need fields along all three coil axes: add the run that drives the missing axis",
    ));
}

/// Checks every measurement step against the engine's limits.
pub fn check_limits(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    check_programs(c, diags);
    let defaults = c.linear_defaults.as_ref();
    let program_of_file = |file: &str| c.program_of_file(file);
    for step in &c.steps {
        let Some(file) = step.kind.file() else {
            continue;
        };
        // The step's mode's rate, or the instrument's.
        let rate_hz = c
            .instrument
            .as_ref()
            .and_then(|i| i.rate_of(&step.part))
            .filter(|r| r.is_finite() && *r > 0.0);
        if let StepKind::Linear(own) = &step.kind
            && own.files.len() > 1
        {
            let runs: Vec<(&Spanned<String>, &Program)> = own
                .files
                .iter()
                .filter_map(|f| Some((f, program_of_file(&f.value)?)))
                .collect();
            let mut fits = true;
            for (file, program) in &runs {
                if !recording_fits(step, file, program, rate_hz, diags) {
                    fits = false;
                    continue;
                }
                if program.kind.value == ProgramKind::Linearity {
                    check_linear_samples(step, file, own, defaults, program, rate_hz, diags);
                }
            }
            let linearity: Vec<(&Spanned<String>, &Program)> = runs
                .into_iter()
                .filter(|(_, p)| p.kind.value == ProgramKind::Linearity)
                .collect();
            if fits && linearity.len() == own.files.len() {
                check_runs_excite(step, &linearity, diags);
            }
            continue;
        }
        let Some(program) = program_of_file(&file.value) else {
            continue;
        };
        if !recording_fits(step, file, program, rate_hz, diags) {
            continue;
        }
        match (&step.kind, program.kind.value) {
            (StepKind::Linear(own), ProgramKind::Linearity) if !program.vectors.is_empty() => {
                check_vectors_excite(step, file.span, program, diags);
                check_linear_samples(step, file, own, defaults, program, rate_hz, diags);
            }
            (StepKind::Linear(own), ProgramKind::Linearity) => {
                let missing: Vec<CoilAxis> = CoilAxis::ALL
                    .into_iter()
                    .filter(|a| {
                        !program.axes.is_empty() && !program.axes.iter().any(|p| p.value == *a)
                    })
                    .collect();
                if !missing.is_empty() {
                    let names: Vec<String> = missing.iter().map(|a| a.to_string()).collect();
                    let mut d = Diagnostic::error(
                        "camp::step::axis_not_excited",
                        format!(
                            "`{}` cannot determine Φ: {} never carries a field in {}",
                            step.name.value,
                            names.join(" and "),
                            program.name.value
                        ),
                    )
                    .label(file.span, "recorded with that program");
                    if let (Some(first), Some(last)) = (program.axes.first(), program.axes.last()) {
                        d = d.label(first.span.to(last.span), "the axes it steps");
                    }
                    diags.push(d.help(
                        "a linear calibration needs field steps on all three coil axes, like `axes X_c Y_c Z_c`",
                    ));
                }
                check_linear_samples(step, file, own, defaults, program, rate_hz, diags);
            }
            (StepKind::Offset(settings), ProgramKind::Offset) => {
                // The `position` column of a measurement file is a number: an offset analysis
                // can find only positions named by one.
                let unnumbered = settings
                    .pairs
                    .iter()
                    .flat_map(|p| [&p.normal, &p.turned])
                    .chain(&program.visits)
                    .find(|name| name.value.parse::<i64>().is_err());
                if let Some(name) = unnumbered {
                    diags.push(
                        Diagnostic::error(
                            "camp::offset::unnumbered_position",
                            format!(
                                "position `{}` has no number, but a measurement file records the position of every sample by its number",
                                name.value
                            ),
                        )
                        .label(name.span, "named, not numbered")
                        .label(file.span, "analysed here")
                        .help("number the positions an offset program visits, as the report does: `position 2 \"Turned\" { … }`"),
                    );
                }
                let settle_s = settings
                    .settle
                    .as_ref()
                    .map_or(OFFSET_SETTLE_S, |q| q.value.value);
                if let Some(dwell) = &program.dwell
                    && dwell.value.value <= settle_s
                {
                    let mut d = Diagnostic::error(
                        "camp::step::settle_too_long",
                        format!(
                            "an offset calculation drops the first {settle_s} s in every position, which leaves nothing of {}'s {} s",
                            program.name.value, dwell.value.value
                        ),
                    )
                    .label(dwell.span, "the program's dwell per position")
                    .label(file.span, "analysed here");
                    if let Some(settle) = &settings.settle {
                        d = d.label(settle.span, "dropped after every turn");
                    }
                    diags.push(d.help(format!(
                        "the box is turned by hand and the sensor needs time to come to rest ({OFFSET_SETTLE_S} s unless the step says `settle`); dwell longer than the settle in each position"
                    )));
                }
            }
            (StepKind::Frequency(settings), ProgramKind::Frequency) => {
                let (Some(rate), Some(dwell)) = (rate_hz, program.dwell.as_ref()) else {
                    continue;
                };
                if program.frequencies.is_empty() {
                    continue;
                }
                let settle_s = settings
                    .settle
                    .as_ref()
                    .map_or(FREQUENCY_SETTLE_S, |q| q.value.value);
                let samples = whole_samples(dwell.value.value - settle_s, rate);
                let usable = program
                    .frequencies
                    .iter()
                    .filter(|f| segment_limit(f.value.value, rate, samples).is_none())
                    .count();
                let mut lowest: Vec<&Spanned<Quantity>> = program.frequencies.iter().collect();
                lowest.sort_by(|a, b| a.value.value.total_cmp(&b.value.value));
                let normalisation = settings
                    .normalise
                    .as_ref()
                    .map_or_else(Normalisation::default, |n| n.value);
                match normalisation {
                    Normalisation::Lowest(n) => lowest.truncate(n),
                    Normalisation::At(f_hz) => {
                        lowest.retain(|f| (f.value.value - f_hz).abs() <= 1e-6 * f_hz);
                        if lowest.is_empty() {
                            let n = settings.normalise.as_ref().expect("declared");
                            diags.push(
                                Diagnostic::error(
                                    "camp::frequency::no_reference",
                                    format!(
                                        "the response is normalised at {f_hz} Hz, which {} does not play",
                                        program.name.value
                                    ),
                                )
                                .label(n.span, "normalised here")
                                .label(file.span, "analysed here")
                                .help(format!(
                                    "name one of its frequencies, well below the corner (a boxcar recorder's lies near 0.443 × the rate, {:.1} Hz), or write `normalise lowest {PLATEAU_FREQUENCIES}`",
                                    0.443 * rate
                                )),
                            );
                            continue;
                        }
                    }
                }
                let nyquist_hz = rate / 2.0;
                let normalised_to = crate::engine::frequency::normalisation_text(normalisation);
                let above_nyquist = lowest.iter().find(|f| f.value.value >= nyquist_hz);
                if above_nyquist.is_none() {
                    sweep_against_corner(diags, settings, program, &lowest, rate, samples, file);
                }
                if let Some(above) = above_nyquist {
                    let mut d = Diagnostic::error(
                        "camp::frequency::no_plateau",
                        format!(
                            "{} cannot give a corner frequency: the response is normalised to {normalised_to}, and {} Hz among them lies above Nyquist ({nyquist_hz} Hz)",
                            program.name.value, above.value.value
                        ),
                    )
                    .label(above.span, "above Nyquist, where the response has already fallen");
                    for f in lowest.iter().filter(|f| f.span != above.span) {
                        d = d.label(f.span, "normalised to this too");
                    }
                    diags.push(
                        d.label(file.span, "analysed here").help(format!(
                            "play at least {PLATEAU_FREQUENCIES} frequencies well below the corner (a boxcar recorder's lies near 0.443 × the rate, {:.1} Hz); frequencies above Nyquist may stay for the response there",
                            0.443 * rate
                        )),
                    );
                }
                if usable == 0 {
                    let first = &program.frequencies[0];
                    let last = &program.frequencies[program.frequencies.len() - 1];
                    diags.push(
                        Diagnostic::error(
                            "camp::frequency::no_usable_segment",
                            format!(
                                "no frequency of {} can give the sampling frequency at {rate} Hz",
                                program.name.value
                            ),
                        )
                        .label(first.span.to(last.span), "each is too short, near a multiple of the rate, or at Nyquist")
                        .label(dwell.span, format!("{samples} samples per frequency after the {settle_s} s settle"))
                        .label(file.span, "analysed here")
                        .help(format!(
                            "a segment needs at least {MIN_SEGMENT_SAMPLES} samples and {MIN_CYCLES} cycles of its alias, away from multiples of {rate} Hz and from Nyquist ({} Hz)",
                            rate / 2.0
                        )),
                    );
                }
            }
            _ => {}
        }
    }
}

/// What a frequency sweep can say of a boxcar recorder's corner (0.443 × the rate): a plateau
/// where the response has already fallen by more than the analysis notes
/// ([`PLATEAU_FALL_NOTED`](crate::engine::frequency::PLATEAU_FALL_NOTED)), and a sweep whose
/// usable frequencies stop before the corner.
fn sweep_against_corner(
    diags: &mut Vec<Diagnostic>,
    settings: &crate::syntax::FrequencySettings,
    program: &crate::syntax::Program,
    plateau: &[&Spanned<Quantity>],
    rate_hz: f64,
    samples: usize,
    file: &Spanned<String>,
) {
    let corner_hz = crate::engine::frequency::BOXCAR_CORNER_PER_RATE * rate_hz;
    let fall = plateau
        .iter()
        .map(|f| crate::engine::frequency::boxcar_fall(f.value.value, corner_hz))
        .sum::<f64>()
        / plateau.len().max(1) as f64;
    if fall > crate::engine::frequency::PLATEAU_FALL_NOTED {
        let mut d = Diagnostic::warning(
            "camp::frequency::plateau_near_corner",
            format!(
                "{} normalises its response where a boxcar recorder's has already fallen by {:.1} %: the corner would read high",
                program.name.value,
                100.0 * fall
            ),
        );
        for f in plateau {
            d = d.label(f.span, "normalised to this");
        }
        diags.push(d.label(file.span, "analysed here").help(format!(
            "play a frequency well below the corner (near 0.443 × the rate, {corner_hz:.1} Hz) and write `normalise at F Hz`, or start the sweep lower"
        )));
    }
    let highest = program
        .frequencies
        .iter()
        .filter(|f| {
            f.value.value < rate_hz && segment_limit(f.value.value, rate_hz, samples).is_none()
        })
        .max_by(|a, b| a.value.value.total_cmp(&b.value.value));
    if let Some(highest) = highest
        && highest.value.value < corner_hz
    {
        let fit = settings
            .corner
            .as_ref()
            .is_some_and(|c| c.value == crate::syntax::CornerMethod::Fit);
        diags.push(
            Diagnostic::warning(
                "camp::frequency::no_crossing",
                format!(
                    "{}'s highest usable frequency below the rate is {} Hz, short of a boxcar recorder's corner near {corner_hz:.1} Hz: {}",
                    program.name.value,
                    highest.value.value,
                    if fit {
                        "the corner will be extrapolated from the fitted response"
                    } else {
                        "the −3 dB crossing cannot be found and the step will fail"
                    }
                ),
            )
            .label(highest.span, "the highest frequency the corner can use")
            .label(file.span, "analysed here")
            .help("play frequencies past the corner, or write `corner fit` to extrapolate it (the run notes it)"),
        );
    }
}
