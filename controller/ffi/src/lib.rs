//! The controller runner behind a C ABI: `libresonant_eha.so` and `libresonant_eha.a`, declared
//! in `controller/include/resonant_eha.h` (the one header, with the sample layout). A C or C++
//! program supplies a step function (a sample in, a torque demand and flags out, a `void*` of
//! its own state) and calls [`resonant_eha_serve`], which runs the whole protocol as the Rust
//! runner does ([`controller::serve`]): the runner's flags and `HIL_*` environment, handshake,
//! numbering, stamps, input and output checks, end of run, signals, histograms and summary. It
//! returns the exit status; no panic crosses the boundary. [`resonant_eha_serve_tuned`] also
//! takes the law's parameters that live tuning may change (`hil tune`).

use std::ffi::{CStr, OsString, c_char, c_int, c_void};
use std::os::unix::ffi::OsStringExt;
use std::panic::{AssertUnwindSafe, catch_unwind};

use bridge::SensorSample;
use bridge::params::ParamSpec;
use controller::{ControlLaw, Demand, Served};

mod params;
pub use params::ResonantEhaParam;

/// A step function's answer (`resonant_eha_demand`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ResonantEhaDemand {
    /// Torque demand to the drive, N·m. A non-finite one is refused: the last torque is sent
    /// instead, flagged output-limited, and counted (`demands_refused`).
    pub torque_nm: f64,
    /// `RESONANT_EHA_COMMAND_INPUT_REJECTED` and `RESONANT_EHA_COMMAND_OUTPUT_LIMITED` bits;
    /// others are the runner's and are cleared.
    pub flags: u32,
    /// 0.
    pub reserved: u32,
}

/// `resonant_eha_step_fn`: the law's answer to one sample, with its state.
pub type StepFn = unsafe extern "C" fn(state: *mut c_void, sample: *const SensorSample) -> ResonantEhaDemand;

/// `resonant_eha_run_fn`: a plant run's start or end, with the law's state.
pub type RunFn = unsafe extern "C" fn(state: *mut c_void);

/// `resonant_eha_law`: the control law a C program hands the runner.
#[repr(C)]
#[derive(Debug)]
pub struct ResonantEhaLaw {
    /// Its name, as the summary's `mode` gives it (NULL: `custom`).
    pub name: *const c_char,
    /// Its state, handed back to each function.
    pub state: *mut c_void,
    /// Its step (required).
    pub step: Option<StepFn>,
    /// Called when a plant run begins, before its first sample (may be NULL).
    pub on_run_start: Option<RunFn>,
    /// Called when the plant run ends, or the runner stops within one (may be NULL).
    pub on_run_end: Option<RunFn>,
}

/// The C law as a [`ControlLaw`].
struct CLaw {
    name: String,
    state: *mut c_void,
    step: StepFn,
    start: Option<RunFn>,
    end: Option<RunFn>,
    /// Its parameters, and where each value lives (the law's own memory).
    specs: Vec<ParamSpec>,
    values: Vec<*mut f64>,
}

impl ControlLaw for CLaw {
    fn step(&mut self, sample: &SensorSample) -> Demand {
        // SAFETY: resonant_eha_serve's caller promised a step callable with its state and a
        // sample valid for the call, from this thread.
        let d = unsafe { (self.step)(self.state, sample) };
        Demand { torque_nm: d.torque_nm, flags: d.flags }
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn run_started(&mut self) {
        if let Some(f) = self.start {
            // SAFETY: as for `step`.
            unsafe { f(self.state) }
        }
    }

    fn run_ended(&mut self) {
        if let Some(f) = self.end {
            // SAFETY: as for `step`.
            unsafe { f(self.state) }
        }
    }

    fn parameters(&self) -> &[ParamSpec] {
        &self.specs
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        let i = self.specs.iter().position(|s| s.name == name)?;
        // SAFETY: resonant_eha_serve_tuned's caller promised each value valid for reads and
        // writes from this thread until it returns.
        Some(unsafe { *self.values[i] })
    }

    fn set_parameter(&mut self, name: &str, value: f64) {
        if let Some(i) = self.specs.iter().position(|s| s.name == name) {
            // SAFETY: as for `parameter`; the runner calls this between two steps.
            unsafe { *self.values[i] = value }
        }
    }
}

/// Runs the controller program `bin` around `law`: parses `argv` (the runner's flags: `--help`
/// lists them) and the `HIL_*` environment, serves the law until a signal or the plant's end of
/// run, writes the summary. Returns the exit status: 0 clean (or help printed), 1 a failed run,
/// 2 bad flags, files or arguments. An error is printed on stderr as `bin: error: ...` and, when
/// `error` is not NULL, copied into it (at most `error_len` bytes with the NUL, cut short).
///
/// # Safety
/// `bin` is NULL or a NUL-terminated string; `argv` holds `argc` pointers, each NULL or a
/// NUL-terminated string (`main`'s own arguments, `argv[0]` the program); `law` is NULL or a
/// valid law whose functions may be called with its state from the calling thread until this
/// returns; `error` is NULL or points to `error_len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn resonant_eha_serve(
    bin: *const c_char,
    argc: c_int,
    argv: *const *const c_char,
    law: *const ResonantEhaLaw,
    error: *mut c_char,
    error_len: usize,
) -> c_int {
    // SAFETY: the caller's promises, passed on (no parameters).
    unsafe { resonant_eha_serve_tuned(bin, argc, argv, law, std::ptr::null(), 0, error, error_len) }
}

/// [`resonant_eha_serve`], with the law's `n_params` parameters `params` that live tuning may
/// change: each is served on `<ns>/parameters/controller` (`hil tune`), and a change, checked
/// against its range, is written to its `value` between two steps. A bad declaration (a name
/// that is not 1 to 32 ASCII characters or comes twice, a unit over 16, a NULL value, min over
/// max, a value out of its range, more than 64) is status 2.
///
/// # Safety
/// As [`resonant_eha_serve`]; and `params` is NULL (with `n_params` 0) or holds `n_params`
/// parameters whose strings are NUL-terminated and whose `value`s may be read and written
/// from the calling thread until this returns.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // the C signature: resonant_eha_serve's and the parameters
pub unsafe extern "C" fn resonant_eha_serve_tuned(
    bin: *const c_char,
    argc: c_int,
    argv: *const *const c_char,
    law: *const ResonantEhaLaw,
    params: *const ResonantEhaParam,
    n_params: usize,
    error: *mut c_char,
    error_len: usize,
) -> c_int {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's promises on `bin` and `argv`.
        let (bin, args) = unsafe { command_line(bin, argc, argv) };
        // SAFETY: the caller's promises on `law` and `params`, passed on.
        unsafe { serve(&bin, args, law, params, n_params) }
    }));
    let served = outcome.unwrap_or_else(|_| {
        let message = "the runner panicked (a bug of the runner: please report it)".to_string();
        eprintln!("controller: error: {message}");
        Served { status: 1, error: Some(message) }
    });
    if let Some(message) = &served.error {
        // SAFETY: the caller's promise on `error`.
        unsafe { copy_message(message, error, error_len) };
    }
    c_int::from(served.status)
}

/// A C string, lossily: NULL gives `None`.
///
/// # Safety
/// `s` is NULL or NUL-terminated.
unsafe fn text(s: *const c_char) -> Option<String> {
    // SAFETY: the caller's promise.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

/// The program's name (NULL: `controller`) and its command line (empty: the name alone).
///
/// # Safety
/// As [`resonant_eha_serve`] on `bin`, `argc` and `argv`.
unsafe fn command_line(bin: *const c_char, argc: c_int, argv: *const *const c_char) -> (String, Vec<OsString>) {
    // SAFETY: the caller's promise on `bin`.
    let bin = unsafe { text(bin) }.unwrap_or_else(|| "controller".into());
    let count = usize::try_from(argc).unwrap_or(0);
    let mut args: Vec<OsString> = Vec::with_capacity(count.max(1));
    for i in 0..count {
        // SAFETY: `argv` holds `argc` pointers, each NULL or NUL-terminated.
        let arg = unsafe { *argv.add(i) };
        if !arg.is_null() {
            // SAFETY: as above.
            args.push(OsString::from_vec(unsafe { CStr::from_ptr(arg) }.to_bytes().to_vec()));
        }
    }
    if args.is_empty() {
        args.push(OsString::from(&bin));
    }
    (bin, args)
}

/// # Safety
/// As [`resonant_eha_serve_tuned`] on `law`, `params` and `n_params`.
unsafe fn serve(
    bin: &str,
    args: Vec<OsString>,
    law: *const ResonantEhaLaw,
    params: *const ResonantEhaParam,
    n_params: usize,
) -> Served {
    let refuse = |message: &str| {
        eprintln!("{bin}: error: {message}");
        Served { status: 2, error: Some(message.to_string()) }
    };
    // SAFETY: the caller's promise on `law`.
    let Some(law) = (unsafe { law.as_ref() }) else { return refuse("no law given (law is NULL)") };
    let Some(step) = law.step else { return refuse("the law has no step function (step is NULL)") };
    // SAFETY: the caller's promise on `params`.
    let (specs, values) = match unsafe { params::declared(params, n_params) } {
        Ok(declared) => declared,
        Err(message) => return refuse(&message),
    };
    // SAFETY: the caller's promise on `law`'s name.
    let name = unsafe { text(law.name) }.unwrap_or_else(|| "custom".into());
    let law = CLaw { name, state: law.state, step, start: law.on_run_start, end: law.on_run_end, specs, values };
    controller::serve_args(bin, args, law)
}

/// Copies `message` into `error`, cut short to `len - 1` bytes (at a character boundary) and
/// NUL-terminated.
///
/// # Safety
/// `error` is NULL or points to `len` writable bytes.
unsafe fn copy_message(message: &str, error: *mut c_char, len: usize) {
    if error.is_null() || len == 0 {
        return;
    }
    let mut n = message.len().min(len - 1);
    while !message.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: `error` has `len` > n bytes; the source is `n` bytes of `message`.
    unsafe {
        std::ptr::copy_nonoverlapping(message.as_ptr().cast::<c_char>(), error, n);
        *error.add(n) = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    unsafe extern "C" fn zero(_: *mut c_void, _: *const SensorSample) -> ResonantEhaDemand {
        ResonantEhaDemand::default()
    }

    /// A law that answers zero, nameless and without hooks.
    fn zero_law() -> ResonantEhaLaw {
        ResonantEhaLaw {
            name: std::ptr::null(),
            state: std::ptr::null_mut(),
            step: Some(zero),
            on_run_start: None,
            on_run_end: None,
        }
    }

    /// Calls the ABI as a C program would, with `args` after the program's name.
    fn call(args: &[&CStr], law: Option<&ResonantEhaLaw>, buffer: &mut [c_char]) -> c_int {
        let mut argv: Vec<*const c_char> = vec![c"test".as_ptr()];
        argv.extend(args.iter().map(|a| a.as_ptr()));
        let law = law.map_or(std::ptr::null(), |l| l as *const ResonantEhaLaw);
        // SAFETY: every pointer is valid for the call, the buffer's length is its own.
        unsafe {
            resonant_eha_serve(
                c"test".as_ptr(),
                argv.len() as c_int,
                argv.as_ptr(),
                law,
                buffer.as_mut_ptr(),
                buffer.len(),
            )
        }
    }

    fn message(buffer: &[c_char]) -> String {
        let bytes: Vec<u8> = buffer.iter().take_while(|&&c| c != 0).map(|&c| c as u8).collect();
        String::from_utf8_lossy(&bytes).into_owned()
    }

    #[test]
    fn bad_calls_come_back_as_status_2_with_their_message() {
        let law = zero_law();
        let mut buffer = [0 as c_char; 256];
        assert_eq!(call(&[c"--bogus"], Some(&law), &mut buffer), 2);
        assert!(message(&buffer).contains("--bogus"), "{}", message(&buffer));
        assert_eq!(call(&[c"--wait", c"nap"], Some(&law), &mut buffer), 2);
        assert_eq!(call(&[], None, &mut buffer), 2);
        assert_eq!(message(&buffer), "no law given (law is NULL)");
        let stepless = ResonantEhaLaw { step: None, ..law };
        assert_eq!(call(&[], Some(&stepless), &mut buffer), 2);
        assert!(message(&buffer).contains("step is NULL"));
        // A short buffer holds the start of the message, NUL-terminated.
        let mut short = [1 as c_char; 8];
        assert_eq!(call(&[], None, &mut short), 2);
        assert_eq!(message(&short), "no law ");
        assert_eq!(call(&[c"--help"], Some(&stepless), &mut buffer), 2, "a law without a step is refused first");
    }

    #[test]
    fn a_bad_parameter_declaration_is_status_2_naming_it() {
        let law = zero_law();
        let mut value = 0.5;
        let good = ResonantEhaParam {
            name: c"gain".as_ptr(),
            unit: std::ptr::null(),
            value: &raw mut value,
            min: 0.0,
            max: 1.0,
            below: 0,
            reserved: 0,
        };
        let mut big = 2.0;
        let cases = [
            (vec![ResonantEhaParam { name: c"".as_ptr(), ..good }], "parameter 1 has no name"),
            (vec![good, good], "parameter gain is declared twice"),
            (vec![ResonantEhaParam { value: std::ptr::null_mut(), ..good }], "gain's value is NULL"),
            (vec![ResonantEhaParam { min: 2.0, ..good }], "gain: min 2 must be at most max 1"),
            (vec![ResonantEhaParam { value: &raw mut big, ..good }], "gain: its value 2 must be within [0, 1]"),
            (vec![ResonantEhaParam { unit: c"newton-metres-per-radian".as_ptr(), ..good }], "gain's unit must be"),
        ];
        let argv = [c"test".as_ptr(), c"--help".as_ptr()];
        for (params, said) in cases {
            let mut buffer = [0 as c_char; 256];
            // SAFETY: every pointer is valid for the call.
            let status = unsafe {
                resonant_eha_serve_tuned(
                    c"test".as_ptr(),
                    2,
                    argv.as_ptr(),
                    &law,
                    params.as_ptr(),
                    params.len(),
                    buffer.as_mut_ptr(),
                    buffer.len(),
                )
            };
            assert_eq!((status, message(&buffer).starts_with(said)), (2, true), "{}", message(&buffer));
        }
    }

    #[test]
    fn help_is_status_0() {
        let law = ResonantEhaLaw {
            name: c"zero".as_ptr(),
            state: std::ptr::null_mut(),
            step: Some(zero),
            on_run_start: None,
            on_run_end: None,
        };
        assert_eq!(call(&[c"--help"], Some(&law), &mut [0; 4]), 0);
    }
}
