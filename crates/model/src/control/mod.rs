//! Controllers (paper §2, §2.1; docs/export.md, "The controller"): one local MLP per
//! module, the global MLP in the root, communication with a one-tick delay, and the
//! sinusoidal torque with the speed–torque curve and the torque clamp.
//!
//! The controller is engine-neutral: a backend fills one [`ModuleReading`] per module, the
//! controller turns readings into joint torques. Nothing here allocates after
//! [`Controller::new`].

use crate::genome::{Genome, Mlp, SensorChannel, MLP_INPUTS, MLP_OUTPUTS, SENSOR_SLOTS};
use crate::phenotype::Phenotype;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The `[control]` config section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// MLP update rate (Hz); the sine is evaluated every physics step.
    pub rate: f64,
    /// Linear speed that normalises to 1 (m/s).
    pub linvel_scale: f64,
    /// Angular speed that normalises to 1 (rad/s).
    pub angvel_scale: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            rate: 100.0,
            linvel_scale: 0.5,
            angvel_scale: 2.0 * PI,
        }
    }
}

/// Raw sensor values of one module, as read from the engine in SI units and module frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModuleReading {
    /// Angle of the module's joint to its parent (rad); 0 for the root.
    pub joint_angle: f64,
    /// Speed of that joint (rad/s).
    pub joint_speed: f64,
    /// Motor torque applied at that joint (N·m).
    pub joint_torque: f64,
    /// Unit gravity direction in the module frame.
    pub gravity: [f64; 3],
    /// Linear velocity in the module frame (m/s).
    pub linvel: [f64; 3],
    /// Angular velocity in the module frame (rad/s).
    pub angvel: [f64; 3],
    /// Normal contact force on the module (N); > 0 means touching.
    pub touch: f64,
}

/// Limits the controller applies to every motor (from `[physics]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLimits {
    pub torque_limit: f64,
    pub max_joint_speed: f64,
}

/// Speed–torque curve then clamp (paper §2.2; docs/export.md, "The torque law"): torque
/// pushing along the motion is scaled by max(0, 1 − |ω|/ω_max), then clamped to ±τ_max.
#[inline]
pub fn motor_torque(tau: f64, omega: f64, limits: &MotorLimits) -> f64 {
    let t = if tau * omega > 0.0 {
        tau * (1.0 - omega.abs() / limits.max_joint_speed).max(0.0)
    } else {
        tau
    };
    t.clamp(-limits.torque_limit, limits.torque_limit)
}

/// The speed–torque curve evaluated at the start of a step cannot stop a light module
/// from overshooting ω_max within that step (an 8 cm cube under 1.75 N·m gains ~6 rad/s in
/// 2 ms). So the torque is also capped to what brings the joint, on its own, exactly to
/// ω_max by the end of the step: |τ| ≤ (ω_max − sgn(τ)·ω) / (dt · (M⁻¹)_jj).
#[inline]
pub fn cap_for_step(tau: f64, omega: f64, inv_inertia: f64, dt: f64, limits: &MotorLimits) -> f64 {
    if tau == 0.0 || inv_inertia <= 0.0 {
        return tau;
    }
    let headroom = (limits.max_joint_speed - tau.signum() * omega).max(0.0);
    let cap = headroom / (dt * inv_inertia);
    tau.signum() * tau.abs().min(cap)
}

#[inline]
fn clamp1(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

/// One module's controller instance.
#[derive(Clone, Debug)]
struct Local {
    mlp: Mlp,
    sensors: [SensorChannel; SENSOR_SLOTS],
    parent: Option<usize>,
    children: Vec<usize>,
    /// Half range of the module's joint (normalises the angle); 1 for the root.
    range: f64,
}

/// The whole robot's controller.
#[derive(Clone, Debug)]
pub struct Controller {
    locals: Vec<Local>,
    global: Mlp,
    freq_range: [f64; 2],
    limits: MotorLimits,
    scales: ControlConfig,
    // State (reset by `reset`).
    comm: Vec<f64>,
    comm_next: Vec<f64>,
    amplitude: Vec<f64>,
    phase: Vec<f64>,
    broadcast: f64,
    gain: f64,
    frequency: f64,
    /// Oscillator phase 2π∫f dt (integrated, so a change of f never makes the sine jump).
    theta: f64,
    // Scratch.
    input: [f64; MLP_INPUTS],
    output: [f64; MLP_OUTPUTS],
    scratch: Vec<f64>,
}

impl Controller {
    /// Instantiates the genome's controllers on its developed body.
    pub fn new(
        genome: &Genome,
        body: &Phenotype,
        limits: MotorLimits,
        scales: &ControlConfig,
    ) -> Self {
        let locals: Vec<Local> = body
            .modules
            .iter()
            .map(|m| {
                let node = &genome.nodes[m.node];
                Local {
                    mlp: node.controller.clone(),
                    sensors: node.sensors,
                    parent: m.parent,
                    children: m.children.clone(),
                    range: m.joint.map_or(1.0, |j| body.joints[j].range.max(1e-6)),
                }
            })
            .collect();
        let width = locals
            .iter()
            .map(|l| l.mlp.max_width())
            .chain(std::iter::once(genome.global.max_width()))
            .max()
            .unwrap_or(MLP_INPUTS)
            .max(MLP_INPUTS);
        let n = locals.len();
        let mut c = Controller {
            locals,
            global: genome.global.clone(),
            freq_range: genome.freq_range,
            limits,
            scales: scales.clone(),
            comm: vec![0.0; n],
            comm_next: vec![0.0; n],
            amplitude: vec![0.0; n],
            phase: vec![0.0; n],
            broadcast: 0.0,
            gain: 0.0,
            frequency: genome.freq_range[0],
            theta: 0.0,
            input: [0.0; MLP_INPUTS],
            output: [0.0; MLP_OUTPUTS],
            scratch: vec![0.0; 2 * width],
        };
        c.reset();
        c
    }

    /// Number of module instances.
    pub fn modules(&self) -> usize {
        self.locals.len()
    }

    /// Clears all state: communication, outputs, oscillator phase.
    pub fn reset(&mut self) {
        self.comm.iter_mut().for_each(|x| *x = 0.0);
        self.comm_next.iter_mut().for_each(|x| *x = 0.0);
        self.amplitude.iter_mut().for_each(|x| *x = 0.0);
        self.phase.iter_mut().for_each(|x| *x = 0.0);
        self.broadcast = 0.0;
        self.gain = 0.0;
        self.frequency = self.freq_range[0];
        self.theta = 0.0;
    }

    /// Normalised value of one sensor channel (about [−1, 1]).
    fn channel(&self, c: SensorChannel, r: &ModuleReading, range: f64) -> f64 {
        normalised(c, r, range, &self.limits, &self.scales)
    }

    /// One control tick: runs the global and every local MLP on the readings. Communication
    /// inputs are the previous tick's outputs (one-tick delay).
    pub fn tick(&mut self, readings: &[ModuleReading]) {
        debug_assert_eq!(readings.len(), self.locals.len());
        let n = self.locals.len();
        // Global controller: root orientation (gravity in root frame), velocities, mean comm.
        let root = &readings[0];
        let mean_comm = self.comm.iter().sum::<f64>() / n.max(1) as f64;
        let s = &self.scales;
        let gin = [
            root.gravity[0],
            root.gravity[1],
            root.gravity[2],
            clamp1(root.linvel[0] / s.linvel_scale),
            clamp1(root.linvel[1] / s.linvel_scale),
            clamp1(root.linvel[2] / s.linvel_scale),
            clamp1(root.angvel[0] / s.angvel_scale),
            clamp1(root.angvel[1] / s.angvel_scale),
            clamp1(root.angvel[2] / s.angvel_scale),
            mean_comm,
        ];
        self.input = gin;
        self.global
            .forward(&self.input, &mut self.scratch, &mut self.output);
        let previous_broadcast = self.broadcast;
        let [b, g, f] = self.output;
        let [lo, hi] = self.freq_range;
        for (i, reading) in readings.iter().enumerate().take(n) {
            let l = &self.locals[i];
            for (k, &c) in l.sensors.iter().enumerate() {
                self.input[k] = self.channel(c, reading, l.range);
            }
            self.input[SENSOR_SLOTS] = l.parent.map_or(0.0, |p| self.comm[p]);
            self.input[SENSOR_SLOTS + 1] = if l.children.is_empty() {
                0.0
            } else {
                l.children.iter().map(|&c| self.comm[c]).sum::<f64>() / l.children.len() as f64
            };
            self.input[SENSOR_SLOTS + 2] = previous_broadcast;
            let l = &self.locals[i];
            l.mlp
                .forward(&self.input, &mut self.scratch, &mut self.output);
            self.comm_next[i] = self.output[0];
            self.amplitude[i] = self.output[1];
            self.phase[i] = self.output[2];
        }
        std::mem::swap(&mut self.comm, &mut self.comm_next);
        self.broadcast = b;
        self.gain = (g + 1.0) / 2.0;
        self.frequency = lo + (hi - lo) * (f + 1.0) / 2.0;
    }

    /// Advances the oscillator by one physics step of `dt` seconds.
    #[inline]
    pub fn advance(&mut self, dt: f64) {
        self.theta += 2.0 * PI * self.frequency * dt;
    }

    /// Motor torque of module `m`'s joint (m ≥ 1) whose speed is `omega` and effective
    /// inverse inertia `inv_inertia`, for a step of `dt`:
    /// τ = τ_max · g · (a+1)/2 · sin(θ + πφ), then the speed–torque curve, the clamp and
    /// the one-step speed cap ([`cap_for_step`]).
    #[inline]
    pub fn torque(&self, m: usize, omega: f64, inv_inertia: f64, dt: f64) -> f64 {
        let a = (self.amplitude[m] + 1.0) / 2.0;
        let tau =
            self.limits.torque_limit * self.gain * a * (self.theta + PI * self.phase[m]).sin();
        cap_for_step(
            motor_torque(tau, omega, &self.limits),
            omega,
            inv_inertia,
            dt,
            &self.limits,
        )
    }

    /// Current global gain g ∈ [0, 1] and frequency f (Hz).
    pub fn gain_and_frequency(&self) -> (f64, f64) {
        (self.gain, self.frequency)
    }
}

/// A sensor channel normalised as the controller normalises it for its MLP (about
/// [−1, 1]): what each MLP input slot sees, also offered to policies by `eval::episode`.
pub fn normalised(
    c: SensorChannel,
    r: &ModuleReading,
    range: f64,
    limits: &MotorLimits,
    s: &ControlConfig,
) -> f64 {
    let clamp1 = |x: f64| x.clamp(-1.0, 1.0);
    match c {
        SensorChannel::None => 0.0,
        SensorChannel::JointAngle => clamp1(r.joint_angle / range),
        SensorChannel::JointSpeed => clamp1(r.joint_speed / limits.max_joint_speed),
        SensorChannel::JointTorque => clamp1(r.joint_torque / limits.torque_limit),
        SensorChannel::GravityX => r.gravity[0],
        SensorChannel::GravityY => r.gravity[1],
        SensorChannel::GravityZ => r.gravity[2],
        SensorChannel::LinVelX => clamp1(r.linvel[0] / s.linvel_scale),
        SensorChannel::LinVelY => clamp1(r.linvel[1] / s.linvel_scale),
        SensorChannel::LinVelZ => clamp1(r.linvel[2] / s.linvel_scale),
        SensorChannel::AngVelX => clamp1(r.angvel[0] / s.angvel_scale),
        SensorChannel::AngVelY => clamp1(r.angvel[1] / s.angvel_scale),
        SensorChannel::AngVelZ => clamp1(r.angvel[2] / s.angvel_scale),
        SensorChannel::Touch => {
            if r.touch > 1e-9 {
                1.0
            } else {
                0.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: MotorLimits = MotorLimits {
        torque_limit: 1.75,
        max_joint_speed: 5.0,
    };

    #[test]
    fn speed_torque_curve_and_clamp() {
        assert_eq!(motor_torque(1.0, 0.0, &L), 1.0);
        assert_eq!(motor_torque(1.0, 2.5, &L), 0.5); // along the motion: halved at 2.5 rad/s
        assert_eq!(motor_torque(1.0, -2.5, &L), 1.0); // braking is not reduced
        assert_eq!(motor_torque(1.0, 6.0, &L), 0.0); // beyond 5 rad/s: none
        assert_eq!(motor_torque(9.0, 0.0, &L), 1.75);
        assert_eq!(motor_torque(-9.0, 1.0, &L), -1.75);
    }

    #[test]
    fn one_step_cap_stops_at_the_speed_limit() {
        // I⁻¹ = 1000, dt = 0.002: full torque 1.75 would add 3.5 rad/s in a step.
        assert_eq!(cap_for_step(1.75, 0.0, 1000.0, 0.002, &L), 1.75);
        assert!((cap_for_step(1.75, 4.0, 1000.0, 0.002, &L) - 0.5).abs() < 1e-12);
        assert_eq!(cap_for_step(1.75, 6.0, 1000.0, 0.002, &L), 0.0);
        // Braking is never reduced below what stops at −ω_max.
        assert_eq!(cap_for_step(-1.75, 4.0, 1000.0, 0.002, &L), -1.75);
        assert_eq!(cap_for_step(1.0, 0.0, 0.0, 0.002, &L), 1.0);
    }
}
