//! The body of every FMI 2.0 co-simulation function, generic over the model. `export_fmu!`
//! exports one `#[no_mangle]` function per entry that only forwards here.
//!
//! Each function: refuses a NULL instance, checks the state table (`state.rs`), turns C
//! pointers into slices (refusing NULL where `n > 0`), calls the instance, logs a problem and
//! escalates the state (`Instance::report`). Everything runs inside `catch_unwind`: a panic in
//! the model is an fmi2Error, a panic in this layer an fmi2Fatal; none crosses into C.
//!
//! The signatures are exactly the standard's (`tests/abi.rs` checks them against the official
//! headers), so these functions can also be called directly, e.g. by tests.

#![allow(clippy::missing_safety_doc)] // The safety contract of every function is the standard's.

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;
use std::sync::{Mutex, PoisonError};

use crate::description;
use crate::instance::{Instance, Problem, Snapshot, panic_message};
use crate::logging::{self, Category, Logger};
use crate::model::Model;
use crate::state::{Function, State};
use crate::sys::*;
use crate::uri;

// --- helpers ---------------------------------------------------------------------------------

/// Runs `body` on the instance `c` after the state check, and reports its outcome. Inlined so
/// that each function's check and body are compiled together (Get/Set/DoStep are hot).
#[inline(always)]
unsafe fn call<M: Model>(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> Result<(), Problem>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Error;
    }
    let instance = c.cast::<Instance<M>>();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-NULL fmi2Component is one fmi2Instantiate returned and not yet freed
        // (the importer's side of the contract); the importer calls one instance from one
        // thread at a time.
        let instance = unsafe { &mut *instance };
        if !function.allowed_in(instance.state) {
            return Err(Problem::error(format!(
                "illegal call sequence in state {:?} (allowed in: {})",
                instance.state,
                function.rule().1
            )));
        }
        body(instance)
    }));
    // SAFETY: as above; the borrow inside the closure has ended.
    let instance = unsafe { &mut *instance };
    match outcome {
        Ok(Ok(())) => fmi2OK,
        Ok(Err(problem)) => instance.report(function.name(), problem),
        Err(payload) => instance.report(
            function.name(),
            Problem::fatal(format!(
                "internal error of the FMI layer (panic: {}); the instance is unusable",
                panic_message(payload.as_ref())
            )),
        ),
    }
}

/// `n` elements at `pointer`; NULL is refused unless `n == 0`.
unsafe fn slice<'a, T>(pointer: *const T, n: usize, name: &str) -> Result<&'a [T], Problem> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(pointer, n, name)?;
    // SAFETY: the importer passes an array of `n` elements (checked non-NULL and aligned).
    Ok(unsafe { std::slice::from_raw_parts(pointer, n) })
}

unsafe fn slice_mut<'a, T>(pointer: *mut T, n: usize, name: &str) -> Result<&'a mut [T], Problem> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(pointer, n, name)?;
    // SAFETY: as `slice`, for an output array.
    Ok(unsafe { std::slice::from_raw_parts_mut(pointer, n) })
}

#[inline(always)]
fn check_array<T>(pointer: *const T, n: usize, name: &str) -> Result<(), Problem> {
    if pointer.is_null() {
        return Err(bad_array(name, n, true));
    }
    if !pointer.is_aligned() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(bad_array(name, n, false));
    }
    Ok(())
}

/// The refusal of an array argument; out of line, so that the checks of every Get/Set cost
/// a few instructions when they pass.
#[cold]
#[inline(never)]
fn bad_array(name: &str, n: usize, null: bool) -> Problem {
    Problem::error(if null {
        format!("`{name}` is NULL but {n} elements were given")
    } else {
        format!("`{name}` is not a valid array of {n} elements")
    })
}

fn non_null<T>(pointer: *const T, name: &str) -> Result<(), Problem> {
    if pointer.is_null() {
        Err(Problem::error(format!("`{name}` is NULL")))
    } else {
        Ok(())
    }
}

fn unsupported(what: &str, declared: &str) -> Result<(), Problem> {
    Err(Problem::error(format!(
        "{what} is not supported (the model description declares {declared})"
    )))
}

// --- functions without an instance -----------------------------------------------------------

pub extern "C" fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

pub extern "C" fn get_version() -> *const c_char {
    fmi2Version.as_ptr()
}

/// Returns NULL, after logging why, when: `functions` or its logger is NULL (nothing can be
/// logged then), the instance name is NULL or empty, `fmuType` is not fmi2CoSimulation, the
/// GUID is not this FMU's, the variable table is invalid, or the model cannot be created. A
/// missing or non-`file:` resource location is a warning: the model gets no resource folder.
/// `allocateMemory`/`freeMemory` may be NULL: this layer allocates with Rust
/// (canNotUseMemoryManagementFunctions="true").
pub unsafe extern "C" fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the arguments are what the standard says (C strings or NULL, a callback
        // struct or NULL).
        unsafe {
            instantiate_checked::<M>(
                instance_name,
                fmu_type,
                fmu_guid,
                fmu_resource_location,
                functions,
                logging_on,
            )
        }
    }))
    .unwrap_or(ptr::null_mut())
}

unsafe fn instantiate_checked<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return ptr::null_mut();
    }
    // SAFETY: non-NULL, points to the importer's callback struct; copied here.
    let functions = unsafe { *functions };
    let Some(callback) = functions.logger else {
        return ptr::null_mut();
    };
    let environment = functions.componentEnvironment;
    // SAFETY: a non-NULL instance name is a C string.
    let name = (!instance_name.is_null()).then(|| unsafe { CStr::from_ptr(instance_name) });
    let fail = |message: String| {
        logging::send(
            callback,
            environment,
            name.unwrap_or(c""),
            fmi2Error,
            Category::StatusError.name(),
            &format!("fmi2Instantiate: {message}"),
        );
        ptr::null_mut()
    };
    let Some(name) = name.filter(|name| !name.is_empty()) else {
        return fail("the instance name is NULL or empty".to_owned());
    };
    match fmu_type {
        fmi2CoSimulation => {}
        fmi2ModelExchange => {
            return fail(
                "fmuType is fmi2ModelExchange; this FMU supports co-simulation only".to_owned(),
            );
        }
        other => return fail(format!("fmuType {other} is not an fmi2Type")),
    }
    let guid = match checked_table::<M>() {
        Ok(guid) => guid,
        Err(problems) => return fail(problems.to_owned()),
    };
    if fmu_guid.is_null() {
        return fail(format!("the GUID is NULL; this FMU's is {guid}"));
    }
    // SAFETY: non-NULL C string.
    let given_guid = unsafe { CStr::from_ptr(fmu_guid) };
    if given_guid.to_bytes() != guid.as_bytes() {
        return fail(format!(
            "GUID {} is not this FMU's {guid}: the modelDescription.xml does not belong to this binary",
            given_guid.to_string_lossy()
        ));
    }
    let logger = Logger::new(callback, environment, name.to_owned(), logging_on != 0);
    let resource_dir = if fmu_resource_location.is_null() {
        logger.log(
            fmi2Warning,
            "fmi2Instantiate: no resource location given; the model runs without its resources",
        );
        None
    } else {
        // SAFETY: non-NULL C string.
        let location = unsafe { CStr::from_ptr(fmu_resource_location) }.to_string_lossy();
        match uri::resource_dir(&location) {
            Ok(dir) => Some(dir),
            Err(reason) => {
                logger.log(
                    fmi2Warning,
                    &format!("fmi2Instantiate: {reason}; the model runs without its resources"),
                );
                None
            }
        }
    };
    match Instance::<M>::new(logger, resource_dir, guid) {
        Ok(instance) => Box::into_raw(Box::new(instance)).cast(),
        Err(problem) => fail(problem.message),
    }
}

/// What fmi2Instantiate checks of the model's own table, [`description::validate`], and the
/// GUID it derives from it: they depend on the table alone, so they are worked out at the
/// first instantiation of each model in the process (rendering and hashing the description
/// costs about a million instructions) and looked up after that. The texts are kept for the
/// life of the process, one pair per model.
fn checked_table<M: Model>() -> Result<&'static str, &'static str> {
    type Checked = (usize, Result<&'static str, &'static str>);
    // A static in a generic function is one for all models: keyed by the table's address.
    static CHECKED: Mutex<Vec<Checked>> = Mutex::new(Vec::new());
    let info = M::info();
    let key = ptr::from_ref(info) as usize;
    let mut checked = CHECKED.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, result)) = checked.iter().find(|(model, _)| *model == key) {
        return *result;
    }
    let leak = |text: String| -> &'static str { Box::leak(text.into_boxed_str()) };
    let result = match description::validate(info) {
        Ok(()) => Ok(leak(description::guid(info))),
        Err(problems) => Err(leak(problems)),
    };
    checked.push((key, result));
    result
}

// --- life cycle ------------------------------------------------------------------------------

/// Accepted in every state of an instance (see the table); NULL is ignored.
pub unsafe extern "C" fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // A panic in the model's Drop must not cross into C; the memory is then leaked.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: an instance from fmi2Instantiate, freed once (the importer's contract).
        drop(unsafe { Box::from_raw(c.cast::<Instance<M>>()) });
    }));
}

pub unsafe extern "C" fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetDebugLogging, |instance| {
            let pointers = slice(categories, n_categories, "categories")?;
            let mut names = Vec::with_capacity(pointers.len());
            for pointer in pointers {
                non_null(*pointer, "categories[i]")?;
                names.push(CStr::from_ptr(*pointer));
            }
            instance.set_debug_logging(logging_on != 0, &names)
        })
    }
}

pub unsafe extern "C" fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let stop_time = (stop_time_defined != 0).then_some(stop_time);
    unsafe {
        call::<M>(c, Function::SetupExperiment, |instance| {
            instance.setup_experiment(start_time, stop_time)
        })
    }
}

pub unsafe extern "C" fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::EnterInitializationMode, |instance| {
            instance.enter_initialization_mode()
        })
    }
}

pub unsafe extern "C" fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::ExitInitializationMode, |instance| {
            instance.exit_initialization_mode()
        })
    }
}

pub unsafe extern "C" fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { call::<M>(c, Function::Terminate, |instance| instance.terminate()) }
}

pub unsafe extern "C" fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { call::<M>(c, Function::Reset, |instance| instance.reset()) }
}

// --- get and set -----------------------------------------------------------------------------

pub unsafe extern "C" fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetReal, |instance| {
            instance.get_real(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

pub unsafe extern "C" fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetInteger, |instance| {
            instance.get_integer(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

pub unsafe extern "C" fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetBoolean, |instance| {
            instance.get_boolean(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
        })
    }
}

/// The returned pointers stay valid until the next fmi2GetString on this instance (or its
/// fmi2Reset/fmi2FreeInstance).
pub unsafe extern "C" fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetString, |instance| {
            let vrs = slice(vr, nvr, "vr")?;
            let values = slice_mut(value, nvr, "value")?;
            let strings = instance.get_string(vrs)?;
            for (value, string) in values.iter_mut().zip(strings) {
                *value = string.as_ptr();
            }
            Ok(())
        })
    }
}

pub unsafe extern "C" fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetReal, |instance| {
            instance.set_real(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
        })
    }
}

pub unsafe extern "C" fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetInteger, |instance| {
            instance.set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
        })
    }
}

pub unsafe extern "C" fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetBoolean, |instance| {
            instance.set_boolean(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
        })
    }
}

/// The strings are copied; NULL or non-UTF-8 elements refuse the whole batch.
pub unsafe extern "C" fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetString, |instance| {
            let vrs = slice(vr, nvr, "vr")?;
            let pointers = slice(value, nvr, "value")?;
            let mut texts = Vec::with_capacity(nvr);
            for (vr, pointer) in vrs.iter().zip(pointers) {
                if pointer.is_null() {
                    return Err(Problem::error(format!(
                        "the value for value reference {vr} is NULL"
                    )));
                }
                let text = CStr::from_ptr(*pointer).to_str().map_err(|_| {
                    Problem::error(format!("the value for value reference {vr} is not UTF-8"))
                })?;
                texts.push(text);
            }
            instance.set_string(vrs, &texts)
        })
    }
}

// --- FMU state -------------------------------------------------------------------------------

/// Stores `snapshot` at `*state`: a new allocation when `*state` is NULL, otherwise it
/// overwrites the earlier state there (which the standard allows the FMU to reuse).
unsafe fn put_snapshot<M: Model>(state: *mut fmi2FMUstate, snapshot: Snapshot<M>) {
    unsafe {
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snapshot)).cast();
        } else {
            *(*state).cast::<Snapshot<M>>() = snapshot;
        }
    }
}

/// SAFETY: `state` is NULL or an FMU state of this model from Get/DeSerializeFMUstate.
unsafe fn snapshot_ref<'a, M: Model>(state: fmi2FMUstate) -> Result<&'a Snapshot<M>, Problem> {
    non_null(state, "FMUstate")?;
    Ok(unsafe { &*state.cast::<Snapshot<M>>() })
}

pub unsafe extern "C" fn get_fmu_state<M: Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetFMUstate, |instance| {
            non_null(state, "FMUstate")?;
            // A snapshot holds every output: the deferred ones written first.
            instance.write_deferred_outputs()?;
            put_snapshot(state, instance.snapshot());
            Ok(())
        })
    }
}

pub unsafe extern "C" fn set_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetFMUstate, |instance| {
            instance.restore(snapshot_ref::<M>(state)?);
            Ok(())
        })
    }
}

pub unsafe extern "C" fn free_fmu_state<M: Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::FreeFMUstate, |_| {
            non_null(state, "FMUstate")?;
            if !(*state).is_null() {
                drop(Box::from_raw((*state).cast::<Snapshot<M>>()));
                *state = ptr::null_mut();
            }
            Ok(())
        })
    }
}

pub unsafe extern "C" fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SerializedFMUstateSize, |instance| {
            non_null(size, "size")?;
            *size = instance.serialize(snapshot_ref::<M>(state)?)?.len();
            Ok(())
        })
    }
}

pub unsafe extern "C" fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SerializeFMUstate, |instance| {
            let bytes = instance.serialize(snapshot_ref::<M>(state)?)?;
            if size < bytes.len() {
                return Err(Problem::error(format!(
                    "the buffer of {size} bytes is too small for the state of {} bytes \
                     (fmi2SerializedFMUstateSize)",
                    bytes.len()
                )));
            }
            let buffer = slice_mut(
                serialized_state.cast::<u8>(),
                bytes.len(),
                "serializedState",
            )?;
            buffer.copy_from_slice(&bytes);
            Ok(())
        })
    }
}

pub unsafe extern "C" fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::DeSerializeFMUstate, |instance| {
            non_null(state, "FMUstate")?;
            let bytes = slice(serialized_state.cast::<u8>(), size, "serializedState")?;
            let snapshot = instance.deserialize(bytes)?;
            put_snapshot(state, snapshot);
            Ok(())
        })
    }
}

// --- unsupported capabilities ----------------------------------------------------------------

pub unsafe extern "C" fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _v_unknown_ref: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetDirectionalDerivative, |_| {
            unsupported(
                "fmi2GetDirectionalDerivative",
                "providesDirectionalDerivative=\"false\"",
            )
        })
    }
}

pub unsafe extern "C" fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::SetRealInputDerivatives, |_| {
            unsupported("interpolating inputs", "canInterpolateInputs=\"false\"")
        })
    }
}

pub unsafe extern "C" fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetRealOutputDerivatives, |_| {
            unsupported("output derivatives", "maxOutputDerivativeOrder=\"0\"")
        })
    }
}

// --- stepping --------------------------------------------------------------------------------

/// `noSetFMUStatePriorToCurrentPoint` is ignored: every state may be restored.
pub unsafe extern "C" fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::DoStep, |instance| {
            instance.do_step(current_communication_point, communication_step_size)
        })
    }
}

/// Always an illegal call: fmi2DoStep is synchronous, there is never a step to cancel.
pub unsafe extern "C" fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::CancelStep, |_| {
            unsupported("asynchronous stepping", "canRunAsynchronuously=\"false\"")
        })
    }
}

pub unsafe extern "C" fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetStatus, |instance| {
            non_null(value, "value")?;
            *value = instance.status(kind)?;
            Ok(())
        })
    }
}

pub unsafe extern "C" fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetRealStatus, |instance| {
            non_null(value, "value")?;
            *value = instance.real_status(kind)?;
            Ok(())
        })
    }
}

/// FMI 2.0 defines no Integer status: always fmi2Discard.
pub unsafe extern "C" fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetIntegerStatus, |_| {
            Err(Problem::discard(format!(
                "status kind {kind}: FMI 2.0 defines no Integer status"
            )))
        })
    }
}

pub unsafe extern "C" fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetBooleanStatus, |instance| {
            non_null(value, "value")?;
            *value = fmi2Boolean::from(instance.boolean_status(kind)?);
            Ok(())
        })
    }
}

/// fmi2PendingStatus only exists after fmi2Pending, which this layer never returns:
/// always fmi2Discard.
pub unsafe extern "C" fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, Function::GetStringStatus, |_| {
            Err(Problem::discard(format!(
                "status kind {kind}: there is no pending asynchronous step"
            )))
        })
    }
}

// --- inspection ------------------------------------------------------------------------------

/// The state-machine state of an instance (for tests and debugging); `None` for NULL.
///
/// # Safety
/// `c` is NULL or a live instance of model `M` returned by [`instantiate`].
pub unsafe fn current_state<M: Model>(c: fmi2Component) -> Option<State> {
    // SAFETY: per the contract above.
    (!c.is_null()).then(|| unsafe { (*c.cast::<Instance<M>>()).state })
}
