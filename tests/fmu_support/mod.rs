//! The real FMUs (`powertrain.fmu`, `driver.fmu`, as the build script packages them) driven
//! through their C ABI directly: the binary is loaded with libloading and every one of the 34
//! fmi2 functions is called as an importer would, without the master's checks in between, so a
//! test can pass any arguments (NaN, NULL, wrong sizes) in any state. Unpacking and parsing the
//! description go through `vehsim::fmi::Fmu`.

#![allow(dead_code)] // Each test binary uses a part of the harness.

use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};
use std::ptr;
use std::sync::Mutex;

use fmi2::state::Function;
use fmi2::sys::*;
use vehsim::fmi::{Causality, Fmu, ModelDescription, ScalarVariable, ValueType, Variability};

pub const FMU_NAMES: [&str; 2] = ["powertrain", "driver"];

/// `target/fmu/<name>.fmu`, where the build script wrote it.
pub fn fmu_path(name: &str) -> PathBuf {
    let Some(dir) = option_env!("VEHSIM_FMU_DIR") else {
        panic!("VEHSIM_FMU_DIR was not set when this test was compiled: the FMUs were not built");
    };
    let path = Path::new(dir).join(format!("{name}.fmu"));
    assert!(path.is_file(), "{} does not exist", path.display());
    path
}

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type Plain = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Get<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut T) -> fmi2Status;
type Set<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const T) -> fmi2Status;
type StatusOf<T> = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;

/// Every fmi2 co-simulation function of one binary.
pub struct Api {
    pub get_types_platform: unsafe extern "C" fn() -> *const c_char,
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub instantiate: Instantiate,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup_experiment:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status,
    pub enter_initialization_mode: Plain,
    pub exit_initialization_mode: Plain,
    pub terminate: Plain,
    pub reset: Plain,
    pub get_real: Get<f64>,
    pub get_integer: Get<i32>,
    pub get_boolean: Get<fmi2Boolean>,
    pub get_string: Get<fmi2String>,
    pub set_real: Set<f64>,
    pub set_integer: Set<i32>,
    pub set_boolean: Set<fmi2Boolean>,
    pub set_string: Set<fmi2String>,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub de_serialize_fmu_state: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2Byte,
        usize,
        *mut fmi2FMUstate,
    ) -> fmi2Status,
    pub get_directional_derivative: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const u32,
        usize,
        *const f64,
        *mut f64,
    ) -> fmi2Status,
    pub set_real_input_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const i32,
        *const f64,
    ) -> fmi2Status,
    pub get_real_output_derivatives:
        unsafe extern "C" fn(fmi2Component, *const u32, usize, *const i32, *mut f64) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status,
    pub cancel_step: Plain,
    pub get_status: StatusOf<fmi2Status>,
    pub get_real_status: StatusOf<f64>,
    pub get_integer_status: StatusOf<i32>,
    pub get_boolean_status: StatusOf<fmi2Boolean>,
    pub get_string_status: StatusOf<fmi2String>,
}

/// # Safety
/// `T` must be the C type of the symbol.
unsafe fn symbol<T: Copy>(library: &libloading::Library, name: &str) -> T {
    let symbol = unsafe { library.get::<T>(name.as_bytes()) }
        .unwrap_or_else(|e| panic!("the FMU does not export {name}: {e}"));
    *symbol
}

/// One real FMU, unpacked, with its binary loaded and every function resolved.
pub struct RawFmu {
    pub name: &'static str,
    pub fmu: Fmu,
    pub api: Api,
    guid: CString,
    resources: CString,
    // Last: the function pointers above point into it.
    _library: libloading::Library,
}

impl RawFmu {
    pub fn open(name: &'static str) -> RawFmu {
        let fmu = Fmu::open(&fmu_path(name)).unwrap_or_else(|e| panic!("{name}.fmu: {e}"));
        // The importer has loaded the same file; dlopen returns that handle, counted.
        let library = unsafe { libloading::Library::new(fmu.binary_path()) }.unwrap();
        let api = unsafe {
            Api {
                get_types_platform: symbol(&library, "fmi2GetTypesPlatform"),
                get_version: symbol(&library, "fmi2GetVersion"),
                set_debug_logging: symbol(&library, "fmi2SetDebugLogging"),
                instantiate: symbol(&library, "fmi2Instantiate"),
                free_instance: symbol(&library, "fmi2FreeInstance"),
                setup_experiment: symbol(&library, "fmi2SetupExperiment"),
                enter_initialization_mode: symbol(&library, "fmi2EnterInitializationMode"),
                exit_initialization_mode: symbol(&library, "fmi2ExitInitializationMode"),
                terminate: symbol(&library, "fmi2Terminate"),
                reset: symbol(&library, "fmi2Reset"),
                get_real: symbol(&library, "fmi2GetReal"),
                get_integer: symbol(&library, "fmi2GetInteger"),
                get_boolean: symbol(&library, "fmi2GetBoolean"),
                get_string: symbol(&library, "fmi2GetString"),
                set_real: symbol(&library, "fmi2SetReal"),
                set_integer: symbol(&library, "fmi2SetInteger"),
                set_boolean: symbol(&library, "fmi2SetBoolean"),
                set_string: symbol(&library, "fmi2SetString"),
                get_fmu_state: symbol(&library, "fmi2GetFMUstate"),
                set_fmu_state: symbol(&library, "fmi2SetFMUstate"),
                free_fmu_state: symbol(&library, "fmi2FreeFMUstate"),
                serialized_fmu_state_size: symbol(&library, "fmi2SerializedFMUstateSize"),
                serialize_fmu_state: symbol(&library, "fmi2SerializeFMUstate"),
                de_serialize_fmu_state: symbol(&library, "fmi2DeSerializeFMUstate"),
                get_directional_derivative: symbol(&library, "fmi2GetDirectionalDerivative"),
                set_real_input_derivatives: symbol(&library, "fmi2SetRealInputDerivatives"),
                get_real_output_derivatives: symbol(&library, "fmi2GetRealOutputDerivatives"),
                do_step: symbol(&library, "fmi2DoStep"),
                cancel_step: symbol(&library, "fmi2CancelStep"),
                get_status: symbol(&library, "fmi2GetStatus"),
                get_real_status: symbol(&library, "fmi2GetRealStatus"),
                get_integer_status: symbol(&library, "fmi2GetIntegerStatus"),
                get_boolean_status: symbol(&library, "fmi2GetBooleanStatus"),
                get_string_status: symbol(&library, "fmi2GetStringStatus"),
            }
        };
        let guid = CString::new(fmu.description().guid.clone()).unwrap();
        let resources = CString::new(fmu.resource_uri()).unwrap();
        RawFmu {
            name,
            fmu,
            api,
            guid,
            resources,
            _library: library,
        }
    }

    pub fn description(&self) -> &ModelDescription {
        self.fmu.description()
    }

    /// A new co-simulation instance with a recording logger; panics if instantiation fails.
    pub fn instantiate(&self) -> RawInstance<'_> {
        self.try_instantiate(self.name, &self.guid)
            .unwrap_or_else(|log| panic!("{}: fmi2Instantiate failed: {log:?}", self.name))
    }

    /// fmi2Instantiate with `guid`; on failure, what was logged.
    pub fn try_instantiate(
        &self,
        instance_name: &str,
        guid: &CStr,
    ) -> Result<RawInstance<'_>, Vec<Entry>> {
        let log = Box::new(Mutex::new(Vec::new()));
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: recording_logger(),
            allocateMemory: Some(allocate),
            freeMemory: Some(release),
            stepFinished: None,
            componentEnvironment: ptr::from_ref::<Mutex<Vec<Entry>>>(&log).cast_mut().cast(),
        });
        let name = CString::new(instance_name).unwrap();
        let c = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                self.resources.as_ptr(),
                &*callbacks,
                fmi2False,
                fmi2False,
            )
        };
        if c.is_null() {
            return Err(log.into_inner().unwrap());
        }
        Ok(RawInstance {
            fmu: self,
            c,
            log,
            _callbacks: callbacks,
        })
    }

    /// The first variable accepted by `filter`, if any.
    pub fn find(&self, filter: impl Fn(&ScalarVariable) -> bool) -> Option<&ScalarVariable> {
        self.description().variables.iter().find(|v| filter(v))
    }

    pub fn value_reference(&self, name: &str) -> u32 {
        self.description()
            .variable(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.name))
            .value_reference
    }

    /// Value references of every variable of `value_type`, in listing order.
    pub fn references(&self, value_type: ValueType) -> Vec<u32> {
        self.description()
            .variables
            .iter()
            .filter(|v| v.kind.value_type() == value_type)
            .map(|v| v.value_reference)
            .collect()
    }

    /// Inputs and parameters that may be set (not constants).
    pub fn settable(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.description().variables.iter().filter(|v| {
            matches!(v.causality, Causality::Parameter | Causality::Input)
                && v.variability != Variability::Constant
        })
    }
}

pub use fmi2::testing::{Entry, recording_logger};

/// An instance; Drop calls fmi2FreeInstance.
pub struct RawInstance<'a> {
    pub fmu: &'a RawFmu,
    pub c: fmi2Component,
    log: Box<Mutex<Vec<Entry>>>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

// The layer keeps no thread affinity; each instance is used by one thread at a time.
unsafe impl Send for RawInstance<'_> {}

impl Drop for RawInstance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}

impl RawInstance<'_> {
    pub fn api(&self) -> &Api {
        &self.fmu.api
    }

    pub fn entries(&self) -> Vec<Entry> {
        self.log.lock().unwrap().clone()
    }

    pub fn last_message(&self) -> String {
        self.log
            .lock()
            .unwrap()
            .last()
            .map(|e| e.message.clone())
            .unwrap_or_default()
    }

    pub fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }

    pub fn setup(&self, start: f64) -> fmi2Status {
        unsafe { (self.api().setup_experiment)(self.c, fmi2False, 0.0, start, fmi2False, 0.0) }
    }

    pub fn enter_init(&self) -> fmi2Status {
        unsafe { (self.api().enter_initialization_mode)(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }

    /// Setup at 0, enter and exit initialization mode; panics unless all are fmi2OK.
    pub fn initialize(&self) {
        assert_eq!(self.setup(0.0), fmi2OK, "{:?}", self.entries());
        assert_eq!(self.enter_init(), fmi2OK, "{:?}", self.entries());
        assert_eq!(self.exit_init(), fmi2OK, "{:?}", self.entries());
    }

    pub fn terminate(&self) -> fmi2Status {
        unsafe { (self.api().terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        unsafe { (self.api().reset)(self.c) }
    }

    pub fn do_step(&self, time: f64, step: f64) -> fmi2Status {
        unsafe { (self.api().do_step)(self.c, time, step, fmi2True) }
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    pub fn real(&self, vr: u32) -> f64 {
        let mut value = [f64::NAN];
        assert_eq!(
            self.get_real(&[vr], &mut value),
            fmi2OK,
            "{:?}",
            self.entries()
        );
        value[0]
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().get_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[fmi2Boolean]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().set_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[u32], values: &mut [fmi2Boolean]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    pub fn set_string(&self, vrs: &[u32], values: &[&CStr]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        let pointers: Vec<fmi2String> = values.iter().map(|v| v.as_ptr()).collect();
        unsafe { (self.api().set_string)(self.c, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) }
    }

    /// Every Real, Integer and Boolean value as bit patterns, in listing order.
    pub fn snapshot(&self) -> Snapshot {
        let reals = self.fmu.references(ValueType::Real);
        let mut real = vec![0.0; reals.len()];
        assert_eq!(
            self.get_real(&reals, &mut real),
            fmi2OK,
            "{:?}",
            self.entries()
        );
        let integers = self.fmu.references(ValueType::Integer);
        let mut integer = vec![0; integers.len()];
        assert_eq!(self.get_integer(&integers, &mut integer), fmi2OK);
        let booleans = self.fmu.references(ValueType::Boolean);
        let mut boolean = vec![0; booleans.len()];
        assert_eq!(self.get_boolean(&booleans, &mut boolean), fmi2OK);
        Snapshot {
            real: real.iter().map(|v| v.to_bits()).collect(),
            integer,
            boolean,
        }
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut state: fmi2FMUstate = ptr::null_mut();
        let status = unsafe { (self.api().get_fmu_state)(self.c, &mut state) };
        assert_eq!(status, fmi2OK, "{:?}", self.entries());
        state
    }

    pub fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api().set_fmu_state)(self.c, state) }
    }

    pub fn free_state(&self, mut state: fmi2FMUstate) {
        let status = unsafe { (self.api().free_fmu_state)(self.c, &mut state) };
        assert_eq!(status, fmi2OK, "{:?}", self.entries());
    }

    pub fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0;
        let status = unsafe { (self.api().serialized_fmu_state_size)(self.c, state, &mut size) };
        assert_eq!(status, fmi2OK, "{:?}", self.entries());
        let mut bytes = vec![0u8; size];
        let status = unsafe {
            (self.api().serialize_fmu_state)(self.c, state, bytes.as_mut_ptr().cast(), size)
        };
        assert_eq!(status, fmi2OK, "{:?}", self.entries());
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut state: fmi2FMUstate = ptr::null_mut();
        let status = unsafe {
            (self.api().de_serialize_fmu_state)(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        };
        if status == fmi2OK {
            Ok(state)
        } else {
            Err(status)
        }
    }
}

/// Every Real, Integer and Boolean value of an instance: bit patterns, so that "equal" means
/// bit-identical.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Snapshot {
    pub real: Vec<u64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<fmi2Boolean>,
}

unsafe extern "C" {
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

unsafe extern "C" fn allocate(count: usize, size: usize) -> *mut c_void {
    unsafe { calloc(count, size) }
}

unsafe extern "C" fn release(pointer: *mut c_void) {
    unsafe { free(pointer) }
}

/// The fmi2 functions that take an instance (all but GetTypesPlatform, GetVersion, Instantiate
/// and FreeInstance), in the standard's order.
pub fn instance_functions() -> Vec<Function> {
    Function::ALL
        .into_iter()
        .filter(|f| {
            !matches!(
                f,
                Function::GetTypesPlatform
                    | Function::GetVersion
                    | Function::Instantiate
                    | Function::FreeInstance
            )
        })
        .collect()
}
