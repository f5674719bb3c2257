//! Decomposing each transfer matrix the report prints (2.2.1, 6.7.1, 7.2.1, 7.4.1) with its
//! printed R_nom reproduces the printed σ, ω, Φ̃, ρ, det ρ and angles.
//!
//! Tolerances: the printed Φ is rounded to six decimals (±5·10⁻⁷ per element), and so are the
//! printed results; matrices must agree within 2·10⁻⁶. Angles are printed to the whole arc
//! second and must agree within 1″.

use fluxcamp::engine::decompose;
use fluxcamp::report::format::{dms, parse_dms};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

#[derive(Deserialize)]
struct Reported {
    linear: Vec<Linear>,
}

#[derive(Deserialize)]
struct Linear {
    section: String,
    r_nom: [[f64; 3]; 3],
    rho: [[f64; 3]; 3],
    rotation_angles: [String; 3],
    rho_det: f64,
    phi: [[f64; 3]; 3],
    phi_reduced: [[f64; 3]; 3],
    sigma: [f64; 3],
    omega: [[f64; 3]; 3],
    misalignment: Angles,
}

#[derive(Deserialize)]
struct Angles {
    xy: String,
    xz: String,
    yz: String,
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

fn reported() -> Reported {
    let text = include_str!("fixtures/mascot_2014_reported.toml");
    toml::from_str(text).expect("the reference file parses")
}

const MATRIX_TOLERANCE: f64 = 2e-6;

fn assert_matrix(section: &str, name: &str, got: &Matrix3<f64>, printed: &Matrix3<f64>) {
    let diff = (got - printed).amax();
    assert!(
        diff <= MATRIX_TOLERANCE,
        "{section} {name}: differs by {diff:.2e}\n got {got}\n printed {printed}"
    );
}

fn assert_angle(section: &str, name: &str, got_deg: f64, printed: &str, tolerance_arcsec: f64) {
    let printed_deg = parse_dms(printed).expect("printed angle parses");
    let diff = (got_deg - printed_deg).abs() * 3600.0;
    assert!(
        diff <= tolerance_arcsec,
        "{section} {name}: {} vs printed {printed} ({diff:.2}\" apart, tolerance {tolerance_arcsec:.2}\")",
        dms(got_deg)
    );
}

#[test]
fn printed_transfer_matrices_decompose_into_the_printed_parts() {
    let reported = reported();
    assert_eq!(reported.linear.len(), 4);
    for lin in &reported.linear {
        let s = lin.section.as_str();
        let d = decompose(&matrix(&lin.phi), &matrix(&lin.r_nom)).expect("decomposes");
        let sigma = Vector3::from(lin.sigma);
        assert!(
            (d.sigma - sigma).amax() <= MATRIX_TOLERANCE,
            "{s} sigma {} vs {}",
            d.sigma,
            sigma
        );
        assert_matrix(s, "omega", &d.omega, &matrix(&lin.omega));
        assert_matrix(s, "phi_reduced", &d.phi_reduced, &matrix(&lin.phi_reduced));
        assert_matrix(s, "rho", &d.rho, &matrix(&lin.rho));
        assert!(
            (d.rho_det - lin.rho_det).abs() <= 5e-7,
            "{s} det {}",
            d.rho_det
        );
        assert_angle(s, "xi_xy", d.misalignment.xy_deg, &lin.misalignment.xy, 1.0);
        assert_angle(s, "xi_xz", d.misalignment.xz_deg, &lin.misalignment.xz, 1.0);
        assert_angle(s, "xi_yz", d.misalignment.yz_deg, &lin.misalignment.yz, 1.0);
        for (i, name) in ["lambda_x", "mu_y", "nu_z"].iter().enumerate() {
            assert_angle(
                s,
                name,
                d.rotation_angles_deg[i],
                &lin.rotation_angles[i],
                1.0,
            );
        }
    }
}

#[test]
fn printed_matrices_multiply_back_to_the_printed_phi() {
    // Φ = R_nom ρ ω σ holds for the printed parts within their rounding.
    for lin in &reported().linear {
        let sigma = Matrix3::from_diagonal(&Vector3::from(lin.sigma));
        let product = matrix(&lin.r_nom) * matrix(&lin.rho) * matrix(&lin.omega) * sigma;
        assert_matrix(&lin.section, "R_nom ρ ω σ", &product, &matrix(&lin.phi));
    }
}

/// The rotation relative to the nominal mounting is `R_nom ρ` of the printed matrices: for the
/// turned position of 6.7.1 a small rotation (the literal ρ holds the 90° of the mounting), for
/// the standard position ρ itself.
#[test]
fn the_mounting_error_is_r_nom_rho_and_small() {
    for l in reported().linear {
        let d = decompose(&matrix(&l.phi), &matrix(&l.r_nom)).unwrap();
        let expected = matrix(&l.r_nom) * matrix(&l.rho);
        assert_matrix(&l.section, "R_nom ρ", &d.mounting, &expected);
        assert!(
            d.mounting_angles_deg.iter().all(|a| *a < 2.0),
            "{}: the mounting error is under 2°: {:?}",
            l.section,
            d.mounting_angles_deg
        );
        if matrix(&l.r_nom) == Matrix3::identity() {
            assert_eq!(
                d.mounting_angles_deg, d.rotation_angles_deg,
                "{}",
                l.section
            );
        } else {
            assert!(d.rotation_angles_deg.x > 89.0, "{}", l.section);
        }
    }
}
