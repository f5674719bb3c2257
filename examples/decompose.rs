//! The engine used directly as a library, without the command line or a campaign: decompose
//! the transfer matrix printed in section 2.2.1 of the MASCOT report into sensitivities,
//! misalignment and rotation, and print them in the report's number styles.
//!
//! `cargo run --example decompose`

use fluxcamp::engine::{AxisMapping, decompose};
use fluxcamp::report::format::{dms, fixed, matrix_rows};
use nalgebra::Matrix3;

fn main() {
    // Φ of PARAMETER_LIN__14-01-10_17-37-32, position 1 (X_m = X_c, Y_m = Y_c, Z_m = Z_c).
    let phi = Matrix3::new(
        0.997848, 0.008339, 0.028972, //
        -0.013611, 0.999085, -0.005230, //
        -0.034122, 0.007074, 0.998655,
    );
    let mapping: AxisMapping = "X_m=X_c, Y_m=Y_c, Z_m=Z_c"
        .parse()
        .expect("the report's notation");
    let r_nom = mapping.r_nom().expect("position 1 is a rotation");
    let d = decompose(&phi, &r_nom).expect("the printed Φ is regular");

    let print = |title: &str, m: &Matrix3<f64>| {
        println!("{title}");
        for row in matrix_rows(m) {
            println!("    {row}");
        }
    };
    print("Sensitivity sigma:", &Matrix3::from_diagonal(&d.sigma));
    print("Misalignment omega:", &d.omega);
    print("Reduced transfer matrix omega sigma:", &d.phi_reduced);
    print("Sensor rotation rho:", &d.rho);
    println!("Determinant of rho: {}", fixed(d.rho_det, 6));
    println!(
        "Misalignment angles: xi_xy = {}, xi_xz = {}, xi_yz = {}",
        dms(d.misalignment.xy_deg),
        dms(d.misalignment.xz_deg),
        dms(d.misalignment.yz_deg)
    );
    println!(
        "Rotation angles: lambda_x = {}, mu_y = {}, nu_z = {}",
        dms(d.rotation_angles_deg.x),
        dms(d.rotation_angles_deg.y),
        dms(d.rotation_angles_deg.z)
    );
}
