//! A C law's parameters (`resonant_eha_param`), read and checked once, when the runner starts:
//! what `hil tune` lists and changes.

use std::ffi::{CStr, c_char};

use bridge::params::{NAME_LEN, ParamSpec, Range, UNIT_LEN};
use bridge::service::PARAM_MAX_REPLIES;

/// `resonant_eha_param`: a parameter of the law that live tuning may change.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ResonantEhaParam {
    /// Its name, 1 to 32 ASCII characters (`hil tune set NAME=VALUE`).
    pub name: *const c_char,
    /// Its unit, at most 16 ASCII characters (NULL: `1`).
    pub unit: *const c_char,
    /// Where its value lives: the law reads it at each step, the runner writes it between two.
    pub value: *mut f64,
    /// Its range's lower end (included).
    pub min: f64,
    /// Its range's upper end (included, unless `below`).
    pub max: f64,
    /// 1: `max` is excluded, [min, max).
    pub below: u32,
    /// 0.
    pub reserved: u32,
}

/// An ASCII string of at most `most` bytes (`what` names it in the refusal).
///
/// # Safety
/// `s` is NULL or NUL-terminated.
unsafe fn ascii(s: *const c_char, most: usize, what: &str) -> Result<Option<String>, String> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller's promise.
    let bytes = unsafe { CStr::from_ptr(s) }.to_bytes();
    match std::str::from_utf8(bytes) {
        Ok(t) if t.is_ascii() && t.len() <= most => Ok(Some(t.to_string())),
        _ => Err(format!("{what} must be at most {most} ASCII characters")),
    }
}

/// The parameters `params` declares, as specs (their strings kept for the process's life: the
/// specs name them, at most 64 of 48 bytes) and the places of their values.
///
/// # Safety
/// `params` is NULL or holds `n` parameters whose strings are NULL or NUL-terminated.
pub(crate) unsafe fn declared(
    params: *const ResonantEhaParam,
    n: usize,
) -> Result<(Vec<ParamSpec>, Vec<*mut f64>), String> {
    if n > PARAM_MAX_REPLIES {
        return Err(format!("at most {PARAM_MAX_REPLIES} parameters, got {n}"));
    }
    if n > 0 && params.is_null() {
        return Err(format!("params is NULL with n_params {n}"));
    }
    let (mut specs, mut values) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        // SAFETY: `params` holds `n` parameters.
        let p = unsafe { *params.add(i) };
        // SAFETY: the caller's promise on the strings.
        let name = unsafe { ascii(p.name, NAME_LEN, &format!("parameter {}'s name", i + 1)) }?;
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return Err(format!("parameter {} has no name", i + 1));
        };
        // SAFETY: as above.
        let unit = unsafe { ascii(p.unit, UNIT_LEN, &format!("{name}'s unit")) }?.unwrap_or_else(|| "1".into());
        if specs.iter().any(|s: &ParamSpec| s.name == name) {
            return Err(format!("parameter {name} is declared twice"));
        }
        if p.value.is_null() {
            return Err(format!("{name}'s value is NULL"));
        }
        if p.min.is_nan() || p.max.is_nan() || p.min > p.max {
            return Err(format!("{name}: min {} must be at most max {}", p.min, p.max));
        }
        let range = if p.below == 0 { Range::Closed(p.min, p.max) } else { Range::Below(p.min, p.max) };
        // SAFETY: the caller's promise on `value`.
        let now = unsafe { *p.value };
        range.check(now).map_err(|rule| format!("{name}: its value {now} {rule}"))?;
        let name: &'static str = Box::leak(name.into_boxed_str());
        let unit: &'static str = Box::leak(unit.into_boxed_str());
        specs.push(ParamSpec { name, unit, range });
        values.push(p.value);
    }
    Ok((specs, values))
}
