//! The powertrain FMU writes the outputs that take an evaluation of its equations (engine
//! torque, fuel rate, converter and wheel signals) only when one of them is read: through the
//! real FMI API, what an importer reads is the same, bit for bit, whether it reads them at
//! every step or once, after setting the next step's inputs, or from an FMU state taken before
//! they were read.

use vehsim::car::EMBEDDED_POWERTRAIN_FMU;
use vehsim::fmi::{Fmu, Instance, ValueType};

const SIGNALS: [&str; 10] = [
    "vehicle.acceleration",
    "engine.torque",
    "engine.power",
    "engine.fuelRate",
    "transmission.inputSpeed",
    "transmission.outputSpeed",
    "torqueConverter.speedRatio",
    "torqueConverter.turbineTorque",
    "wheel.speed",
    "wheel.tractiveForce",
];

fn powertrain() -> Fmu {
    Fmu::from_archive_bytes("powertrain.fmu", EMBEDDED_POWERTRAIN_FMU).unwrap()
}

/// An instance in first gear.
fn initialized(fmu: &Fmu, name: &str) -> Instance {
    let mut instance = fmu.instantiate(name, false).unwrap();
    instance.setup_experiment(0.0, None, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    let gear = fmu
        .description()
        .value_references(&["transmission.gearCommand"], ValueType::Integer)
        .unwrap();
    instance.set_integer(&gear, &[1]).unwrap();
    instance.exit_initialization_mode().unwrap();
    instance
}

fn references(fmu: &Fmu, names: &[&str]) -> Vec<u32> {
    fmu.description()
        .value_references(names, ValueType::Real)
        .unwrap()
}

fn read(instance: &mut Instance, vrs: &[u32]) -> Vec<u64> {
    let mut values = vec![0.0; vrs.len()];
    instance.get_real(vrs, &mut values).unwrap();
    values.iter().map(|v| v.to_bits()).collect()
}

/// The throttle of step `n`: pulling away, then easing off.
fn torque_at(n: u32) -> f64 {
    if n < 150 { 80.0 } else { 20.0 }
}

#[test]
fn signals_read_late_are_those_of_the_step_they_follow() {
    let fmu = powertrain();
    let signals = references(&fmu, &SIGNALS);
    let [torque, speed] = references(&fmu, &["engine.torqueCommand", "vehicle.speed"])[..] else {
        unreachable!()
    };
    let mut every_step = initialized(&fmu, "every step");
    let mut late = initialized(&fmu, "late");
    let mut at_step = Vec::new();
    for n in 0..200 {
        let t = f64::from(n) * 0.01;
        for instance in [&mut every_step, &mut late] {
            instance.set_real(&[torque], &[torque_at(n)]).unwrap();
            instance.do_step(t, 0.01).unwrap();
        }
        at_step.push(read(&mut every_step, &signals));
        // The speed alone (what a master reads at every step) leaves the signals unread.
        assert_eq!(read(&mut late, &[speed]), read(&mut every_step, &[speed]));
    }
    // The next step's input set first: the outputs are still the last step's.
    late.set_real(&[torque], &[250.0]).unwrap();
    assert_eq!(read(&mut late, &signals), at_step[199]);
    // The signals move with the throttle, so equal reads are not equal by accident.
    assert_ne!(at_step[100], at_step[199]);
}

#[test]
fn an_fmu_state_taken_before_the_signals_were_read_holds_them() {
    let fmu = powertrain();
    let signals = references(&fmu, &SIGNALS);
    let [torque] = references(&fmu, &["engine.torqueCommand"])[..] else {
        unreachable!()
    };
    let mut reference = initialized(&fmu, "reference");
    let mut saved = initialized(&fmu, "saved");
    let mut expected = None;
    let mut state = None;
    for n in 0..120 {
        let t = f64::from(n) * 0.01;
        for instance in [&mut reference, &mut saved] {
            instance.set_real(&[torque], &[torque_at(n)]).unwrap();
            instance.do_step(t, 0.01).unwrap();
        }
        if n == 80 {
            expected = Some(read(&mut reference, &signals));
            state = Some(saved.get_fmu_state().unwrap());
        }
    }
    let state = state.unwrap();
    // The car has moved on since: restoring must bring the old signals back.
    assert_ne!(read(&mut reference, &signals), *expected.as_ref().unwrap());
    // Serialized and restored into a fresh instance, and restored into the one that took it.
    let bytes = saved.serialize_fmu_state(&state).unwrap();
    let mut fresh = initialized(&fmu, "fresh");
    let restored = fresh.deserialize_fmu_state(&bytes).unwrap();
    fresh.set_fmu_state(&restored).unwrap();
    assert_eq!(read(&mut fresh, &signals), *expected.as_ref().unwrap());
    saved.set_fmu_state(&state).unwrap();
    assert_eq!(read(&mut saved, &signals), expected.unwrap());
    saved.free_fmu_state(state).unwrap();
    fresh.free_fmu_state(restored).unwrap();
}
