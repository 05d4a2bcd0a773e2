//! The trial protocol (paper §5.3, Figure 17): start area, goal line, OUT area, stuck rule.
//!
//! The course runs along +x. The rover starts in an area near the low-x edge, with a start pose
//! drawn per trial, settles with its motors holding, then drives at ω_d. It succeeds when the
//! joint point J crosses the goal line; it fails when a wheel leaves the terrain (OUT), when J
//! advances less than the stuck threshold over the stuck window, when it rolls or pitches past
//! the tip angle, or at the time limit.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::dynamics::{Diverged, Scratch, State, StepReport, step};
use super::model::GRAVITY;
use super::model::RoverModel;
use crate::terrain::{Ground, Heightmap, Ruts};

/// The protocol's geometry and rules. Positions are fractions of the patch where noted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Protocol {
    /// Start-area centre along x, as a fraction of the patch length (default 0.2).
    pub start_x: f64,
    /// Half-width of the start area across y, as a fraction of the patch width (default 0.15).
    pub start_half_width: f64,
    /// Largest heading error at the start, rad (default 10°).
    pub start_yaw: f64,
    /// Goal line along x, as a fraction of the patch length (default 0.8).
    pub goal_x: f64,
    /// Stuck window, s (default 1.0, the paper's "more than one second").
    pub stuck_window: f64,
    /// Progress along x below which a window counts as stuck, m (default 0.005).
    pub stuck_progress: f64,
    /// Time limit of the drive, s (default 30).
    pub time_limit: f64,
    /// Roll or pitch beyond which the rover has tipped over, rad (default 60°).
    pub tip_angle: f64,
    /// Settling time before the drive, motors holding, s (default 0.3).
    pub settle: f64,
}

impl Default for Protocol {
    fn default() -> Self {
        Self {
            start_x: 0.2,
            start_half_width: 0.15,
            start_yaw: 10f64.to_radians(),
            goal_x: 0.8,
            stuck_window: 1.0,
            stuck_progress: 0.005,
            time_limit: 30.0,
            tip_angle: 60f64.to_radians(),
            settle: 0.3,
        }
    }
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Outcome {
    /// J crossed the goal line.
    Success,
    /// A wheel left the terrain.
    Out,
    /// Less than the stuck progress over the stuck window.
    Stuck,
    /// The time limit passed.
    Timeout,
    /// Roll or pitch beyond the tip angle.
    Tipped,
}

impl Outcome {
    /// Lower-case name, as written in results.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Out => "out",
            Outcome::Stuck => "stuck",
            Outcome::Timeout => "timeout",
            Outcome::Tipped => "tipped",
        }
    }

    /// Every outcome.
    pub const ALL: [Outcome; 5] = [
        Outcome::Success,
        Outcome::Out,
        Outcome::Stuck,
        Outcome::Timeout,
        Outcome::Tipped,
    ];
}

impl std::str::FromStr for Outcome {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::names::parse(&Outcome::ALL, Outcome::name, s)
    }
}

impl std::str::FromStr for Cause {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::names::parse(&Cause::ALL, Cause::name, s)
    }
}

/// Why a stuck or timed-out rover stopped making progress, judged from the last stuck window
/// (the paper's §5.4 account of its failures: small wheels stopped by the body on the ground).
///
/// The tests are taken in this order, the first that holds naming the cause:
/// - **high-centred**: the body columns carried more than [`HIGH_CENTRED_SHARE`] of the weight
///   on average over the window;
/// - **wheel lift**: fewer than three wheels were loaded on average (a wheel is loaded while it
///   carries more than [`LOADED_SHARE`] of a quarter of the weight);
/// - **traction loss**: the loaded wheels' mean slip exceeded [`SPINNING_SLIP`] — the treads
///   ran at least twice as fast as the hubs advanced;
/// - **blocked**: none of these — loaded, rolling wheels held back by the ground ahead (a step
///   the motors cannot climb at their stall torque, or a wheel wedged against an edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Cause {
    /// The body bore weight: high-centred on the ground.
    HighCentred,
    /// Fewer than three wheels carried load.
    WheelLift,
    /// Loaded wheels spun without advancing.
    TractionLoss,
    /// Loaded wheels neither spinning nor advancing, the body clear.
    Blocked,
}

impl Cause {
    /// Every cause, in the order of the tests above.
    pub const ALL: [Cause; 4] = [
        Cause::HighCentred,
        Cause::WheelLift,
        Cause::TractionLoss,
        Cause::Blocked,
    ];

    /// Name as written in results (kebab-case).
    pub fn name(self) -> &'static str {
        match self {
            Cause::HighCentred => "high-centred",
            Cause::WheelLift => "wheel-lift",
            Cause::TractionLoss => "traction-loss",
            Cause::Blocked => "blocked",
        }
    }
}

/// Share of the rover's weight the body must carry, on average over the stuck window, for a
/// stop to count as high-centred (0.25: a quarter of the weight, one wheel's share).
pub const HIGH_CENTRED_SHARE: f64 = 0.25;
/// Share of a quarter of the weight above which a wheel counts as loaded (0.1).
pub const LOADED_SHARE: f64 = 0.1;
/// Mean slip of the loaded wheels above which they count as spinning (0.5).
pub const SPINNING_SLIP: f64 = 0.5;

/// What the rover did over a stretch of time, as means over its steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Window {
    /// Mean normal load on the body columns, N.
    pub body_load: f64,
    /// Mean number of loaded wheels.
    pub loaded_wheels: f64,
    /// Mean slip of the loaded wheels (over loaded wheel-steps; 0 if none).
    pub slip: f64,
}

impl Window {
    /// The cause of a stop for a rover of weight `weight` (N) that did this over its last
    /// stuck window.
    pub fn cause(&self, weight: f64) -> Cause {
        if self.body_load > HIGH_CENTRED_SHARE * weight {
            Cause::HighCentred
        } else if self.loaded_wheels < 3.0 {
            Cause::WheelLift
        } else if self.slip > SPINNING_SLIP {
            Cause::TractionLoss
        } else {
            Cause::Blocked
        }
    }
}

/// Sums of per-step figures since the last history sample.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    steps: f64,
    body_load: f64,
    loaded: f64,
    slip: f64,
}

impl Sums {
    fn add(&mut self, report: &StepReport, loaded_above: f64) {
        self.steps += 1.0;
        self.body_load += report.body_load;
        for (load, slip) in report.wheel_load.iter().zip(&report.wheel_slip) {
            if *load > loaded_above {
                self.loaded += 1.0;
                self.slip += slip;
            }
        }
    }

    fn plus(self, o: Sums) -> Sums {
        Sums {
            steps: self.steps + o.steps,
            body_load: self.body_load + o.body_load,
            loaded: self.loaded + o.loaded,
            slip: self.slip + o.slip,
        }
    }

    fn window(&self) -> Window {
        let steps = self.steps.max(1.0);
        Window {
            body_load: self.body_load / steps,
            loaded_wheels: self.loaded / steps,
            slip: if self.loaded > 0.0 {
                self.slip / self.loaded
            } else {
                0.0
            },
        }
    }
}

/// A start pose: J's position across the start area and the heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartPose {
    /// x of J, m.
    pub x: f64,
    /// y of J, m.
    pub y: f64,
    /// Heading, rad (0 along +x).
    pub yaw: f64,
}

impl Protocol {
    /// x of the goal line on `map`, m.
    pub fn goal_line(&self, map: &Heightmap) -> f64 {
        let ((x0, x1), _) = map.extent();
        x0 + self.goal_x * (x1 - x0)
    }

    /// The start pose of trial `k`, drawn from (seed, k) alone, so that every design meets the
    /// same start on the same terrain.
    pub fn start_pose(&self, ground: &Ground, seed: u64, k: u64) -> StartPose {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Stream 2 of the study seed: terrains use stream 0 (their own seeds), defects stream 1.
        rng.set_stream(2);
        rng.set_word_pos(u128::from(k) * 16);
        let ((x0, x1), (y0, y1)) = ground.map().extent();
        let (w, l) = (y1 - y0, x1 - x0);
        let across: f64 = rng.random_range(-1.0..1.0);
        let yaw: f64 = rng.random_range(-1.0..1.0);
        StartPose {
            x: x0 + self.start_x * l,
            y: y0 + 0.5 * w + across * self.start_half_width * w,
            yaw: yaw * self.start_yaw,
        }
    }
}

/// What a trial measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialOutcome {
    /// How it ended.
    pub outcome: Outcome,
    /// Why a stuck or timed-out rover stopped (`None` for the other outcomes).
    pub cause: Option<Cause>,
    /// What the rover did over the last stuck window before the end.
    pub last_window: Window,
    /// Progress of J along x from the start, m.
    pub distance: f64,
    /// Driving time, s (settling excluded).
    pub time: f64,
    /// Mechanical energy drawn by the motors, J (regeneration not credited).
    pub energy: f64,
    /// Largest |pitch| of the base, rad.
    pub peak_pitch: f64,
    /// Largest |roll| of the base, rad.
    pub peak_roll: f64,
    /// Fraction of wheel-time with a wheel off the ground.
    pub wheel_lift: f64,
    /// Time with the body touching the ground, s.
    pub body_contact_time: f64,
    /// Mean wheel sinkage over the drive's wheel-steps, m (0 on rigid ground).
    pub mean_sinkage: f64,
    /// Largest wheel sinkage, m.
    pub max_sinkage: f64,
    /// Mean slip of the loaded wheels over the drive (0 if none was loaded).
    pub mean_slip: f64,
}

impl TrialOutcome {
    /// A trial that ended as `outcome` after `distance` m and `time` s, having drawn `energy`
    /// J, with no cause and nothing else measured (every other figure 0).
    pub fn ended(outcome: Outcome, distance: f64, time: f64, energy: f64) -> Self {
        Self {
            outcome,
            cause: None,
            last_window: Window::default(),
            distance,
            time,
            energy,
            peak_pitch: 0.0,
            peak_roll: 0.0,
            wheel_lift: 0.0,
            body_contact_time: 0.0,
            mean_sinkage: 0.0,
            max_sinkage: 0.0,
            mean_slip: 0.0,
        }
    }
}

/// One sample of a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Time since the drive started, s.
    pub time: f64,
    /// J, m.
    pub position: [f64; 3],
    /// Roll and pitch of the base, rad.
    pub roll: f64,
    /// Pitch of the base, rad.
    pub pitch: f64,
    /// Speed of J, m/s.
    pub speed: f64,
    /// Wheel loads, N (RL, RR, FL, FR).
    pub wheel_load: [f64; 4],
    /// Wheel centres (x, y), m.
    pub wheels: [[f64; 2]; 4],
    /// Body contact force, N.
    pub body_load: f64,
    /// Wheel sinkage, m (RL, RR, FL, FR; 0 on rigid ground).
    pub sinkage: [f64; 4],
}

/// Trace samples are kept this often, s.
const TRACE_PERIOD: f64 = 0.02;

/// Runs one trial of `model` on `ground` from `start`. A non-finite state is an error.
pub fn run_trial(
    model: &RoverModel,
    ground: &Ground,
    start: StartPose,
    protocol: &Protocol,
    omega_desired: f64,
    trace: Option<&mut Vec<TracePoint>>,
) -> Result<TrialOutcome, Diverged> {
    run_trial_with_ruts(model, ground, start, protocol, omega_desired, trace).map(|(out, _)| out)
}

/// [`run_trial`], also returning the ruts the rover left (soil only).
pub fn run_trial_with_ruts(
    model: &RoverModel,
    ground: &Ground,
    start: StartPose,
    protocol: &Protocol,
    omega_desired: f64,
    trace: Option<&mut Vec<TracePoint>>,
) -> Result<(TrialOutcome, Option<Ruts>), Diverged> {
    let mut scratch = Scratch::default();
    let out = drive(
        model,
        ground,
        start,
        protocol,
        omega_desired,
        trace,
        &mut scratch,
    )?;
    Ok((out, scratch.take_ruts()))
}

fn drive(
    model: &RoverModel,
    ground: &Ground,
    start: StartPose,
    protocol: &Protocol,
    omega_desired: f64,
    mut trace: Option<&mut Vec<TracePoint>>,
    scratch: &mut Scratch,
) -> Result<TrialOutcome, Diverged> {
    let mut state = place(model, ground, start);
    let dt = model.params.dt;
    let settle_steps = (protocol.settle / dt).round() as usize;
    for _ in 0..settle_steps {
        step(model, ground, &mut state, 0.0, scratch)?;
    }
    let ((x0, x1), (y0, y1)) = ground.map().extent();
    let goal = protocol.goal_line(ground.map());
    let (t0, start_x) = (state.time, state.position.x);
    let mut history = std::collections::VecDeque::from([Sample {
        t: 0.0,
        x: start_x,
        sums: Sums::default(),
    }]);
    let mut sums = Sums::default();
    let weight = model.mass() * GRAVITY;
    let loaded_above = LOADED_SHARE * weight / 4.0;
    let mut out = TrialOutcome::ended(Outcome::Timeout, 0.0, 0.0, 0.0);
    let (mut sinkage_sum, mut drive) = (0.0, Sums::default());
    let (mut lifted, mut samples) = (0usize, 0usize);
    let mut next_trace = 0.0;
    loop {
        let report = step(model, ground, &mut state, omega_desired, scratch)?;
        let t = state.time - t0;
        out.time = t;
        out.distance = state.position.x - start_x;
        out.energy += report.motor_power.max(0.0) * dt;
        let (roll, pitch) = state.roll_pitch();
        out.peak_roll = out.peak_roll.max(roll.abs());
        out.peak_pitch = out.peak_pitch.max(pitch.abs());
        lifted += report.wheel_load.iter().filter(|&&l| l <= 0.0).count();
        samples += 4;
        if report.body_load > 0.0 {
            out.body_contact_time += dt;
        }
        sums.add(&report, loaded_above);
        drive.add(&report, loaded_above);
        sinkage_sum += report.wheel_sinkage.iter().sum::<f64>();
        out.max_sinkage = report
            .wheel_sinkage
            .iter()
            .fold(out.max_sinkage, |a, &b| a.max(b));
        let wheels = wheel_centres(model, &state);
        if let Some(tr) = trace.as_deref_mut()
            && t >= next_trace
        {
            next_trace += TRACE_PERIOD;
            tr.push(TracePoint {
                time: t,
                position: [state.position.x, state.position.y, state.position.z],
                roll,
                pitch,
                speed: state.velocity.norm(),
                wheel_load: report.wheel_load,
                wheels: wheels.map(|w| [w.x, w.y]),
                body_load: report.body_load,
                sinkage: report.wheel_sinkage,
            });
        }
        let outside = wheels
            .iter()
            .any(|w| w.x < x0 || w.x > x1 || w.y < y0 || w.y > y1);
        let verdict = if state.position.x >= goal {
            Some(Outcome::Success)
        } else if outside {
            Some(Outcome::Out)
        } else if roll.abs() > protocol.tip_angle || pitch.abs() > protocol.tip_angle {
            Some(Outcome::Tipped)
        } else if stuck(&mut history, &mut sums, t, state.position.x, protocol) {
            Some(Outcome::Stuck)
        } else if t >= protocol.time_limit {
            Some(Outcome::Timeout)
        } else {
            None
        };
        if let Some(v) = verdict {
            out.outcome = v;
            out.last_window = history
                .iter()
                .skip(1)
                .fold(sums, |acc, h| acc.plus(h.sums))
                .window();
            if matches!(v, Outcome::Stuck | Outcome::Timeout) {
                out.cause = Some(out.last_window.cause(weight));
            }
            out.wheel_lift = lifted as f64 / samples.max(1) as f64;
            out.mean_sinkage = sinkage_sum / samples.max(1) as f64;
            out.mean_slip = drive.window().slip;
            return Ok(out);
        }
    }
}

/// A history sample: time, J's x and the step sums since the sample before.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    x: f64,
    sums: Sums,
}

/// Keeps samples over the stuck window (moving the step sums `sums` into each new sample);
/// true once a full window shows too little progress.
fn stuck(
    history: &mut std::collections::VecDeque<Sample>,
    sums: &mut Sums,
    t: f64,
    x: f64,
    p: &Protocol,
) -> bool {
    const SAMPLE: f64 = 0.05;
    if t - history.back().map_or(0.0, |h| h.t) >= SAMPLE {
        history.push_back(Sample {
            t,
            x,
            sums: std::mem::take(sums),
        });
    }
    while history.len() > 1 && t - history[1].t >= p.stuck_window {
        history.pop_front();
    }
    let old = history[0];
    t - old.t >= p.stuck_window && x - old.x < p.stuck_progress
}

fn wheel_centres(model: &RoverModel, state: &State) -> [Vector3<f64>; 4] {
    let front = state.orientation * UnitQuaternion::from_euler_angles(state.joint_angle, 0.0, 0.0);
    model.wheels.map(|w| {
        let rot = if w.half == super::model::Half::Front {
            front
        } else {
            state.orientation
        };
        state.position + rot * w.centre_in_half
    })
}

/// The rover at `start`, lifted so that no wheel or body point starts inside the ground.
fn place(model: &RoverModel, ground: &Ground, start: StartPose) -> State {
    let p = &model.params;
    let mut state = State::at_rest(Vector3::new(start.x, start.y, 0.0), start.yaw);
    let reach = 0.5
        * p.body_length
            .max(p.wheelbase + 2.0 * model.radius)
            .hypot(p.track + model.radius);
    // The exact maximum, not the culling bound: the start must not depend on how the
    // ground is indexed.
    let top = ground.map().max_over(
        start.x - reach,
        start.x + reach,
        start.y - reach,
        start.y + reach,
    );
    let lowest = model
        .wheels
        .iter()
        .map(|w| w.centre_in_half.z - model.radius)
        .chain(model.columns.iter().map(|c| c.at_in_half.z))
        .fold(f64::INFINITY, f64::min);
    state.position.z = top - lowest + 0.002;
    state
}
