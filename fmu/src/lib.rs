//! The FMU's library: the 34 functions of FMI 2.0 for co-simulation over boomlab's
//! [`Instance`]. Every entry point checks its arguments (null pointers where the standard
//! allows them, counts of zero), catches panics and turns them into `fmi2Error` (a panic never
//! unwinds into the importer), and sends every message through the importer's logger as a
//! format without conversions (every `%` doubled). Each instance is its own heap object;
//! the library holds no global state, starts no threads and has no thread-local destructors,
//! so it can be loaded, freed and loaded again in one process.
//!
//! A test-only switch: `BOOMLAB_FMU_TEST_PANIC=<fmi2 function name>`, read at
//! `fmi2Instantiate`, makes that function of the instance panic (the test that a panic comes
//! back as `fmi2Error`).

#![allow(non_snake_case, non_camel_case_types)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use boomlab::experiments::fmu::instance::StepEnd;
use boomlab::experiments::fmu::Instance;

type fmi2Component = *mut c_void;
type fmi2ComponentEnvironment = *mut c_void;
type fmi2FMUstate = *mut c_void;
type fmi2ValueReference = c_uint;
type fmi2Real = f64;
type fmi2Integer = c_int;
type fmi2Boolean = c_int;
type fmi2String = *const c_char;
type fmi2Byte = c_char;
type fmi2Status = c_int;

const OK: fmi2Status = 0;
const WARNING: fmi2Status = 1;
const DISCARD: fmi2Status = 2;
const ERROR: fmi2Status = 3;
const CO_SIMULATION: c_int = 1;
const LAST_SUCCESSFUL_TIME: c_int = 2;
const TERMINATED: c_int = 3;

type Logger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

/// FMI 2.0's `fmi2CallbackFunctions`.
#[repr(C)]
pub struct fmi2CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    component_environment: fmi2ComponentEnvironment,
}

/// One instance, as the importer holds it.
struct Component {
    name: CString,
    logger: Option<Logger>,
    env: fmi2ComponentEnvironment,
    log_all: bool,
    inner: Instance,
    panic_in: Option<String>,
    /// The strings of the last fmi2GetString, alive until the next one.
    strings: Vec<CString>,
}

/// Text as a C string for the logger (interior NULs dropped).
fn c_text(s: &str) -> CString {
    CString::new(s.replace('\0', "")).unwrap_or_default()
}

fn log_to(
    logger: Option<Logger>,
    env: fmi2ComponentEnvironment,
    name: &CStr,
    status: fmi2Status,
    category: &str,
    msg: &str,
) {
    if let Some(l) = logger {
        // The message is FMI's printf-style format: every `%` doubled, so that it has no
        // conversion and an importer that formats it (as FMI asks) and one that prints it as
        // it is both show the text.
        let (cat, m) = (c_text(category), c_text(&msg.replace('%', "%%")));
        // SAFETY: the importer's logger, called as FMI 2.0 defines it, with a format that
        // consumes no arguments.
        unsafe { l(env, name.as_ptr(), status, cat.as_ptr(), m.as_ptr()) };
    }
}

impl Component {
    fn log(&self, status: fmi2Status, msg: &str) {
        let category = match status {
            OK => "logAll",
            WARNING | DISCARD => "logStatusWarning",
            _ => "logStatusError",
        };
        if status != OK || self.log_all {
            log_to(self.logger, self.env, &self.name, status, category, msg);
        }
    }
}

/// The message a panic carried.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// Runs `f` on the instance `c`: an error is logged and returns `fmi2Error`; a panic the same
/// with its message, and the instance is failed (only reset, terminate and free are accepted).
fn call(
    c: fmi2Component,
    what: &str,
    f: impl FnOnce(&mut Component) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null component is one fmi2Instantiate returned and fmi2FreeInstance has
    // not freed (the importer's part of the contract).
    let comp = unsafe { &mut *(c as *mut Component) };
    let r = catch_unwind(AssertUnwindSafe(|| {
        if comp.panic_in.as_deref() == Some(what) {
            panic!("the planted panic in {what} (BOOMLAB_FMU_TEST_PANIC)");
        }
        f(comp)
    }));
    match r {
        Ok(Ok(status)) => {
            if comp.log_all && status == OK {
                comp.log(OK, &format!("{what}: ok"));
            }
            status
        }
        Ok(Err(m)) => {
            // The instance's own state machine refuses what may not follow; an error here
            // (a bad argument, an unsupported function, a failed tick) leaves it as it was.
            comp.log(ERROR, &format!("{what}: {m}"));
            ERROR
        }
        Err(p) => {
            let m = panic_text(&*p);
            // The instance may be inconsistent after a panic: it is failed until reset.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                comp.log(ERROR, &format!("{what}: boomlab panicked (a bug): {m}"));
                comp.inner.fail();
            }));
            ERROR
        }
    }
}

/// A C string argument, or an error naming it.
fn string_arg<'a>(p: fmi2String, what: &str) -> Result<&'a str, String> {
    if p.is_null() {
        return Err(format!("{what} is null"));
    }
    // SAFETY: a non-null fmi2String is a NUL-terminated string (FMI 2.0).
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| format!("{what} is not UTF-8"))
}

/// The value references and values of a Get/Set call as slices (empty when `n` is 0, where
/// the pointers may be null).
fn slices<'a, T>(
    vr: *const fmi2ValueReference,
    n: usize,
    v: *const T,
) -> Result<(&'a [fmi2ValueReference], *const T), String> {
    if n == 0 {
        return Ok((&[], v));
    }
    if vr.is_null() || v.is_null() {
        return Err("a null value reference or value array with a count above 0".into());
    }
    // SAFETY: non-null arrays of n elements (FMI 2.0).
    Ok((unsafe { std::slice::from_raw_parts(vr, n) }, v))
}

/// A file URI's path (`file:///a/b`, `file:/a/b`, percent-escapes decoded), or a plain path.
fn uri_path(uri: &str) -> PathBuf {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && bytes[i + 1].is_ascii_hexdigit()
            && bytes[i + 2].is_ascii_hexdigit()
        {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("00");
            out.push(u8::from_str_radix(hex, 16).unwrap_or(0));
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    use std::os::unix::ffi::OsStrExt;
    PathBuf::from(std::ffi::OsStr::from_bytes(&out))
}

// ---- Inquiry, logging, instance life ----

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetDebugLogging", |comp| {
        if n > 0 && categories.is_null() {
            return Err("a null category array with a count above 0".into());
        }
        // No categories: every category on or off; else only those named change (errors and
        // warnings are always logged).
        let mut all = if n == 0 {
            logging_on != 0
        } else {
            comp.log_all
        };
        if n > 0 {
            // SAFETY: n category strings (FMI 2.0).
            let cats = unsafe { std::slice::from_raw_parts(categories, n) };
            for &p in cats {
                match string_arg(p, "a category")? {
                    "logAll" => all = logging_on != 0,
                    "logStatusError" | "logStatusWarning" => {}
                    other => {
                        return Err(format!(
                            "no log category {other:?} (logAll, logStatusError, logStatusWarning)"
                        ))
                    }
                }
            }
        }
        comp.log_all = all;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let made = catch_unwind(|| {
        // SAFETY: a non-null callback struct is the importer's (FMI 2.0).
        let (logger, env) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let name = string_arg(instance_name, "instanceName")
            .unwrap_or("boomlab")
            .to_string();
        let cname = c_text(&name);
        let fail = |m: String| {
            log_to(
                logger,
                env,
                &cname,
                ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: {m}"),
            );
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail("this FMU is for co-simulation only (fmi2CoSimulation)".into());
        }
        let guid = match string_arg(guid, "fmuGUID") {
            Ok(g) => g,
            Err(m) => return fail(m),
        };
        let resources = match string_arg(resource_location, "fmuResourceLocation") {
            Ok(r) => uri_path(r),
            Err(m) => return fail(m),
        };
        match Instance::new(&resources, guid) {
            Ok(inner) => Box::into_raw(Box::new(Component {
                name: cname,
                logger,
                env,
                log_all: logging_on != 0,
                inner,
                panic_in: std::env::var("BOOMLAB_FMU_TEST_PANIC").ok(),
                strings: Vec::new(),
            })) as fmi2Component,
            Err(m) => fail(m),
        }
    });
    made.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: a component fmi2Instantiate made, freed once (the importer's contract).
        drop(unsafe { Box::from_raw(c as *mut Component) });
    });
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetupExperiment", |comp| {
        comp.inner
            .setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
            .map(|_| OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2EnterInitializationMode", |comp| {
        comp.inner.enter_initialization().map(|_| OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2ExitInitializationMode", |comp| {
        comp.inner.exit_initialization().map(|_| OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Terminate", |comp| {
        comp.inner.terminate().map(|_| OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Reset", |comp| {
        comp.inner.reset();
        Ok(OK)
    })
}

// ---- Get and set ----

macro_rules! get_fn {
    ($name:ident, $t:ty, $get:expr) => {
        #[no_mangle]
        pub extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $t,
        ) -> fmi2Status {
            call(c, stringify!($name), |comp| {
                let (vrs, out) = slices(vr, n, value as *const $t)?;
                for (i, &r) in vrs.iter().enumerate() {
                    let v = ($get)(&mut comp.inner, r)?;
                    // SAFETY: `value` holds n elements (FMI 2.0).
                    unsafe { *(out as *mut $t).add(i) = v };
                }
                Ok(OK)
            })
        }
    };
}

macro_rules! set_fn {
    ($name:ident, $t:ty, $set:expr) => {
        #[no_mangle]
        pub extern "C" fn $name(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $t,
        ) -> fmi2Status {
            call(c, stringify!($name), |comp| {
                let (vrs, vals) = slices(vr, n, value)?;
                for (i, &r) in vrs.iter().enumerate() {
                    // SAFETY: `value` holds n elements (FMI 2.0).
                    let v = unsafe { *vals.add(i) };
                    ($set)(&mut comp.inner, r, v)?;
                }
                Ok(OK)
            })
        }
    };
}

get_fn!(fmi2GetReal, fmi2Real, |i: &mut Instance, r| i.get_real(r));
get_fn!(fmi2GetInteger, fmi2Integer, |i: &mut Instance, r| i
    .get_integer(r)
    .and_then(|n| fmi2Integer::try_from(n).map_err(|_| format!(
        "value reference {r}: {n} does not fit an fmi2Integer"
    ))));
get_fn!(fmi2GetBoolean, fmi2Boolean, |_: &mut Instance, r| Err::<
    fmi2Boolean,
    String,
>(
    format!("no Boolean variable has value reference {r} (the FMU has none)")
));
set_fn!(fmi2SetReal, fmi2Real, |i: &mut Instance, r, v| i
    .set_real(r, v));
set_fn!(
    fmi2SetInteger,
    fmi2Integer,
    |i: &mut Instance, r, v: fmi2Integer| i.set_integer(r, v as i64)
);
set_fn!(
    fmi2SetBoolean,
    fmi2Boolean,
    |_: &mut Instance, r, _v| Err::<(), String>(format!(
        "no Boolean variable has value reference {r} (the FMU has none)"
    ))
);

#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetString", |comp| {
        let (vrs, out) = slices(vr, n, value as *const fmi2String)?;
        let mut strings = Vec::with_capacity(vrs.len());
        for &r in vrs {
            strings.push(c_text(comp.inner.get_string(r)?));
        }
        // The strings live until the next fmi2GetString on this instance (FMI 2.0: the
        // importer copies them before then).
        comp.strings = strings;
        for (i, s) in comp.strings.iter().enumerate() {
            // SAFETY: `value` holds n elements (FMI 2.0).
            unsafe { *(out as *mut fmi2String).add(i) = s.as_ptr() };
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetString", |comp| {
        let (vrs, vals) = slices(vr, n, value)?;
        for (i, &r) in vrs.iter().enumerate() {
            // SAFETY: `value` holds n elements (FMI 2.0).
            let s = string_arg(unsafe { *vals.add(i) }, "a String value")?;
            comp.inner.set_string(r, s)?;
        }
        Ok(OK)
    })
}

// ---- FMU state: not supported (canGetAndSetFMUstate="false") ----

fn unsupported(c: fmi2Component, what: &str, why: &str) -> fmi2Status {
    call(c, what, |_| Err(why.to_string()))
}

const NO_STATE: &str =
    "this FMU cannot save and restore its state (canGetAndSetFMUstate=\"false\"): the simulation is not cheaply copied";

#[no_mangle]
pub extern "C" fn fmi2GetFMUstate(c: fmi2Component, _state: *mut fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2GetFMUstate", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: fmi2Component, _state: fmi2FMUstate) -> fmi2Status {
    unsupported(c, "fmi2SetFMUstate", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // FMI 2.0: freeing a null state (or a pointer to one) is a no-op.
    // SAFETY: a non-null pointer to an fmi2FMUstate (FMI 2.0).
    if state.is_null() || unsafe { (*state).is_null() } {
        return call(c, "fmi2FreeFMUstate", |_| Ok(OK));
    }
    unsupported(c, "fmi2FreeFMUstate", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    _state: fmi2FMUstate,
    _size: *mut usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializedFMUstateSize", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    _state: fmi2FMUstate,
    _bytes: *mut fmi2Byte,
    _size: usize,
) -> fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    _bytes: *const fmi2Byte,
    _size: usize,
    _state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate", NO_STATE)
}

#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "this FMU provides no directional derivatives (providesDirectionalDerivative=\"false\")",
    )
}

// ---- Co-simulation ----

#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2SetRealInputDerivatives",
        "this FMU holds its inputs over a step (canInterpolateInputs=\"false\")",
    )
}

#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsupported(
        c,
        "fmi2GetRealOutputDerivatives",
        "this FMU gives no output derivatives (maxOutputDerivativeOrder=\"0\")",
    )
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current: fmi2Real,
    step: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2DoStep", |comp| {
        match comp.inner.do_step(current, step)? {
            StepEnd::Complete => Ok(OK),
            StepEnd::Ended => {
                comp.log(
                DISCARD,
                &format!(
                    "fmi2DoStep: the episode ended at t = {} s (the scene's duration, or the stop time): fmi2Terminated is true",
                    comp.inner.time()
                ),
            );
                Ok(DISCARD)
            }
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsupported(c, "fmi2CancelStep", "this FMU steps synchronously (canRunAsynchronuously=\"false\"): there is no step to cancel")
}

/// The status functions: only `fmi2LastSuccessfulTime` (Real) and `fmi2Terminated`
/// (Boolean) are defined; the others are `fmi2Discard`, as FMI 2.0 says for a status the FMU
/// does not provide.
#[no_mangle]
pub extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _kind: c_int,
    _value: *mut fmi2Status,
) -> fmi2Status {
    // No asynchronous step (fmi2DoStepStatus, fmi2PendingStatus) to report.
    call(c, "fmi2GetStatus", |_| Ok(DISCARD))
}

#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetRealStatus", |comp| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: a non-null pointer to one fmi2Real.
        unsafe { *value = comp.inner.time() };
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _kind: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2GetIntegerStatus", |_| Ok(DISCARD))
}

#[no_mangle]
pub extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2GetBooleanStatus", |comp| {
        if kind != TERMINATED || value.is_null() {
            return Ok(DISCARD);
        }
        // SAFETY: a non-null pointer to one fmi2Boolean.
        unsafe { *value = comp.inner.terminated() as fmi2Boolean };
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _kind: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetStringStatus", |_| Ok(DISCARD))
}
