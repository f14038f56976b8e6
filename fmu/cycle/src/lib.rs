//! The drive-cycle FMU (`cycle.fmu`, modelIdentifier `cycle`): the table of a drive cycle,
//! read from the FMU's `resources/cycle.csv` (`time_s,speed_mps[,grade]`), as outputs for any
//! master: `speed` and `grade` at the current time and `speedAhead`, the trace
//! `lookAheadTime` later, by linear interpolation, held beyond the table's ends. It is how a
//! system exported as SSP (`vehsim export-ssp`) carries its cycle to tools that have no cycle
//! source of their own. Packaged with the bundled UDDS; the export puts the chosen cycle in.

pub mod table;
pub mod variables;

use std::path::Path;

use fmi2::{Failure, Log, ModelInfo, Store};
use serde::{Deserialize, Serialize};

use crate::table::CycleTable;
use crate::variables::{MODEL_INFO, vr};

/// The cycle FMU's model: the table, read at instantiation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Cycle {
    table: CycleTable,
    look_ahead_s: f64,
}

impl Cycle {
    fn write_outputs(&self, store: &mut Store, time: f64) {
        store.real[vr::TIME as usize] = time;
        store.real[vr::SPEED as usize] = self.table.speed(time);
        store.real[vr::SPEED_AHEAD as usize] = self.table.speed(time + self.look_ahead_s);
        store.real[vr::GRADE as usize] = self.table.grade(time);
    }
}

impl fmi2::Model for Cycle {
    fn info() -> &'static ModelInfo {
        &MODEL_INFO
    }

    fn instantiate(resource_dir: Option<&Path>) -> Result<Self, String> {
        let Some(dir) = resource_dir else {
            return Err(
                "cycle: no resource location: the cycle table is resources/cycle.csv".into(),
            );
        };
        let path = dir.join("cycle.csv");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cycle: cannot read {}: {e}", path.display()))?;
        let table =
            CycleTable::parse(&text).map_err(|e| format!("cycle: resources/cycle.csv: {e}"))?;
        Ok(Cycle {
            table,
            look_ahead_s: 1.0,
        })
    }

    fn initialize(
        &mut self,
        store: &mut Store,
        start_time: f64,
        _log: &dyn Log,
    ) -> Result<(), String> {
        let look_ahead = store.real[vr::LOOK_AHEAD_TIME as usize];
        if !(look_ahead.is_finite() && look_ahead >= 0.0) {
            return Err(format!(
                "cycle.lookAheadTime = {look_ahead} s: must be finite and >= 0"
            ));
        }
        self.look_ahead_s = look_ahead;
        self.write_outputs(store, start_time);
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        _log: &dyn Log,
    ) -> Result<(), Failure> {
        self.write_outputs(store, time + step);
        Ok(())
    }
}

fmi2::export_fmu!(Cycle);
