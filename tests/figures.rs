//! The figures show the data: drawn from a simulated LIN measurement, the applied fields keep
//! every extreme of the samples, the model-quality figure keeps the extremes the fit reports,
//! and the residuals against a field axis sit at the applied field levels.

mod common;

use common::*;
use fluxcamp::engine::*;
use fluxcamp::report::figure::{Style, render_svg};
use fluxcamp::report::figures::{ChannelNames, linear_figures};

#[test]
fn linear_figures_keep_the_extremes_of_what_they_draw() {
    let r_nom = report_position(1).r_nom().unwrap();
    let samples = simulate_lin(&r_nom, 11);
    let options = LinearOptions::default();
    let fit = calibrate_linear(&samples, &r_nom, &options).unwrap();
    let channels = ChannelNames {
        sensor: "TS".into(),
        coil: "TC".into(),
    };
    let figures = linear_figures("lin", &samples, &fit, &options, &channels);
    assert_eq!(figures.len(), 8);
    let find = |name: &str| figures.iter().find(|f| f.name == name).unwrap();
    let extremes = |points: &[(f64, f64)]| {
        points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            })
    };

    let applied = &find("lin-applied-fields").panels[0];
    for axis in 0..3 {
        let (lo, hi) = extremes(&applied.series[axis].points);
        let truth_hi = samples
            .field_nt
            .iter()
            .map(|f| f[axis])
            .fold(f64::NEG_INFINITY, f64::max);
        let truth_lo = samples
            .field_nt
            .iter()
            .map(|f| f[axis])
            .fold(f64::INFINITY, f64::min);
        assert_eq!((lo, hi), (truth_lo, truth_hi), "axis {axis}");
        assert!(applied.series[axis].points.len() <= 2 * 700 + 2);
    }

    let quality = &find("lin-model-quality").panels[0];
    for axis in 0..3 {
        let (lo, hi) = extremes(&quality.series[axis].points);
        assert!(
            (lo - fit.model_error_nt.min[axis]).abs() < 1e-12,
            "axis {axis}"
        );
        assert!(
            (hi - fit.model_error_nt.max[axis]).abs() < 1e-12,
            "axis {axis}"
        );
        assert_eq!(quality.series[axis].style, Style::Points);
    }

    // LIN11000XYZ applies 0 and ±1000 … ±11000 nT: every point sits on one of those levels.
    let against_x = &find("lin-residuals-vs-fld-x").panels[0];
    for series in &against_x.series {
        assert!(!series.points.is_empty());
        for (field, _) in &series.points {
            let level = field / 1000.0;
            assert!((level - level.round()).abs() < 1e-9 && level.round().abs() <= 11.0);
        }
    }
    for figure in &figures {
        render_svg(figure).unwrap();
    }
}
