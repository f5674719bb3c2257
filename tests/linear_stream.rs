//! The streamed linear fit ([`LinearStream`], then [`ResidualStream`]) against the in-memory
//! one ([`calibrate_linear`]) on the same samples, cut into chunks of many sizes: whole files,
//! files with gaps inside and between blocks of constant field, a MASCOT-like LIN run and a
//! LIN file of the second campaign's twin (`campaigns/tern_2026.camp`).
//!
//! Tolerance: 1e-12 relative. The two fits solve the same least-squares problem with the
//! same arithmetic except that the streamed one factors the design in provisional time
//! (seconds since the first used sample) and changes the basis to the fit's scaled time at the
//! end, and folds its stack of block factors every 64 blocks: both are orthogonal or
//! well-conditioned triangular transforms of a design whose condition number is below 20, so
//! they differ by a few units in the last place, ≈ 1e-15 relative. Each quantity is compared
//! relative to the scale it is computed from: Φ, σ and the angles (in radians) to 1, the
//! offset trend and the raw-data statistics to the raw output's largest component, and the
//! residual extremes and standard deviations to the largest applied field, since a residual
//! is the difference of two numbers of that size; the covariance of Φ, which is the residual
//! variance times the inverse normal matrix, to its own size times twice the field over the
//! residual scatter (δcov / cov = 2 δs / s). Blocks factored in pieces (the streamed fit's
//! bound on memory for long blocks) stay within them too: a one-sample piece is a different
//! but equally exact factorisation, and the residual scatter of 0.05 nT from fields of
//! 11 000 nT loses five digits in either.

mod common;

use common::*;
use fluxcamp::data::measurement::read_measurement_file_with;
use fluxcamp::engine::*;
use nalgebra::{Matrix3, Vector3};
use std::path::Path;
use std::process::Command;

const RELATIVE: f64 = 1e-12;

/// The samples `range` of `samples`, as a chunk of a stream would carry them.
fn slice(samples: &Samples, range: std::ops::Range<usize>) -> Samples {
    Samples {
        t_s: samples.t_s[range.clone()].to_vec(),
        field_nt: samples.field_nt[range.clone()].to_vec(),
        raw_ent: samples.raw_ent[range.clone()].to_vec(),
        t_sensor_c: samples.t_sensor_c[range.clone()].to_vec(),
        t_coil_c: samples.t_coil_c[range.clone()].to_vec(),
        position: samples.position.as_ref().map(|p| p[range.clone()].to_vec()),
        freq_hz: samples.freq_hz.as_ref().map(|f| f[range].to_vec()),
    }
}

/// The samples without those whose index falls in one of `gaps`.
fn without(samples: &Samples, gaps: &[std::ops::Range<usize>]) -> Samples {
    let keep: Vec<usize> = (0..samples.len())
        .filter(|i| !gaps.iter().any(|g| g.contains(i)))
        .collect();
    let pick = |v: &Vec<f64>| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let pick3 = |v: &Vec<Vector3<f64>>| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
    Samples {
        t_s: pick(&samples.t_s),
        field_nt: pick3(&samples.field_nt),
        raw_ent: pick3(&samples.raw_ent),
        t_sensor_c: pick(&samples.t_sensor_c),
        t_coil_c: pick(&samples.t_coil_c),
        position: samples
            .position
            .as_ref()
            .map(|p| keep.iter().map(|&i| p[i]).collect()),
        freq_hz: samples.freq_hz.as_ref().map(pick),
    }
}

/// Chunk boundaries: every `size` samples.
fn even_chunks(n: usize, size: usize) -> Vec<std::ops::Range<usize>> {
    (0..n).step_by(size).map(|s| s..(s + size).min(n)).collect()
}

/// Chunk boundaries of pseudo-random sizes from 1 to 3000, empty chunks among them.
fn ragged_chunks(n: usize, seed: u64) -> Vec<std::ops::Range<usize>> {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    let mut chunks = Vec::new();
    let mut start = 0;
    while start < n {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let size = ((state >> 33) % 3001) as usize;
        let end = (start + size).min(n);
        chunks.push(start..end);
        start = end;
    }
    chunks
}

/// The streamed fit of `samples` fed in `chunks`, both passes.
fn streamed(
    samples: &Samples,
    chunks: &[std::ops::Range<usize>],
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, EngineError> {
    streamed_in_pieces(samples, chunks, r_nom, options, usize::MAX, 0)
}

/// [`streamed`] where the first pass keeps the used samples for the residuals, as
/// `analyse linear` does for files of up to half a million samples.
fn streamed_once(
    samples: &Samples,
    chunks: &[std::ops::Range<usize>],
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, EngineError> {
    streamed_in_pieces(samples, chunks, r_nom, options, usize::MAX, usize::MAX)
}

/// [`streamed`], factoring blocks in pieces of at most `piece_samples` settled samples and
/// keeping up to `retain` used samples for the residuals (0: a second pass always).
fn streamed_in_pieces(
    samples: &Samples,
    chunks: &[std::ops::Range<usize>],
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
    piece_samples: usize,
    retain: usize,
) -> Result<LinearCalibration, EngineError> {
    let mut first =
        LinearStream::with_piece_samples(r_nom, options, piece_samples)?.retaining(retain);
    for c in chunks {
        first.push(&slice(samples, c.clone()))?;
    }
    let mut second = first.finish()?;
    let kept_all = !second.needs_samples();
    // A budget of at least every sample keeps them all; none, or fewer, keeps none.
    assert_eq!(kept_all, retain >= samples.len(), "retain {retain}");
    if second.needs_samples() {
        for c in chunks {
            second.push(&slice(samples, c.clone()))?;
        }
    }
    second.finish()
}

/// `|a − b| ≤ RELATIVE · scale` element by element.
fn close(what: &str, a: &[f64], b: &[f64], scale: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= RELATIVE * scale,
            "{what}[{i}]: streamed {x:e}, in memory {y:e}, difference {:e} against {:e}",
            (x - y).abs(),
            RELATIVE * scale
        );
    }
}

fn v(x: &Vector3<f64>) -> Vec<f64> {
    x.as_slice().to_vec()
}

fn m(x: &Matrix3<f64>) -> Vec<f64> {
    x.as_slice().to_vec()
}

/// Every number of the two calibrations agrees (see the module's tolerance).
fn assert_agree(s: &LinearCalibration, r: &LinearCalibration, samples: &Samples) {
    let raw_scale = samples.raw_ent.iter().map(|x| x.amax()).fold(0.0, f64::max);
    let field_scale = samples
        .field_nt
        .iter()
        .map(|x| x.amax())
        .fold(0.0, f64::max)
        .max(raw_scale);
    assert_eq!(s.samples_used, r.samples_used);
    assert_eq!(s.blocks_used, r.blocks_used);
    assert_eq!(s.trend_order, r.trend_order);
    assert_eq!(s.field_dwell_s, r.field_dwell_s);
    assert_eq!(s.field_duration_s, r.field_duration_s);
    let (ds, dr) = (&s.decomposition, &r.decomposition);
    close("phi", &m(&ds.phi), &m(&dr.phi), 1.0);
    close("sigma", &v(&ds.sigma), &v(&dr.sigma), 1.0);
    close("omega", &m(&ds.omega), &m(&dr.omega), 1.0);
    close("rho", &m(&ds.rho), &m(&dr.rho), 1.0);
    let rad = |x: &Vector3<f64>| v(&x.map(f64::to_radians));
    close(
        "rotation angles",
        &rad(&ds.rotation_angles_deg),
        &rad(&dr.rotation_angles_deg),
        1.0,
    );
    let mis = |d: &Decomposition| {
        d.misalignment
            .as_array()
            .iter()
            .map(|x| x.to_radians())
            .collect::<Vec<_>>()
    };
    close("misalignment", &mis(ds), &mis(dr), 1.0);
    close("time centre", &[s.time_centre_s], &[r.time_centre_s], 1.0);
    close(
        "time half span",
        &[s.time_half_span_s],
        &[r.time_half_span_s],
        1.0,
    );
    let coefficients = |c: &LinearCalibration| {
        c.b_or_scaled_coefficients
            .iter()
            .flat_map(v)
            .collect::<Vec<_>>()
    };
    close(
        "B^or coefficients",
        &coefficients(s),
        &coefficients(r),
        raw_scale,
    );
    close(
        "B^or mean",
        &v(&s.b_or_mean_ent),
        &v(&r.b_or_mean_ent),
        raw_scale,
    );
    for (what, a, b) in [
        ("raw std min", s.raw_std_ent.min, r.raw_std_ent.min),
        ("raw std mean", s.raw_std_ent.mean, r.raw_std_ent.mean),
        ("raw std max", s.raw_std_ent.max, r.raw_std_ent.max),
    ] {
        close(what, &v(&a), &v(&b), raw_scale);
    }
    let (es, er) = (&s.model_error_nt, &r.model_error_nt);
    close("model error std", &v(&es.std), &v(&er.std), field_scale);
    close("model error max", &v(&es.max), &v(&er.max), field_scale);
    close("model error min", &v(&es.min), &v(&er.min), field_scale);
    // The covariance is s² N⁻¹ with s the residual scatter, whose rounding is that of the
    // model error (against the field's scale): δcov / cov = 2 δs / s.
    let s_min = er.std.min();
    for row in 0..3 {
        let cov_max = m(&r.phi_row_covariance[row])
            .iter()
            .fold(0.0, |a: f64, x| a.max(x.abs()));
        close(
            "Φ row covariance",
            &m(&s.phi_row_covariance[row]),
            &m(&r.phi_row_covariance[row]),
            cov_max * 2.0 * field_scale / s_min,
        );
    }
    close(
        "mean sensor temperature",
        &[s.mean_sensor_temperature_c],
        &[r.mean_sensor_temperature_c],
        r.mean_sensor_temperature_c.abs(),
    );
    close(
        "condition number",
        &[s.condition_number],
        &[r.condition_number],
        r.condition_number,
    );
}

/// The streamed fit in many chunkings agrees with the in-memory fit.
fn check_all_chunkings(samples: &Samples, r_nom: &Matrix3<f64>, options: &LinearOptions) {
    let reference = calibrate_linear(samples, r_nom, options).unwrap();
    let n = samples.len();
    let mut chunkings = vec![
        vec![0..n],
        even_chunks(n, 1),
        even_chunks(n, 7),
        even_chunks(n, 240),
        even_chunks(n, 65_536),
    ];
    chunkings.extend((0..3).map(|seed| ragged_chunks(n, seed)));
    for chunks in &chunkings {
        let s = streamed(samples, chunks, r_nom, options).unwrap();
        assert_agree(&s, &reference, samples);
        let s = streamed_once(samples, chunks, r_nom, options).unwrap();
        assert_agree(&s, &reference, samples);
    }
}

fn mascot_like_lin(position: i64, seed: u64) -> (Samples, Matrix3<f64>) {
    let r_nom = report_position(position).r_nom().unwrap();
    (simulate_lin(&r_nom, seed), r_nom)
}

#[test]
fn a_whole_mascot_like_run_agrees_in_every_chunking() {
    for (position, order) in [(1, 2), (4, 0), (2, 3)] {
        let (samples, r_nom) = mascot_like_lin(position, 7 + position as u64);
        let options = LinearOptions {
            trend_order: order,
            ..LinearOptions::default()
        };
        check_all_chunkings(&samples, &r_nom, &options);
    }
}

#[test]
fn a_run_with_gaps_agrees_in_every_chunking() {
    let (samples, r_nom) = mascot_like_lin(4, 11);
    // 240 samples a block: a gap inside a block's settle time, one inside its settled part,
    // one across a block boundary, one that removes a whole block and parts of its
    // neighbours, and single dropped samples.
    let gaps = [
        245..250,
        600..700,
        1430..1450,
        2000..2600,
        5000..5001,
        5003..5004,
        9100..9350,
    ];
    let gapped = without(&samples, &gaps);
    assert_eq!(gapped.len(), samples.len() - 977);
    check_all_chunkings(&gapped, &r_nom, &LinearOptions::default());
}

#[test]
fn a_field_that_wanders_within_the_tolerance_agrees() {
    // Blocks whose recorded field is not exactly constant take the general path in both.
    let (mut samples, r_nom) = mascot_like_lin(3, 5);
    for (i, f) in samples.field_nt.iter_mut().enumerate() {
        if f.amax() > 0.0 {
            *f += Vector3::repeat(0.2 * ((i % 5) as f64 - 2.0) / 2.0);
        }
    }
    check_all_chunkings(&samples, &r_nom, &LinearOptions::default());
}

#[test]
fn blocks_factored_in_pieces_agree() {
    // A block of the program has 220 settled samples: pieces of 1, 50 and 219 split every
    // block, 220 exactly fills it, and the wandering field mixes the two factorisations.
    let (mut samples, r_nom) = mascot_like_lin(2, 17);
    for (i, f) in samples
        .field_nt
        .iter_mut()
        .enumerate()
        .skip(4000)
        .take(1000)
    {
        if f.amax() > 0.0 {
            *f += Vector3::repeat(0.1 * ((i % 3) as f64 - 1.0));
        }
    }
    let gapped = without(&samples, &[700..820, 3000..3001]);
    let options = LinearOptions::default();
    let reference = calibrate_linear(&gapped, &r_nom, &options).unwrap();
    for piece in [1, 50, 219, 220, 100_000] {
        for chunks in [
            even_chunks(gapped.len(), 333),
            ragged_chunks(gapped.len(), 9),
        ] {
            for retain in [0, 1000, usize::MAX] {
                let s =
                    streamed_in_pieces(&gapped, &chunks, &r_nom, &options, piece, retain).unwrap();
                assert_agree(&s, &reference, &gapped);
            }
        }
    }
    assert!(LinearStream::with_piece_samples(&r_nom, &options, 0).is_err());
}

#[test]
fn the_same_errors_as_in_memory() {
    let (samples, r_nom) = mascot_like_lin(1, 3);
    // Every block is shorter than the settle time.
    let options = LinearOptions {
        settle_s: 100.0,
        ..LinearOptions::default()
    };
    let chunks = even_chunks(samples.len(), 1000);
    assert_eq!(
        streamed(&samples, &chunks, &r_nom, &options).unwrap_err(),
        calibrate_linear(&samples, &r_nom, &options).unwrap_err()
    );
    // Too few samples.
    let few = slice(&samples, 0..5);
    assert_eq!(
        streamed(&few, &[0..2, 2..5], &r_nom, &LinearOptions::default()).unwrap_err(),
        calibrate_linear(&few, &r_nom, &LinearOptions::default()).unwrap_err()
    );
    // Only the zero field: the coil axes are not excited.
    let zero = slice(&samples, 0..240);
    assert_eq!(
        streamed(
            &zero,
            &[0..100, 100..240],
            &r_nom,
            &LinearOptions::default()
        )
        .unwrap_err(),
        calibrate_linear(&zero, &r_nom, &LinearOptions::default()).unwrap_err()
    );
}

#[test]
fn time_that_goes_back_between_chunks_is_refused() {
    let (samples, r_nom) = mascot_like_lin(1, 3);
    let mut first = LinearStream::new(&r_nom, &LinearOptions::default()).unwrap();
    first.push(&slice(&samples, 100..200)).unwrap();
    let error = first.push(&slice(&samples, 150..300)).unwrap_err();
    assert!(
        error.to_string().contains("time does not increase"),
        "{error}"
    );
}

#[test]
fn a_second_pass_over_other_samples_is_refused() {
    let (samples, r_nom) = mascot_like_lin(1, 3);
    let mut first = LinearStream::new(&r_nom, &LinearOptions::default())
        .unwrap()
        .retaining(0);
    first.push(&samples).unwrap();
    let mut second = first.finish().unwrap();
    second.push(&slice(&samples, 0..samples.len() - 1)).unwrap();
    let error = second.finish().unwrap_err();
    assert!(error.to_string().contains("data changed"), "{error}");
    // A first pass that kept every sample takes none again.
    let mut first = LinearStream::new(&r_nom, &LinearOptions::default()).unwrap();
    first.push(&samples).unwrap();
    let mut second = first.finish().unwrap();
    assert!(!second.needs_samples());
    assert!(second.push(&samples).is_err());
}

#[test]
fn a_lin_file_of_the_second_campaigns_twin_agrees() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("linear_stream_tern");
    let _ = std::fs::remove_dir_all(&out);
    let simulate = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "simulate",
            "campaigns/tern_2026.camp",
            "--only-analysed",
            "--seed",
            "12",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        simulate.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&simulate.stderr)
    );
    // The first LIN45K run of the campaign, at 128 Hz in counts of 0.25 nT, position 1
    // turned 90° about Z (its mapping in tern_2026.camp).
    let file = out.join("26-03-02").join("09-10-00.CCR.csv");
    let options = fluxcamp::data::measurement::ReadOptions {
        conversion_nt_per_count: [0.25; 3],
        ..Default::default()
    };
    let samples = read_measurement_file_with(&file, &options).unwrap().samples;
    let r_nom = "X_m=Y_c,Y_m=-X_c,Z_m=Z_c"
        .parse::<AxisMapping>()
        .unwrap()
        .r_nom()
        .unwrap();
    let options = LinearOptions {
        trend_order: 2,
        settle_s: 1.0,
        step_tolerance_nt: 0.5,
    };
    check_all_chunkings(&samples, &r_nom, &options);
    let n = samples.len();
    let gapped = without(&samples, &[n / 7..n / 7 + 3000, n / 2..n / 2 + 1]);
    check_all_chunkings(&gapped, &r_nom, &options);
}

#[test]
fn analyse_linear_streams_a_file_of_several_chunks_to_the_in_memory_numbers() {
    // Ten LIN runs back to back with a quadratic drift over the whole: 156 000 samples, more
    // than two chunks of `CHUNK_ROWS`, with chunk boundaries inside blocks.
    let r_nom = report_position(4).r_nom().unwrap();
    let once = lin_program(24.0);
    let program: Vec<_> = (0..10).flat_map(|_| once.iter().copied()).collect();
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    let samples = simulate(
        &program,
        &mascot_like_phi(),
        &r_nom,
        |t| quadratic_b_or(t, duration_s),
        21,
    );
    assert!(samples.len() > 2 * fluxcamp::interpret::analyse::CHUNK_ROWS);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.csv");
    let mut text = String::from("t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n");
    for i in 0..samples.len() {
        let (f, r) = (samples.field_nt[i], samples.raw_ent[i]);
        text.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            samples.t_s[i],
            f.x,
            f.y,
            f.z,
            r.x,
            r.y,
            r.z,
            samples.t_sensor_c[i],
            samples.t_coil_c[i]
        ));
    }
    std::fs::write(&path, text).unwrap();
    let read = fluxcamp::data::measurement::read_measurement_file(&path)
        .unwrap()
        .samples;
    assert_eq!(read, samples, "the file holds the samples exactly");
    let options = LinearOptions::default();
    let reference = calibrate_linear(&samples, &r_nom, &options).unwrap();
    // Keeping the used samples in memory; and keeping none there, all in the scratch file.
    let streamed = fluxcamp::interpret::analyse::linear(&path, 1.0, &r_nom, &options).unwrap();
    assert_agree(&streamed, &reference, &samples);
    let twice =
        fluxcamp::interpret::analyse::linear_retaining(&path, 1.0, &r_nom, &options, 0).unwrap();
    assert_agree(&twice, &reference, &samples);
}

/// A [`UsedSampleSpill`] in memory that fails its `fail_append`-th append (counting from 1) or
/// its replay, as a full disk would.
struct MemorySpill {
    kept: Vec<(f64, Vector3<f64>, Vector3<f64>)>,
    appends: usize,
    fail_append: Option<usize>,
    fail_replay: bool,
}

impl MemorySpill {
    fn boxed(fail_append: Option<usize>, fail_replay: bool) -> Box<dyn UsedSampleSpill> {
        Box::new(MemorySpill {
            kept: Vec::new(),
            appends: 0,
            fail_append,
            fail_replay,
        })
    }
}

impl UsedSampleSpill for MemorySpill {
    fn append(&mut self, run: UsedSamples<'_>) -> Result<(), String> {
        self.appends += 1;
        if Some(self.appends) == self.fail_append {
            return Err("no space left on device".into());
        }
        for ((t, r), f) in run.t_s.iter().zip(run.raw_ent).zip(run.field_nt) {
            self.kept.push((*t, *r, *f));
        }
        Ok(())
    }

    fn replay(&mut self, each: &mut dyn FnMut(UsedSamples<'_>)) -> Result<(), String> {
        // Half of it handed back, then the failure: what was handed back must not count.
        for (k, run) in self.kept.chunks(97).enumerate() {
            if self.fail_replay && k * 97 >= self.kept.len() / 2 {
                return Err("input/output error".into());
            }
            let t: Vec<f64> = run.iter().map(|s| s.0).collect();
            let r: Vec<Vector3<f64>> = run.iter().map(|s| s.1).collect();
            let f: Vec<Vector3<f64>> = run.iter().map(|s| s.2).collect();
            each(UsedSamples {
                t_s: &t,
                raw_ent: &r,
                field_nt: &f,
            });
        }
        Ok(())
    }
}

/// The used samples past a budget of 300 go to the spill and come back for the residuals: the
/// fit needs no second pass and its numbers are those of a fit that kept every sample in
/// memory, bit for bit. A spill that fails to keep or to give back falls back to the second
/// pass, with the same bits again.
#[test]
fn used_samples_past_the_budget_come_back_from_the_spill_bit_for_bit() {
    let (samples, r_nom) = mascot_like_lin(1, 3);
    let options = LinearOptions::default();
    let chunks = ragged_chunks(samples.len(), 11);
    let bits = |c: &LinearCalibration| format!("{c:?}");
    let in_memory = bits(&streamed_once(&samples, &chunks, &r_nom, &options).unwrap());
    for (fail_append, fail_replay, needs_second_pass) in [
        (None, false, false),
        (Some(1), false, true),
        (Some(5), false, true),
        (None, true, true),
    ] {
        let mut first = LinearStream::new(&r_nom, &options)
            .unwrap()
            .retaining(300)
            .spilling(MemorySpill::boxed(fail_append, fail_replay));
        for c in &chunks {
            first.push(&slice(&samples, c.clone())).unwrap();
        }
        let mut second = first.finish().unwrap();
        let case = format!("append fails at {fail_append:?}, replay fails {fail_replay}");
        assert_eq!(second.needs_samples(), needs_second_pass, "{case}");
        if second.needs_samples() {
            for c in &chunks {
                second.push(&slice(&samples, c.clone())).unwrap();
            }
        }
        assert_eq!(bits(&second.finish().unwrap()), in_memory, "{case}");
    }
}
