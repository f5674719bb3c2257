//! What the twin computes from its truth: the sensor's parameters at a temperature, a run's
//! `Φ`, the mounting as an exact rotation and the noise model a prediction takes.

use nalgebra::{Matrix3, Vector3};

use super::model::*;
use crate::engine::decompose::Misalignment;
use crate::engine::{EngineError, compose};

impl TwinTruth {
    /// The recorder's nominal sample rate \[Hz\].
    pub fn recorder_rate_hz(&self) -> f64 {
        self.recorder.nominal_rate_hz
    }

    /// Engineering nT per count of the files the twin writes.
    pub fn conversion_nt_per_count(&self) -> f64 {
        self.recorder.conversion_nt_per_count
    }

    /// The truth of one sensor and range of an instrument with several: the same coil,
    /// recorder and box with that part's own parameters. `sensor` is the sensor's name and
    /// place among the instrument's sensors; the first sensor falls back on the range's part
    /// and on the truth's own parameters, another sensor needs a part of its own. `None`
    /// where the truth has none for it.
    pub fn for_part(&self, sensor: Option<(usize, &str)>, range: Option<&str>) -> Option<Self> {
        let first = sensor.is_none_or(|(index, _)| index == 0);
        let mut keys = Vec::new();
        if let (Some((_, s)), Some(r)) = (sensor, range) {
            keys.push(format!("{s}/{r}"));
        }
        if let Some((_, s)) = sensor {
            keys.push(s.to_owned());
        }
        // A range's part alone is the first sensor's.
        if let (Some(r), true) = (range, first) {
            keys.push(r.to_owned());
        }
        let offset_c = sensor
            .filter(|_| !first)
            .and_then(|(_, s)| self.sensor_temperature_offsets_c.get(s))
            .copied()
            .unwrap_or(0.0);
        let mut truth = match keys.iter().find_map(|key| self.parts.get(key)) {
            Some(part) => self.with_part(part),
            None if first => {
                let mut truth = self.clone();
                truth.parts.clear();
                truth
            }
            None => return None,
        };
        truth.temperature_offset_c = offset_c;
        Some(truth)
    }

    /// This truth recording in a mode of nominal rate `rate_hz`: the recorder's rate and the
    /// clock's, every coefficient, scaled alike (one oscillator divided down).
    pub fn in_mode(&self, rate_hz: f64) -> Self {
        let mut truth = self.clone();
        let scale = rate_hz / self.recorder.nominal_rate_hz;
        truth.recorder.nominal_rate_hz = rate_hz;
        for c in &mut truth.clock.true_rate_hz {
            *c *= scale;
        }
        truth.clock.wander_hz *= scale;
        truth
    }

    /// This truth with `part`'s own parameters in place of the first sensor's.
    pub fn with_part(&self, part: &PartTruth) -> Self {
        let mut truth = self.clone();
        truth.parts.clear();
        truth.sensor = part.sensor.clone();
        if let Some(rotation) = part.rotation {
            truth.mounting.rotation = rotation;
            truth.mounting.positions.clear();
        }
        if let Some(noise) = &part.noise {
            truth.noise = noise.clone();
        }
        // The printed values of single runs are the first sensor's.
        truth.measurements.clear();
        truth
    }

    /// Per-measurement truth for `file`, if the twin has one.
    pub fn measurement(&self, file: &str) -> Option<&MeasurementTruth> {
        self.measurements.iter().find(|m| m.file == file)
    }

    /// The sensor's rotation against the ideal sensor frame of `position` (`R_nom ρ`).
    pub fn mounting_rotation(&self, position: Option<&str>) -> Matrix3<f64> {
        let rows = position
            .and_then(|p| self.mounting.positions.get(p))
            .map_or(self.mounting.rotation, |m| m.rotation);
        orthonormalise(&Matrix3::from_fn(|r, c| rows[r][c]))
    }

    /// `σ(T)`.
    pub fn sigma_at(&self, t_c: f64) -> Vector3<f64> {
        poly3(&self.sensor.sigma, t_c)
    }

    /// `ξ(T)`.
    pub fn misalignment_at(&self, t_c: f64) -> Misalignment {
        let m = poly3(&self.sensor.misalignment_deg, t_c);
        Misalignment {
            xy_deg: m.x,
            xz_deg: m.y,
            yz_deg: m.z,
        }
    }

    /// `B_off(T)` \[enT\].
    pub fn offset_at(&self, t_c: f64) -> Vector3<f64> {
        poly3(&self.sensor.offset_ent, t_c)
    }

    /// The true sample rate at sensor temperature `t_c` \[Hz\].
    pub fn true_rate_at(&self, t_c: f64) -> f64 {
        polynomial(&self.clock.true_rate_hz, t_c)
    }

    /// The transfer matrix `Φ` (field in the ideal sensor frame ← raw output) at `t_c` in
    /// `position`, from the polynomials: `Φ = (R_nom ρ) ω σ`.
    pub fn phi_at(&self, t_c: f64, position: Option<&str>) -> Result<Matrix3<f64>, EngineError> {
        self.phi_deviating(t_c, position, &RunDeviation::default())
    }

    /// [`TwinTruth::phi_at`] for a run whose `σ` and `ξ` deviate from the polynomials by
    /// `deviation`.
    pub fn phi_deviating(
        &self,
        t_c: f64,
        position: Option<&str>,
        deviation: &RunDeviation,
    ) -> Result<Matrix3<f64>, EngineError> {
        let mut misalignment = self.misalignment_at(t_c);
        misalignment.xy_deg += deviation.misalignment_deg[0];
        misalignment.xz_deg += deviation.misalignment_deg[1];
        misalignment.yz_deg += deviation.misalignment_deg[2];
        compose(
            &Matrix3::identity(),
            &self.mounting_rotation(position),
            &misalignment,
            &(self.sigma_at(t_c) + Vector3::from(deviation.sigma)),
        )
    }
}

/// The nearest rotation to `m` (polar decomposition by SVD), so a printed, rounded rotation
/// matrix becomes an exact one.
pub fn orthonormalise(m: &Matrix3<f64>) -> Matrix3<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return Matrix3::identity();
    }
    let Some(svd) = m.try_svd(
        true,
        true,
        crate::engine::SVD_EPSILON,
        crate::engine::MAX_SVD_ITERATIONS,
    ) else {
        return Matrix3::identity();
    };
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let r = u * v_t;
            if r.determinant() < 0.0 {
                let mut u = u;
                u.column_mut(2).neg_mut();
                u * v_t
            } else {
                r
            }
        }
        _ => Matrix3::identity(),
    }
}

impl TwinTruth {
    /// The noise model a prediction takes from this truth: its raw-output noise and its coil's
    /// drift, each only where its effect is on.
    pub fn noise_model(&self) -> crate::engine::predict::NoiseModel {
        let noise = if self.effects.noise {
            self.noise.clone()
        } else {
            NoiseTruth {
                white_ent: 0.0,
                pink_corner_hz: 0.0,
                field_ent: [0.0; 3],
                ..self.noise.clone()
            }
        };
        let drift = if self.effects.drift {
            self.coil
                .drift_components
                .iter()
                .map(|c| crate::engine::predict::DriftTerm {
                    period_s: c.period_min * 60.0,
                    amplitude_nt: c.weight * self.coil.drift_nt,
                })
                .collect()
        } else {
            Vec::new()
        };
        crate::engine::predict::NoiseModel {
            white_ent: noise.white_ent,
            pink_corner_hz: noise.pink_corner_hz,
            field_ent: noise.field_ent,
            field_reference_nt: noise.field_reference_nt,
            field_exponent: noise.field_exponent,
            field_correlation_s: noise.field_correlation_s,
            drift,
            turn_disturbance_ent: if self.effects.transients {
                self.coil.turn_disturbance_ent
            } else {
                0.0
            },
            turn_disturbance_s: self.coil.turn_disturbance_s,
            phase_wander_rad: if self.effects.true_clock {
                self.coil.phase_wander_rad
            } else {
                0.0
            },
            phase_wander_correlation_s: self.coil.phase_wander_correlation_s,
            run_scatter_sigma: if self.effects.run_scatter {
                self.sensor.run_scatter_sigma
            } else {
                [0.0; 3]
            },
            run_scatter_misalignment_deg: if self.effects.run_scatter {
                self.sensor.run_scatter_misalignment_deg
            } else {
                [0.0; 3]
            },
        }
    }
}

/// One campaign's draw of the facility's errors: what the twin applies to every run of a seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacilityDraw {
    /// The applied field is `field_matrix` times the set one, in coil axes.
    pub field_matrix: Matrix3<f64>,
    /// Every recorded sensor temperature is this much off the true one \[°C\].
    pub thermometer_c: f64,
    /// Every applied frequency is `(1 + timing)` times the set one.
    pub timing: f64,
}

impl TwinTruth {
    /// The facility's errors of `seed`, the same for every run of it, where the truth turns
    /// them on: each error a normal draw of its 1σ, from a stream of the seed alone.
    pub fn facility_draw(&self, seed: u64) -> Option<FacilityDraw> {
        use rand::SeedableRng;
        use rand_distr::Distribution;
        if !self.effects.facility_errors {
            return None;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x6661_6369_6c69_7479);
        let draws: [f64; 11] = std::array::from_fn(|_| rand_distr::StandardNormal.sample(&mut rng));
        Some(FacilityDraw {
            field_matrix: self.facility.field_matrix_at(&draws),
            thermometer_c: self.facility.thermometer_c * draws[9],
            timing: self.facility.timing * draws[10],
        })
    }
}
