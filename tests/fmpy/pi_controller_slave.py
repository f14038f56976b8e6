"""A PI speed controller written in Python, packaged as an FMI 2.0 co-simulation FMU with
pythonfmu (`pythonfmu build -f pi_controller_slave.py`): a controller from outside vehsim that
drives powertrain.fmu in place of driver.fmu (tests/fmpy/test_pythonfmu_controller.py).

The same control law as the C controller in tests/fixtures/controller/pi_controller.c:

    e     = v_target - v
    u     = clamp(kp*e + I + kff*(v_ahead - v_target)/T_ahead, -1, 1)
    dI/dt = ki*e, unless u is saturated and e pushes it further
    u > 0: torque = max(u*T_full(w), governor), brake = 0
    u < 0: torque = governor, brake = -u*brake.maxTorque
    governor = clamp(kp_gov*(w_idle - w) + I_gov, 0, T_full(w)), holding idle speed

Gears from the shift schedule's speeds against the pedal, one shift per tcu.dwellTime at most;
at standstill the brakes hold the car. Data: the reference car's full-load torque curve (ADVISOR
FC_SI95, 1.9 L SI engine) and 4-speed shift schedule (ADVISOR), as in vehsim's reference
vehicle file."""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

RPM = math.pi / 30.0
MPH = 0.44704
FULL_LOAD_RPM = [500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0, 4500.0, 5000.0, 5500.0, 6000.0]
FULL_LOAD_NM = [112.32, 134.16, 146.64, 158.34, 165.36, 162.24, 159.12, 159.9, 165.36, 164.58, 160.68, 151.32]
UP_PEDAL_PCT = [0.0, 25.0, 35.0, 50.0, 90.0, 100.0]
UP_MPH = [
    [10.0, 10.0, 15.0, 23.0, 40.0, 40.0],  # 1 -> 2
    [30.0, 30.0, 30.0, 41.0, 70.0, 70.0],  # 2 -> 3
    [50.0, 50.0, 50.0, 60.0, 100.0, 100.0],  # 3 -> 4
]
DOWN_PEDAL_PCT = [0.0, 5.0, 40.0, 50.0, 90.0, 100.0]
DOWN_MPH = [
    [5.0, 5.0, 5.0, 5.0, 30.0, 30.0],  # 2 -> 1
    [20.0, 20.0, 25.0, 30.0, 50.0, 50.0],  # 3 -> 2
    [35.0, 35.0, 40.0, 50.0, 80.0, 80.0],  # 4 -> 3
]
GEARS = 4
GOVERNOR_KP = 2.0  # N.m per rad/s below idle
GOVERNOR_KI = 20.0  # N.m per rad below idle
REV_LIMIT_RPM = 6000.0
STANDSTILL_MPS = 0.3
HOLD_BRAKE_FRACTION = 0.3


def interpolate(xs, ys, x):
    """Linear interpolation, clamped at the ends."""
    if x <= xs[0]:
        return ys[0]
    for i in range(1, len(xs)):
        if x <= xs[i]:
            f = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return ys[i - 1] + f * (ys[i] - ys[i - 1])
    return ys[-1]


def full_load_torque(engine_speed):
    rpm = engine_speed / RPM
    return 0.0 if rpm >= REV_LIMIT_RPM else interpolate(FULL_LOAD_RPM, FULL_LOAD_NM, rpm)


def clamp(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


class PiController(Fmi2Slave):
    author = "vehsim"
    description = "PI speed controller in Python: engine torque, brake torque and gear commands that follow a drive cycle"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = {
            "cycle.speed": 0.0,
            "cycle.speedAhead": 0.0,
            "vehicle.speed": 0.0,
            "engine.speed": 800.0 * RPM,
            "engine.torqueCommand": 0.0,
            "brake.torqueCommand": 0.0,
            "controller.pedal": 0.0,
            "controller.kp": 10.0,
            "controller.ki": 1.0,
            "controller.feedForwardGain": 0.2,
            "controller.lookAheadTime": 1.0,
            "tcu.dwellTime": 2.0,
            "brake.maxTorque": 5150.0,
            "ecu.idleSpeed": 800.0 * RPM,
        }
        self.gear = 1
        self.integral = 0.0
        self.governor_integral = 0.0
        self.since_shift = 1e9
        self.look_ahead_set = False
        inputs = ["cycle.speed", "cycle.speedAhead", "vehicle.speed", "engine.speed"]
        outputs = ["engine.torqueCommand", "brake.torqueCommand", "controller.pedal"]
        for name in inputs:
            self.register_variable(
                Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                     getter=self._getter(name), setter=self._setter(name)),
                nested=False,
            )
        for name in outputs:
            self.register_variable(
                Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                     getter=self._getter(name)),
                nested=False,
            )
        self.register_variable(
            Integer("transmission.gearCommand", causality=Fmi2Causality.output,
                    variability=Fmi2Variability.discrete, getter=lambda: self.gear),
            nested=False,
        )
        for name in ["controller.kp", "controller.ki", "controller.feedForwardGain",
                     "controller.lookAheadTime", "tcu.dwellTime", "brake.maxTorque", "ecu.idleSpeed"]:
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                     getter=self._getter(name), setter=self._setter(name)),
                nested=False,
            )

    def _getter(self, name):
        return lambda: self.values[name]

    def _setter(self, name):
        def set_value(value):
            self.values[name] = value
            if name == "cycle.speedAhead":
                self.look_ahead_set = True
        return set_value

    def exit_initialization_mode(self):
        self.control(0.0)

    def do_step(self, current_time, step_size):
        self.control(step_size)
        return True

    def control(self, h):
        r = self.values
        target, speed, engine_speed = r["cycle.speed"], r["vehicle.speed"], r["engine.speed"]
        error = target - speed
        feed_forward = 0.0
        if self.look_ahead_set:
            feed_forward = r["controller.feedForwardGain"] * (r["cycle.speedAhead"] - target) / r["controller.lookAheadTime"]
        demand = r["controller.kp"] * error + self.integral + feed_forward
        pedal = clamp(demand, -1.0, 1.0)
        held = target < 1e-3 and speed < STANDSTILL_MPS
        if held:
            self.integral = 0.0
            pedal = min(pedal, 0.0)
        elif not ((demand > 1.0 and error > 0.0) or (demand < -1.0 and error < 0.0)):
            self.integral = clamp(self.integral + r["controller.ki"] * error * h, -1.0, 1.0)

        full = full_load_torque(engine_speed)
        idle_error = r["ecu.idleSpeed"] - engine_speed
        ceiling = full_load_torque(r["ecu.idleSpeed"])
        governor = clamp(GOVERNOR_KP * idle_error + self.governor_integral, 0.0, full)
        self.governor_integral = clamp(self.governor_integral + GOVERNOR_KI * idle_error * h, 0.0, ceiling)
        torque = max(governor, pedal * full) if pedal > 0.0 else governor
        brake = -pedal * r["brake.maxTorque"] if pedal < 0.0 else 0.0
        if held:
            brake = max(brake, HOLD_BRAKE_FRACTION * r["brake.maxTorque"])

        self.since_shift += h
        pedal_pct = 100.0 * max(pedal, 0.0)
        if self.since_shift >= r["tcu.dwellTime"]:
            g = self.gear
            if g < GEARS and speed > MPH * interpolate(UP_PEDAL_PCT, UP_MPH[g - 1], pedal_pct):
                self.gear = g + 1
            elif g > 1 and speed < MPH * interpolate(DOWN_PEDAL_PCT, DOWN_MPH[g - 2], pedal_pct):
                self.gear = g - 1
            if self.gear != g:
                self.since_shift = 0.0
        r["engine.torqueCommand"] = torque
        r["brake.torqueCommand"] = brake
        r["controller.pedal"] = pedal
