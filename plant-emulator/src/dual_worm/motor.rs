//! The geared DC motor that turns one worm, and its digital PI armature-current loop
//! (000 Sec. 6: motor output torque regulated by measuring the armature current).
//! L di/dt = V - R i - K_e omega, torque K_t i, V from the PI within the supply.

use super::config::WormMotorConfig;

/// One worm motor and its current loop (all values at the worm shaft).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WormMotor {
    kt: f64,
    resistance: f64,
    inductance: f64,
    supply: f64,
    current_limit: f64,
    kp: f64,
    ki: f64,
    current: f64,
    integral: f64,
    current_ref: f64,
    powered: bool,
}

impl WormMotor {
    /// An unpowered motor of `[plant.dual_worm.motor]`.
    pub fn new(c: &WormMotorConfig) -> Self {
        Self {
            kt: c.torque_constant,
            resistance: c.resistance_ohm,
            inductance: c.inductance_h,
            supply: c.supply_voltage_v,
            current_limit: c.current_limit_a,
            kp: c.current_kp,
            ki: c.current_ki,
            current: 0.0,
            integral: 0.0,
            current_ref: 0.0,
            powered: false,
        }
    }

    /// Powers the drive with torque demand `tau` (N m): current reference tau / K_t, clamped
    /// to the current limit.
    pub fn set_torque_demand(&mut self, tau: f64) {
        self.powered = true;
        let i = if tau.is_finite() { tau / self.kt } else { 0.0 };
        self.current_ref = i.clamp(-self.current_limit, self.current_limit);
    }

    /// Cuts the drive: open circuit, no current, no torque (the worm self-locks).
    pub fn unpower(&mut self) {
        self.powered = false;
        self.current = 0.0;
        self.integral = 0.0;
        self.current_ref = 0.0;
    }

    /// Whether the drive is powered.
    pub fn powered(&self) -> bool {
        self.powered
    }

    /// The armature current (A).
    pub fn current(&self) -> f64 {
        self.current
    }

    /// The torque on the worm now (N m).
    pub fn torque(&self) -> f64 {
        self.kt * self.current
    }

    /// Advances the current loop and the armature by `dt` at worm speed `omega` (rad/s):
    /// the PI runs at the physics sub-step rate (ASSUMPTION: the paper's PI rate is not
    /// reported), with conditional integration against wind-up.
    pub fn step(&mut self, omega: f64, dt: f64) {
        if !self.powered {
            return;
        }
        let e = self.current_ref - self.current;
        let v_free = self.kp * e + self.ki * self.integral;
        let v = v_free.clamp(-self.supply, self.supply);
        if v == v_free || v_free.signum() != e.signum() {
            self.integral += e * dt;
        }
        let di = (v - self.resistance * self.current - self.kt * omega) / self.inductance;
        self.current += di * dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> WormMotorConfig {
        WormMotorConfig {
            torque_constant: 1.5,
            resistance_ohm: 2.0,
            inductance_h: 2e-3,
            supply_voltage_v: 24.0,
            current_limit_a: 3.0,
            current_kp: 6.3,
            current_ki: 6300.0,
        }
    }

    #[test]
    fn the_current_loop_delivers_the_demanded_torque() {
        let mut m = WormMotor::new(&cfg());
        m.set_torque_demand(0.3);
        for _ in 0..2000 {
            m.step(1.0, 2e-5);
        }
        assert!((m.torque() - 0.3).abs() < 1e-3, "{}", m.torque());
    }

    #[test]
    fn an_unpowered_motor_gives_no_torque_and_the_demand_is_limited() {
        let mut m = WormMotor::new(&cfg());
        m.step(1.0, 2e-5);
        assert_eq!(m.torque(), 0.0);
        m.set_torque_demand(100.0);
        for _ in 0..5000 {
            m.step(0.0, 2e-5);
        }
        assert!((m.current() - 3.0).abs() < 1e-2, "{}", m.current());
        m.unpower();
        assert_eq!(m.torque(), 0.0);
    }
}
