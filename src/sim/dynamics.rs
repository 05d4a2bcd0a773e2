//! Equations of motion of the two-half rover (paper eq 23) and one integration step.
//!
//! Generalised velocities u = (v_J, ω, φ̇): the joint point's velocity, the base's angular
//! velocity (world frame) and, when the joint is FREE, the roll rate of the front half. Each half
//! k moves with v_k = J_k u; the mass matrix is Σ J_kᵀ diag(m_k, I_k) J_k and the generalised
//! force Σ J_kᵀ (external wrench − inertial bias), which eliminates the joint's reaction. Wheel
//! spins are separate coordinates: the tyre force responds to spin far faster than a light wheel
//! can follow at 0.5 ms, so each spin is advanced by a backward-Euler step on the tyre torque's
//! linearisation (semi-implicit), with the motor's reflected inertia added to the wheel's. The
//! base is advanced by semi-implicit (symplectic) Euler. Wheel-spin gyroscopic coupling with the
//! body's rotation is neglected (spin inertia ~1e-3 of the body's).

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use super::body::{ColumnCache, body_contact};
use super::model::{GRAVITY, Half, RoverModel};
use super::soil_wheel::{PlatePress, SoilScratch, SoilWheel};
use crate::rover::{
    ContactCache, Joint, MAX_DISKS, Rates, Section, SectionLaw, SoilSection, TyreElement, WheelPose,
};
use crate::terrain::{Ground, KeptMax, Ruts};

/// The rover's state.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time, s.
    pub time: f64,
    /// Position of the joint point J, m (world).
    pub position: Vector3<f64>,
    /// Orientation of the base (rear half).
    pub orientation: UnitQuaternion<f64>,
    /// Velocity of J, m/s (world).
    pub velocity: Vector3<f64>,
    /// Angular velocity of the base, rad/s (world).
    pub angular_velocity: Vector3<f64>,
    /// Joint roll angle of the front half relative to the base, rad.
    pub joint_angle: f64,
    /// Joint roll rate, rad/s.
    pub joint_rate: f64,
    /// Wheel spins relative to their carriers, rad/s (RL, RR, FL, FR; forward positive).
    pub spin: [f64; 4],
    /// Motor torques held since the last control update, N·m at the wheel.
    pub motor_torque: [f64; 4],
    /// On soil, each tyre's radial deflection under each disk, m: the disk's rigid tread ring
    /// sits this far up from the hub (0 on rigid ground, where the element law carries the
    /// tyre's compliance).
    pub tyre_deflection: [[f64; MAX_DISKS]; 4],
    /// On soil, how each tyre's slip split between its tread and the soil under each disk at
    /// the last step: the tread's longitudinal slip (positive driving) and the soil's fraction
    /// of the lateral slip ratio. The next step starts from it (unused on rigid ground, where
    /// the tread takes all the slip).
    pub tread_split: [[[f64; 2]; MAX_DISKS]; 4],
}

/// What one step measured, for the trial protocol and traces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Normal load on each wheel, N.
    pub wheel_load: [f64; 4],
    /// Total normal force from the body columns, N.
    pub body_load: f64,
    /// Mechanical power of the motors, W (≥ 0 counts as drawn).
    pub motor_power: f64,
    /// Longitudinal slip of each wheel, (v_w − v) / max(|v_w|, |v|, 1 mm/s): the tread speed
    /// v_w = Rω against the hub's speed v along its carrier's forward axis; 1 when the wheel
    /// spins in place, 0 when it rolls, negative when it skids.
    pub wheel_slip: [f64; 4],
    /// Sinkage of each wheel on soil: its deepest rim point below the original surface, m
    /// (0 on rigid ground).
    pub wheel_sinkage: [f64; 4],
}

/// A non-finite state: an error, never an outcome.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the simulation diverged (non-finite state) at t = {time} s")]
pub struct Diverged {
    /// When, s.
    pub time: f64,
}

type Mat7 = SMatrix<f64, 7, 7>;
type Vec7 = SVector<f64, 7>;

/// Per-half kinematics at the current state.
pub(super) struct HalfFrame {
    pub(super) rot: UnitQuaternion<f64>,
    pub(super) omega: Vector3<f64>,
    pub(super) com: Vector3<f64>,
}

/// Forces accumulated on the two halves: total force and torque about each half's CoM.
#[derive(Default)]
pub(super) struct Wrenches {
    pub(super) force: [Vector3<f64>; 2],
    pub(super) torque: [Vector3<f64>; 2],
}

impl State {
    /// The rover at rest with J at `position` and heading `yaw` (rad), motors idle.
    pub fn at_rest(position: Vector3<f64>, yaw: f64) -> Self {
        Self {
            time: 0.0,
            position,
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            joint_angle: 0.0,
            joint_rate: 0.0,
            spin: [0.0; 4],
            motor_torque: [0.0; 4],
            tyre_deflection: [[0.0; MAX_DISKS]; 4],
            tread_split: [[[0.0; 2]; MAX_DISKS]; 4],
        }
    }

    pub(super) fn half(&self, model: &RoverModel, h: Half) -> HalfFrame {
        let axis = self.orientation * Vector3::x_axis();
        let (rot, omega) = match h {
            Half::Rear => (self.orientation, self.angular_velocity),
            Half::Front => (
                self.orientation * UnitQuaternion::from_euler_angles(self.joint_angle, 0.0, 0.0),
                self.angular_velocity + axis.into_inner() * self.joint_rate,
            ),
        };
        let com = self.position + rot * model.halves[h as usize].com;
        HalfFrame { rot, omega, com }
    }

    /// Velocity of a world point `x` riding on a half with angular velocity `omega`: J lies on
    /// the roll axis, so both halves' points move with v_J + ω_k × (x − J).
    pub(super) fn point_velocity(&self, omega: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
        self.velocity + omega.cross(&(x - self.position))
    }

    /// Roll and pitch of the base, rad.
    pub fn roll_pitch(&self) -> (f64, f64) {
        let (r, p, _) = self.orientation.euler_angles();
        (r, p)
    }
}

/// A linearised tyre damper: the force at a point of half `half` falls by `c · v` N for a
/// velocity `v` (m/s) of that point (`c` symmetric, N·s/m; one per wheel, summing its
/// sections). Treated implicitly (M + dt·C), since C/|v| tyre stiffness makes these dampers
/// far too stiff for an explicit step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Damper {
    pub(super) half: usize,
    pub(super) point: Vector3<f64>,
    pub(super) c: Matrix3<f64>,
}

/// A contact section with the tyre's frame and the centre's velocity in it.
#[derive(Debug, Clone, Copy)]
struct FramedSection {
    /// The tyre law at the section's normal force.
    law: SectionLaw,
    /// Longitudinal and lateral tangents.
    t_long: Vector3<f64>,
    t_lat: Vector3<f64>,
    /// Contact point relative to the wheel centre, m.
    arm: Vector3<f64>,
    /// The centre's velocity along `t_long` and `t_lat`, m/s.
    v: f64,
    v_lat: f64,
    /// The sign of `v_lat` (0 when it is 0): the lateral force opposes it.
    side: f64,
    /// The section's normal force vector, N, and its point, m.
    force: Vector3<f64>,
    point: Vector3<f64>,
}

impl FramedSection {
    /// The tyre's tangential force at tread speed `v_w` (m/s) — longitudinal plus lateral,
    /// the lateral opposing the sideways motion — and its partial derivatives in the speeds
    /// (v, |v_lat|, v_w) along the section's tangents, N·s/m.
    fn tangential(&self, v_w: f64) -> (Vector3<f64>, [Rates; 2]) {
        let ((ft, fa), rates) = self.law.response(self.v, self.v_lat, v_w);
        (self.t_long * ft - self.t_lat * (fa * self.side), rates)
    }
}

/// Scratch buffers reused between steps.
#[derive(Debug, Default)]
pub struct Scratch {
    sections: Vec<Section>,
    /// Each wheel's contact bounds, kept from step to step.
    contact: [ContactCache; 4],
    dampers: Vec<Damper>,
    patches: Vec<FramedSection>,
    /// The highest ground under each half's columns.
    body: [KeptMax; 2],
    /// Each half's columns that may touch.
    columns: [ColumnCache; 2],
    soil_sections: Vec<SoilSection>,
    /// On soil, each wheel's contact bounds at its hub, for its tyre's elements (kept apart
    /// from those at its tread rings, which lie a tyre's deflection higher).
    tyre_contact: [ContactCache; 4],
    /// The elements of the disk being stepped on soil.
    tyre_elements: Vec<TyreElement>,
    /// The plates a wheel on soil presses into the ruts after its step.
    plates: Vec<PlatePress>,
    /// What the wheels have pressed into soil so far (per trial: one ground).
    ruts: Option<Ruts>,
}

impl Scratch {
    /// The soil's memory of the trial so far, if the ground is soil.
    pub fn ruts(&self) -> Option<&Ruts> {
        self.ruts.as_ref()
    }

    /// Takes the soil's memory out (the trial is over).
    pub fn take_ruts(&mut self) -> Option<Ruts> {
        self.ruts.take()
    }
}

/// Advances `state` by `dt` on `terrain`, updating the motors when a control period starts.
pub fn step(
    model: &RoverModel,
    ground: &Ground,
    state: &mut State,
    omega_desired: f64,
    scratch: &mut Scratch,
) -> Result<StepReport, Diverged> {
    let p = &model.params;
    let dt = p.dt;
    let periods = |t: f64| (t / p.control_period + 1e-9).floor();
    if state.time == 0.0 || periods(state.time + dt) > periods(state.time) {
        control(model, state, omega_desired);
    }
    let frames = [
        state.half(model, Half::Rear),
        state.half(model, Half::Front),
    ];
    scratch.dampers.clear();
    let mut wrench = Wrenches::default();
    let mut report = StepReport::default();
    if ground.soil().is_some()
        && scratch
            .ruts
            .as_ref()
            .is_none_or(|r| r.ground() != ground.id())
    {
        scratch.ruts = Some(Ruts::new(ground));
    }
    for (i, mount) in model.wheels.iter().enumerate() {
        let f = &frames[mount.half as usize];
        let centre = state.position + f.rot * mount.centre_in_half;
        let axle = f.rot * Vector3::y();
        let pose = WheelPose {
            centre,
            axle,
            velocity: state.point_velocity(&f.omega, &centre),
            angular_velocity: f.omega,
        };
        if let (Some(soil), Some(ruts)) = (ground.soil(), scratch.ruts.as_mut()) {
            let on = SoilWheel {
                model,
                ground,
                soil,
                pose: &pose,
                half: mount.half as usize,
                com: f.com,
                carrier_spin: f.omega.dot(&axle),
            };
            on.step(
                state,
                i,
                ruts,
                SoilScratch {
                    cache: &mut scratch.contact[i],
                    sections: &mut scratch.soil_sections,
                    tyre_cache: &mut scratch.tyre_contact[i],
                    elements: &mut scratch.tyre_elements,
                    plates: &mut scratch.plates,
                },
                (&mut wrench, &mut scratch.dampers, &mut report),
            );
            continue;
        }
        model.wheel.sections(
            ground,
            &pose,
            &mut scratch.contact[i],
            &mut scratch.sections,
        );
        let carrier_spin = f.omega.dot(&axle);
        let k = mount.half as usize;
        // The sections' geometry is fixed while the spin is solved: compute it once.
        let patches = &mut scratch.patches;
        patches.clear();
        let wheel_load: f64 = (scratch.sections.iter())
            .map(|s| s.force.dot(&s.normal).max(0.0))
            .sum();
        patches.extend(scratch.sections.iter().filter_map(|s| {
            let n = s.normal;
            let t_long = axle.cross(&n).try_normalize(1e-12)?;
            let t_lat = n.cross(&t_long);
            let v_lat = pose.velocity.dot(&t_lat);
            Some(FramedSection {
                law: SectionLaw::new(&model.tyre, s.force.dot(&n), wheel_load),
                t_long,
                t_lat,
                arm: s.point - centre,
                v: pose.velocity.dot(&t_long),
                v_lat,
                side: if v_lat > 0.0 {
                    1.0
                } else if v_lat < 0.0 {
                    -1.0
                } else {
                    0.0
                },
                force: s.force,
                point: s.point,
            })
        }));
        let patches = &scratch.patches;
        // v_w = Rω (eq 12): the tread band moves at the unloaded radius; the rubber compresses
        // radially, not along the tread.
        let tread = |spin: f64| (spin + carrier_spin) * model.radius;
        // The tyre torque about the axle and its slope in spin, dv_w/dω = R.
        let torque_at = |spin: f64| -> (f64, f64) {
            let v_w = tread(spin);
            patches.iter().fold((0.0, 0.0), |(torque, slope), p| {
                let (tangential, [d_ft, d_fa]) = p.tangential(v_w);
                let d_tangential = p.t_long * d_ft[2] - p.t_lat * (d_fa[2] * p.side);
                (
                    torque + p.arm.cross(&tangential).dot(&axle),
                    slope + p.arm.cross(&d_tangential).dot(&axle) * model.radius,
                )
            })
        };
        let spin = state.spin[i];
        // Linearised tyre torque in spin → backward-Euler spin update.
        let (tau, slope) = torque_at(spin);
        let motor = state.motor_torque[i];
        let j = model.spin_inertia;
        let new_spin = spin + dt * (motor + tau) / (j - dt * slope.min(0.0));
        let mut load = 0.0;
        let com = f.com;
        let mut damping = Matrix3::zeros();
        let v_w = tread(new_spin);
        for p in patches {
            let (tangential, [d_ft, d_fa]) = p.tangential(v_w);
            let force = p.force + tangential;
            // The carrier takes the contact force but not its moment about the axle, which
            // turns the wheel; the motor's reaction (below) closes the balance.
            wrench.force[k] += force;
            wrench.torque[k] +=
                (p.point - com).cross(&force) - axle * (p.point - centre).cross(&force).dot(&axle);
            // The forces' slopes in the centre's velocity, for the implicit dampers: the
            // longitudinal force falls as v rises, the lateral one grows with |v_lat|.
            let c_long = (-d_ft[0]).max(0.0);
            let c_lat = d_fa[1].max(0.0);
            damping +=
                p.t_long * p.t_long.transpose() * c_long + p.t_lat * p.t_lat.transpose() * c_lat;
        }
        if !patches.is_empty() {
            scratch.dampers.push(Damper {
                half: k,
                point: centre,
                c: damping,
            });
        }
        for s in &scratch.sections {
            load += s.force.norm();
        }
        // The motor's reaction turns the carrier the other way.
        wrench.torque[k] -= axle * motor;
        report.wheel_load[i] = load;
        let hub = pose.velocity.dot(&(f.rot * Vector3::x()));
        report.wheel_slip[i] = (v_w - hub) / v_w.abs().max(hub.abs()).max(1e-3);
        report.motor_power += motor * new_spin;
        state.spin[i] = new_spin;
    }
    report.body_load = body_contact(
        model,
        ground,
        state,
        &frames,
        (&mut scratch.body, &mut scratch.columns),
        &mut wrench,
        &mut scratch.dampers,
    );
    for (k, half) in model.halves.iter().enumerate() {
        wrench.force[k] += Vector3::new(0.0, 0.0, -half.mass * GRAVITY);
    }
    integrate(model, state, &frames, &wrench, &scratch.dampers, dt);
    state.time += dt;
    let finite = state
        .position
        .iter()
        .chain(state.velocity.iter())
        .all(|v| v.is_finite())
        && state.spin.iter().all(|v| v.is_finite())
        && state.joint_rate.is_finite();
    if finite {
        Ok(report)
    } else {
        Err(Diverged { time: state.time })
    }
}

/// Motor control (eq 24) through the gearbox: τ = K_p G² (ω_d − ω), limited to the stall torque.
fn control(model: &RoverModel, state: &mut State, omega_desired: f64) {
    let p = &model.params;
    let gain = p.motor_gain * p.gear_ratio * p.gear_ratio;
    for (tau, &w) in state.motor_torque.iter_mut().zip(&state.spin) {
        *tau = (gain * (omega_desired - w)).clamp(-p.stall_torque, p.stall_torque);
    }
}

/// Solves the equations of motion and advances the base and joint (semi-implicit Euler).
fn integrate(
    model: &RoverModel,
    state: &mut State,
    frames: &[HalfFrame; 2],
    w: &Wrenches,
    dampers: &[Damper],
    dt: f64,
) {
    let axis = (state.orientation * Vector3::x_axis()).into_inner();
    let free = model.joint == Joint::Free;
    let mut mass = Mat7::zeros();
    let mut force = Vec7::zeros();
    for (k, f) in frames.iter().enumerate() {
        let part = &model.halves[k];
        let r = f.com - state.position;
        let rot = f.rot.to_rotation_matrix();
        let inertia = rot.matrix() * part.inertia * rot.matrix().transpose();
        // J_k: rows (v_k; ω_k), columns (v_J; ω; φ̇).
        let mut jac = SMatrix::<f64, 6, 7>::zeros();
        jac.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&nalgebra::Matrix3::identity());
        jac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-r.cross_matrix()));
        jac.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&nalgebra::Matrix3::identity());
        let (mut acc_bias, mut alpha_bias) = (
            state
                .angular_velocity
                .cross(&state.angular_velocity.cross(&r)),
            Vector3::zeros(),
        );
        if k == Half::Front as usize && free {
            jac.fixed_view_mut::<3, 1>(0, 6).copy_from(&axis.cross(&r));
            jac.fixed_view_mut::<3, 1>(3, 6).copy_from(&axis);
            let spin_axis = state.angular_velocity.cross(&axis) * state.joint_rate;
            alpha_bias = spin_axis;
            acc_bias = spin_axis.cross(&r) + f.omega.cross(&f.omega.cross(&r));
        }
        let mut m6 = SMatrix::<f64, 6, 6>::zeros();
        m6.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(nalgebra::Matrix3::identity() * part.mass));
        m6.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        mass += jac.transpose() * m6 * jac;
        let lin = w.force[k] - acc_bias * part.mass;
        let ang = w.torque[k] - inertia * alpha_bias - f.omega.cross(&(inertia * f.omega));
        let mut wrench = SVector::<f64, 6>::zeros();
        wrench.fixed_rows_mut::<3>(0).copy_from(&lin);
        wrench.fixed_rows_mut::<3>(3).copy_from(&ang);
        force += jac.transpose() * wrench;
    }
    // Linearly implicit tyre damping: (M + dt·C) u̇ = Q, C = Σ Jₚᵀ c Jₚ over the wheels.
    for d in dampers {
        // The point's velocity v_J + ω × r (+ φ̇ a × r on the front half) = J_p u.
        let r = d.point - state.position;
        let mut jac = SMatrix::<f64, 3, 7>::zeros();
        jac.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        jac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-r.cross_matrix()));
        if d.half == Half::Front as usize && free {
            jac.fixed_view_mut::<3, 1>(0, 6).copy_from(&axis.cross(&r));
        }
        mass += jac.transpose() * (d.c * dt) * jac;
    }
    if !free {
        // The φ̇ column is empty: pin it.
        mass[(6, 6)] = 1.0;
        force[6] = 0.0;
    }
    let Some(chol) = mass.cholesky() else {
        state.velocity = Vector3::repeat(f64::NAN);
        return;
    };
    let accel = chol.solve(&force);
    state.velocity += Vector3::new(accel[0], accel[1], accel[2]) * dt;
    state.angular_velocity += Vector3::new(accel[3], accel[4], accel[5]) * dt;
    state.joint_rate += accel[6] * dt;
    state.position += state.velocity * dt;
    state.orientation =
        UnitQuaternion::from_scaled_axis(state.angular_velocity * dt) * state.orientation;
    state.joint_angle += state.joint_rate * dt;
}
