//! The hybrid-state controller of the paper's case study: a finite state machine (lane
//! tracking, vehicle following, light brake, strong brake) over the clearance to a stationary
//! target, a speed or gap law per state, feed-forward brake force, and LQR lane keeping.
//!
//! Every decision is a function of the continuous state alone (the clearance `c = target_x − x`
//! and the forward speed `u`), so the controller needs no modes in the cell vector (the
//! paper's cells have 7 integers: 6 variables and the brake) and keeps no hidden state. The
//! braking thresholds are fixed distances or time gaps times `u` (`threshold.rs`). With fixed
//! distances the mode only moves on (the clearance only shrinks while the car moves forward);
//! with time gaps a threshold shrinks as the car slows, so a slow car can leave a braking mode
//! for vehicle following again: still a function of the state, and no hysteresis is needed
//! for the chain to be Markov.

use super::lqr::{GainSchedule, LqrWeights};
use super::params::GRAVITY;
use super::threshold::Threshold;
use super::vehicle::{Input, PSI, R, State, U, V, Vehicle, X, Y};

pub(crate) mod lanes;

/// The states of the finite state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// No target within sensor range: hold the speed limit, keep the lane.
    LaneTracking,
    /// Target within sensor range: constant-time-gap following.
    Following,
    /// Clearance below the light-brake threshold (the paper's desired clearance): brake at the
    /// light deceleration.
    LightBrake,
    /// Clearance below the strong-brake threshold (the paper's half of it): brake at the
    /// strong deceleration.
    StrongBrake,
}

impl Mode {
    pub const ALL: [Mode; 4] = [
        Mode::LaneTracking,
        Mode::Following,
        Mode::LightBrake,
        Mode::StrongBrake,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Mode::LaneTracking => "Lane tracking",
            Mode::Following => "Vehicle following",
            Mode::LightBrake => "Light brake",
            Mode::StrongBrake => "Strong brake",
        }
    }
}

/// Low-level tuning that the paper does not give (all estimates; each has a scenario key under
/// `[system.tuning]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// Speed-tracking gain, 1/s: `a = k (v_limit − u)`.
    pub speed_gain: f64,
    /// Largest acceleration the speed and gap laws ask for, m/s².
    pub accel_max: f64,
    /// Gap-error gain λ of the constant-time-gap law, 1/s.
    pub follow_gap_gain: f64,
    /// Clearance the gap law keeps at standstill, m.
    pub standstill_gap: f64,
    /// Largest deceleration lane tracking and following ask for, m/s².
    pub comfort_decel: f64,
    /// Bryson weights of the lane-keeping LQR.
    pub lqr: LqrWeights,
}

impl Tuning {
    /// The defaults: a 2 s speed time constant, 2 m/s² acceleration, λ = 0.2 /s (following
    /// starts braking about 96 m from a stationary target at 15 m/s), 2 m standstill gap,
    /// 0.3 g comfort deceleration (the paper's "comfortable" braking level), and LQR weights
    /// of 0.5 m offset, 0.1 rad yaw and 0.05 rad steer.
    pub const DEFAULT: Tuning = Tuning {
        speed_gain: 0.5,
        accel_max: 2.0,
        follow_gap_gain: 0.2,
        standstill_gap: 2.0,
        comfort_decel: 0.3 * GRAVITY,
        lqr: LqrWeights {
            offset: 0.5,
            yaw: 0.1,
            steer: 0.05,
        },
    };
}

/// The paper's contingency design, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    /// m/s
    pub speed_limit: f64,
    /// m
    pub sensor_range: f64,
    /// Position of the stationary target, m.
    pub target_x: f64,
    /// Desired time gap of vehicle following, s.
    pub time_gap: f64,
    /// Light brake below this clearance (the paper's desired clearance): a distance, or a time
    /// gap times the forward speed.
    pub light_brake: Threshold,
    /// Strong brake below this clearance (the paper's half of it).
    pub strong_brake: Threshold,
    /// m/s², positive
    pub light_brake_decel: f64,
    /// m/s², positive
    pub strong_brake_decel: f64,
    pub tuning: Tuning,
}

impl ControllerParams {
    /// The paper's baseline design (time gap 1.3 s, light brake at 20 m, strong at 10 m).
    pub fn paper_baseline() -> Self {
        Self {
            speed_limit: 15.0,
            sensor_range: 100.0,
            target_x: 500.0,
            time_gap: 1.3,
            light_brake: Threshold::Distance(20.0),
            strong_brake: Threshold::Distance(10.0),
            light_brake_decel: 0.3 * GRAVITY,
            strong_brake_decel: 0.8 * GRAVITY,
            tuning: Tuning::DEFAULT,
        }
    }

    /// The paper's modified design (time gap 2 s, light brake at 30 m, strong at 15 m).
    pub fn paper_modified() -> Self {
        Self {
            time_gap: 2.0,
            light_brake: Threshold::Distance(30.0),
            strong_brake: Threshold::Distance(15.0),
            ..Self::paper_baseline()
        }
    }

    /// A design with the paper's rule read as time gaps: light brake below `time_gap × u`,
    /// strong brake below half of it.
    pub fn with_time_gap_thresholds(self) -> Self {
        Self {
            light_brake: Threshold::TimeGap(self.time_gap),
            strong_brake: Threshold::TimeGap(self.time_gap / 2.0),
            ..self
        }
    }
}

/// Speeds the LQR is solved at, m/s: from `first` to `last` every `spacing`.
pub const SCHEDULE_SPEEDS: (f64, f64, f64) = (1.0, 40.0, 0.5);

/// What the controller decides in a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    pub mode: Mode,
    /// Clearance to the target, m.
    pub clearance: f64,
    /// Longitudinal acceleration asked for, m/s².
    pub accel: f64,
    pub input: Input,
}

/// The controller with its LQR gains.
#[derive(Debug, Clone)]
pub struct Controller {
    pub params: ControllerParams,
    pub schedule: GainSchedule,
    max_steer: f64,
}

impl Controller {
    /// Designs the lane keeper for `vehicle`; fails if the Riccati equation has no stabilising
    /// solution or the closed loop is not stable at some scheduled speed.
    pub fn new(params: ControllerParams, vehicle: &Vehicle) -> Result<Self, String> {
        let (first, last, spacing) = SCHEDULE_SPEEDS;
        let schedule =
            GainSchedule::design(&vehicle.params, params.tuning.lqr, first, last, spacing)?;
        Ok(Self {
            params,
            schedule,
            max_steer: vehicle.params.max_steer,
        })
    }

    /// The state machine: which mode the rules choose at forward speed `u` and clearance `c`.
    #[inline]
    pub fn mode_at(&self, u: f64, clearance: f64) -> Mode {
        let p = &self.params;
        if clearance < p.strong_brake.at(u) {
            Mode::StrongBrake
        } else if clearance < p.light_brake.at(u) {
            Mode::LightBrake
        } else if clearance <= p.sensor_range {
            Mode::Following
        } else {
            Mode::LaneTracking
        }
    }

    /// The longitudinal acceleration a mode asks for at speed `u` and clearance `c`, m/s².
    #[inline]
    pub fn accel(&self, mode: Mode, u: f64, c: f64) -> f64 {
        let p = &self.params;
        let t = &p.tuning;
        let hold_speed = t.speed_gain * (p.speed_limit - u);
        match mode {
            Mode::LaneTracking => hold_speed.clamp(-t.comfort_decel, t.accel_max),
            Mode::Following => {
                // Constant time gap (Rajamani, Vehicle Dynamics and Control, §6): with the
                // spacing error δ = c − s0 − h u and a stationary target, the law
                // a = (−u + λ δ)/h makes dδ/dt = −λ δ.
                let delta = c - t.standstill_gap - p.time_gap * u;
                let gap = (-u + t.follow_gap_gain * delta) / p.time_gap;
                gap.min(hold_speed).clamp(-t.comfort_decel, t.accel_max)
            }
            Mode::LightBrake => -p.light_brake_decel,
            Mode::StrongBrake => -p.strong_brake_decel,
        }
    }

    /// Everything the controller does in state `x` with a brake that delivers `delivery` of
    /// what is asked.
    #[inline]
    pub fn decide(&self, vehicle: &Vehicle, x: &State, delivery: f64) -> Decision {
        let u = x[U];
        let clearance = self.params.target_x - x[X];
        let mode = self.mode_at(u, clearance);
        let accel = self.accel(mode, u, clearance);
        let (traction, brake) = longitudinal_forces(vehicle, accel, u, delivery);
        // On the lane centre, heading straight, the lane keeper has nothing to correct.
        let steer = if x[Y] == 0.0 && x[PSI] == 0.0 && x[V] == 0.0 && x[R] == 0.0 {
            0.0
        } else {
            let k = self.schedule.gain(u);
            -(k[0] * x[Y] + k[1] * x[PSI] + k[2] * x[V] + k[3] * x[R])
        };
        Decision {
            mode,
            clearance,
            accel,
            input: Input {
                steer: steer.clamp(-self.max_steer, self.max_steer),
                traction,
                brake,
            },
        }
    }
}

/// Feed-forward from an acceleration to forces: `F = m a + resistances(u)`. A positive force
/// is traction (up to the powertrain limit); a negative one is a brake force, of which the
/// brake delivers the fraction `delivery` (1, 0.5, 0.25 in the paper): no feedback loop makes
/// up for a faulty brake.
#[inline]
pub fn longitudinal_forces(vehicle: &Vehicle, accel: f64, u: f64, delivery: f64) -> (f64, f64) {
    let force = commanded_force(vehicle, accel, u);
    if force >= 0.0 {
        (force.min(vehicle.traction_limit(u)), 0.0)
    } else {
        (0.0, -force * delivery)
    }
}

/// The force the feed-forward asks for: traction when `>= 0`, a brake force otherwise.
#[inline]
pub fn commanded_force(vehicle: &Vehicle, accel: f64, u: f64) -> f64 {
    vehicle.mass() * accel + vehicle.resistance(u)
}
