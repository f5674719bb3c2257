//! The twin driven by the MASCOT campaign: every data-table row gets a setup, and the sensor
//! temperatures of the thermal model land near the temperatures the report names.

use fluxcamp::check::check;
use fluxcamp::data::twin::{FieldProgram, TwinTruth, simulate};
use fluxcamp::interpret::simulate::{ToSimulate, setups_to_simulate};

fn setups() -> ToSimulate {
    let campaign = check(&std::fs::read("campaigns/mascot_2014.camp").unwrap())
        .campaign
        .unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let truth = TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    setups_to_simulate(&plan, &truth, false)
}

#[test]
fn every_row_with_data_gets_a_setup_and_every_set_point_a_time() {
    let s = setups();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert!(
        s.skipped.iter().all(|k| k.reason.starts_with("no data")),
        "{:?}",
        s.skipped
    );
    assert_eq!(s.setups.len() + s.skipped.len(), 106);
    let lin = s
        .setups
        .iter()
        .find(|x| x.file == "14-01-14\\14-42-36.CCR")
        .unwrap();
    assert_eq!(lin.orientation.position.as_deref(), Some("4"));
    assert!(matches!(lin.program, FieldProgram::Linearity { .. }));
    let freq = s
        .setups
        .iter()
        .find(|x| x.file == "14-01-14\\10-32-56.CCR")
        .unwrap();
    // Diagonal in space (elevation 45°, azimuth 126°): every sensor axis sees the Y_c field.
    let y_seen = freq.orientation.coil_to_sensor.column(1);
    assert!(y_seen.iter().all(|c| c.abs() > 0.4), "{y_seen}");
}

/// Mean sensor temperature of a simulated run.
fn mean_temperature(file: &str) -> f64 {
    let s = setups();
    let truth = TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    let setup = s.setups.iter().find(|x| x.file == file).unwrap();
    simulate(&truth, setup, 1)
        .unwrap()
        .mean_sensor_temperature_c()
}

#[test]
fn sensor_temperatures_follow_the_named_temperatures() {
    // (file, temperature the report names for its step, bound). The bound is 2.5 °C: the
    // report names the temperature of a step, the set-point model reaches its set-point, and
    // the report's own figures differ from their set-points by up to 2 °C (-12 °C at -10,
    // 41.5 °C at 40). Runs the model cannot place that well are listed in docs/twin.md.
    for (file, named_c) in [
        ("14-01-10\\17-07-01.CCR", 16.6),
        ("14-01-10\\16-25-52.CCR", 16.6),
        ("14-01-13\\08-52-32.CCR", -12.0),
        ("14-01-13\\09-53-35.CCR", -12.0),
        ("14-01-13\\13-05-30.CCR", -41.0),
        ("14-01-13\\13-36-00.CCR", -41.0),
        ("14-01-14\\07-41-16.CCR", -18.1),
        ("14-01-14\\10-32-56.CCR", 40.0),
        ("14-01-14\\12-19-09.CCR", 41.5),
        ("14-01-14\\13-28-50.CCR", 60.0),
        ("14-01-14\\14-42-36.CCR", 80.6),
        ("14-01-14\\15-57-46.CCR", 80.0),
        ("14-01-15\\09-09-01.CCR", 20.1),
        ("14-01-15\\09-42-36.CCR", 20.0),
        ("14-01-15\\10-26-15.CCR", 18.0),
    ] {
        let t = mean_temperature(file);
        assert!(
            (t - named_c).abs() <= 2.5,
            "{file}: twin {t:.1} °C, report {named_c} °C"
        );
    }
}
