//! Design diagnostics: what a campaign's programs will fail to measure well, found from the
//! design alone before anyone enters the hall. These need no noise model (`plan --predict`
//! adds the ones that do): a frequency program whose frequencies alias onto 0 Hz, where no
//! sampling frequency can be fitted, or onto each other, where the samples alone cannot tell
//! the two segments apart.

use crate::diagnostic::Diagnostic;
use crate::engine::limits::{FREQUENCY_SETTLE_S, SegmentLimit, segment_limit};
use crate::syntax::{Campaign, ProgramKind, StepKind};

/// Where the samples put a frequency `f_hz` at `rate_hz`: its alias in 0 … rate/2 \[Hz\].
fn alias_hz(f_hz: f64, rate_hz: f64) -> f64 {
    let mu = f_hz / rate_hz;
    (mu - mu.round()).abs() * rate_hz
}

/// Checks every program a frequency step analyses, once per program.
pub fn check_design(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let Some(rate) = c
        .instrument
        .as_ref()
        .and_then(|i| i.sample_rate.as_ref())
        .map(|q| q.value.value)
        .filter(|r| r.is_finite() && *r > 0.0)
    else {
        return;
    };
    let mut seen: Vec<&str> = Vec::new();
    for step in &c.steps {
        let (StepKind::Frequency(_), Some(file)) = (&step.kind, step.kind.file()) else {
            continue;
        };
        let Some(program) = c
            .days
            .iter()
            .flat_map(|d| &d.rows)
            .find(|r| r.file.value == file.value)
            .and_then(|r| c.program(&r.program.value))
        else {
            continue;
        };
        if program.kind.value != ProgramKind::Frequency
            || seen.contains(&program.name.value.as_str())
        {
            continue;
        }
        seen.push(&program.name.value);
        let Some(dwell) = program.dwell.as_ref() else {
            continue;
        };
        let used_s = dwell.value.value - FREQUENCY_SETTLE_S;
        if used_s <= 0.0 {
            continue;
        }
        let samples = (used_s * rate + 1e-9).floor() as usize;
        let limits: Vec<Option<SegmentLimit>> = program
            .frequencies
            .iter()
            .map(|f| segment_limit(f.value.value, rate, samples))
            .collect();
        // With no usable frequency at all, `camp::frequency::no_usable_segment` says so.
        if limits.iter().all(Option::is_some) {
            continue;
        }
        let near_zero: Vec<usize> = limits
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l, Some(SegmentLimit::NearMultipleOfRate { .. })))
            .map(|(i, _)| i)
            .collect();
        if !near_zero.is_empty() {
            let mut d = Diagnostic::note(
                "camp::design::alias_to_zero",
                format!(
                    "{} of {}'s frequencies alias to within a few cycles of 0 Hz at {rate} Hz: \
                     the analysis cannot fit the sampling frequency to them",
                    near_zero.len(),
                    program.name.value
                ),
            );
            for &i in &near_zero {
                let f = &program.frequencies[i];
                let alias = alias_hz(f.value.value, rate);
                d = d.label(
                    f.span,
                    format!(
                        "{} Hz aliases to {alias:.3} Hz: {:.2} cycles in {used_s} s",
                        f.value.value,
                        alias * used_s
                    ),
                );
            }
            diags.push(d.label(file.span, "analysed here").help(format!(
                "their amplitudes are still measured, and excluded from f_s and the corner; a \
                 frequency gives f_s once its alias makes {} cycles in a segment, {:.3} Hz from \
                 any multiple of {rate} Hz",
                crate::engine::limits::MIN_CYCLES,
                crate::engine::limits::MIN_CYCLES / used_s
            )));
        }
        // Usable frequencies whose alias lies within one cycle per segment of a lower one's.
        let usable: Vec<usize> = (0..limits.len()).filter(|i| limits[*i].is_none()).collect();
        let value = |i: usize| program.frequencies[i].value.value;
        let shared: Vec<(usize, usize)> = usable
            .iter()
            .filter_map(|&i| {
                usable
                    .iter()
                    .filter(|&&j| {
                        value(j) < value(i)
                            && (alias_hz(value(i), rate) - alias_hz(value(j), rate)).abs()
                                < 1.0 / used_s
                    })
                    .min_by(|a, b| value(**a).total_cmp(&value(**b)))
                    .map(|&j| (i, j))
            })
            .collect();
        if !shared.is_empty() {
            let mut d = Diagnostic::note(
                "camp::design::aliases_coincide",
                format!(
                    "{} of {}'s frequencies alias onto a lower one at {rate} Hz: their samples \
                     alone cannot tell those segments apart",
                    shared.len(),
                    program.name.value
                ),
            );
            for &(i, j) in &shared {
                d = d.label(
                    program.frequencies[i].span,
                    format!(
                        "shows as {:.3} Hz, as {} Hz does",
                        alias_hz(value(i), rate),
                        value(j)
                    ),
                );
            }
            diags.push(d.label(file.span, "analysed here").help(
                "the analysis takes each segment's frequency from the program, so the amplitude \
                 table is right as long as the facility played the frequencies in the order \
                 written; a frequency moved by more than one cycle per segment from the other's \
                 alias could be told apart by its samples too",
            ));
        }
    }
}
