//! Python arguments read with their names (feature `python`): a wrong type is a
//! [`BindError::Type`] (`TypeError`), a value out of range a [`BindError::Input`]
//! (`ValueError`), never an `OverflowError` or a silent conversion (a complex number
//! losing its imaginary part, `True` read as 1).
//!
//! The ranges themselves are those of `qpdw_experiments::limits`, the command line's, and
//! the binding's own `bounds`.

use numpy::{PyArrayDescrMethods, PyReadonlyArray1, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
use qpdw_experiments::limits;

use crate::core::BindError;

thread_local! {
    /// A `KeyboardInterrupt` or `SystemExit` raised while an argument was read, kept
    /// until the error reaches Python ([`BindError::Raised`]).
    static RAISED: std::cell::RefCell<Option<PyErr>> = const { std::cell::RefCell::new(None) };
}

/// `Ok(e)` for an `Exception`; anything else (`KeyboardInterrupt`, `SystemExit`:
/// Ctrl-C in a seeds generator or an action's `__float__`) is kept to be raised as it
/// is, and `Err(BindError::Raised)` returned.
fn interrupt(e: PyErr) -> Result<PyErr, BindError> {
    if Python::attach(|py| e.is_instance_of::<pyo3::exceptions::PyException>(py)) {
        Ok(e)
    } else {
        RAISED.with(|r| *r.borrow_mut() = Some(e));
        Err(BindError::Raised)
    }
}

/// `e` as the binding's error: an `Exception` becomes `otherwise(e)` (a `ValueError`
/// or `TypeError` naming the argument), a `KeyboardInterrupt` or `SystemExit` stays
/// itself ([`BindError::Raised`]).
pub fn passthrough(e: PyErr, otherwise: impl FnOnce(PyErr) -> BindError) -> BindError {
    interrupt(e).map_or_else(|raised| raised, otherwise)
}

/// The exception [`interrupt`] kept (a `RuntimeError` if there is none, which does not
/// happen: `BindError::Raised` is made only with one).
pub fn take_raised() -> PyErr {
    RAISED.with(|r| r.borrow_mut().take()).unwrap_or_else(|| {
        pyo3::exceptions::PyRuntimeError::new_err("a pending exception was lost")
    })
}

/// `hasattr`'s answer: an `Exception` counts as false, as `hasattr` has it, a
/// `KeyboardInterrupt` is raised ([`interrupt`]).
fn flag(r: PyResult<bool>) -> Result<bool, BindError> {
    match r {
        Ok(b) => Ok(b),
        Err(e) => interrupt(e).map(|_| false),
    }
}

/// The `repr` of `obj` (bounded and escaped by [`BindError`]'s constructors).
pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    obj.repr()
        .map_or_else(|_| "<unprintable>".to_string(), |r| r.to_string())
}

/// Whether `obj` is a Python or NumPy bool (NumPy's is not a Python `bool`; its type is
/// named `bool`, `bool_` before NumPy 2).
fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyBool>()
        || obj
            .get_type()
            .name()
            .is_ok_and(|n| n == "bool" || n == "bool_")
}

/// Whether `obj` is a real number in Python's sense (`numbers.Real`: int, float, the
/// NumPy integer and floating scalars, fractions), but not a bool.
fn is_real(obj: &Bound<'_, PyAny>) -> bool {
    if is_bool(obj) {
        return false;
    }
    if obj.is_exact_instance_of::<PyFloat>() || obj.is_exact_instance_of::<PyInt>() {
        return true;
    }
    static REAL: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let py = obj.py();
    let Ok(real) = REAL.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
        Ok(py.import("numbers")?.getattr("Real")?.unbind())
    }) else {
        return false;
    };
    !is_bool(obj) && obj.is_instance(real.bind(py)).unwrap_or(false)
}

/// A real number; a huge int is reported as out of range.
pub fn real(obj: &Bound<'_, PyAny>, field: &str) -> Result<f64, BindError> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    if !is_real(obj) {
        return Err(BindError::wrong_type(field, repr(obj), "a real number"));
    }
    obj.extract::<f64>().map_err(|e| {
        passthrough(e, |_| {
            BindError::input(field, repr(obj), "out of range: not a finite float")
        })
    })
}

/// An optional real number (`None` → `None`).
pub fn opt_real(obj: Option<&Bound<'_, PyAny>>, field: &str) -> Result<Option<f64>, BindError> {
    match obj {
        Some(o) if !o.is_none() => real(o, field).map(Some),
        _ => Ok(None),
    }
}

/// An int (`int`, NumPy integers, anything with `__index__`; not bool, not float) as
/// an `i128`, or `None` when it does not fit one.
fn integer(obj: &Bound<'_, PyAny>, field: &str) -> Result<Option<i128>, BindError> {
    let is_int = !is_bool(obj)
        && !obj.is_instance_of::<PyFloat>()
        && (obj.is_instance_of::<PyInt>() || flag(obj.hasattr("__index__"))?);
    if !is_int {
        return Err(BindError::wrong_type(field, repr(obj), "an int"));
    }
    let index = obj
        .call_method0("__index__")
        .map_err(|e| passthrough(e, |_| BindError::wrong_type(field, repr(obj), "an int")))?;
    Ok(index.extract::<i128>().ok())
}

/// A count `lo ≤ n ≤ hi` (the range of `limits::count`, named `field`).
pub fn count(
    obj: &Bound<'_, PyAny>,
    field: &'static str,
    lo: usize,
    hi: usize,
) -> Result<usize, BindError> {
    let allowed = || format!("out of range: allowed {lo} ≤ {field} ≤ {hi}");
    let n = integer(obj, field)?
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| BindError::input(field, repr(obj), allowed()))?;
    limits::count(field, n, lo, hi)?;
    Ok(n)
}

/// An optional count (`None` → `None`).
pub fn opt_count(
    obj: Option<&Bound<'_, PyAny>>,
    field: &'static str,
    lo: usize,
    hi: usize,
) -> Result<Option<usize>, BindError> {
    match obj {
        Some(o) if !o.is_none() => count(o, field, lo, hi).map(Some),
        _ => Ok(None),
    }
}

/// A seed: an int 0 ≤ seed < 2⁶⁴.
pub fn seed(obj: &Bound<'_, PyAny>, field: &str) -> Result<u64, BindError> {
    integer(obj, field)?
        .and_then(|n| u64::try_from(n).ok())
        .ok_or_else(|| {
            BindError::input(
                field,
                repr(obj),
                "out of range: allowed 0 ≤ seed ≤ 18446744073709551615",
            )
        })
}

/// The items of a sequence or iterable `obj` (not a str or bytes), refusing more than
/// `max` of them before reading them all (a `range(10**12)` is not expanded).
pub fn items<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
    what: &str,
    max: usize,
) -> Result<Vec<Bound<'py, PyAny>>, BindError> {
    let not_a_list = || BindError::wrong_type(field, repr(obj), format!("a list of {what}"));
    if obj.is_instance_of::<PyString>() || flag(obj.hasattr("decode"))? {
        return Err(not_a_list());
    }
    let too_many = |n: String| {
        BindError::input(
            field,
            n,
            format!("out of range: allowed at most {max} {what}"),
        )
    };
    match obj.len() {
        Ok(n) if n > max => return Err(too_many(format!("{n} {what}"))),
        Ok(_) => {}
        // No length (a generator) is fine; a KeyboardInterrupt in `__len__` is not.
        Err(e) => {
            interrupt(e)?;
        }
    }
    let mut out = Vec::new();
    for item in obj
        .try_iter()
        .map_err(|e| passthrough(e, |_| not_a_list()))?
    {
        let item = item
            .map_err(|e| passthrough(e, |e| BindError::input(field, repr(obj), e.to_string())))?;
        if out.len() == max {
            return Err(too_many(format!("more than {max} {what}")));
        }
        out.push(item);
    }
    Ok(out)
}

/// Step indices: at most `max_count` ints, each 0 ≤ n ≤ `max_steps`.
pub fn steps(
    obj: Option<&Bound<'_, PyAny>>,
    field: &str,
    max_steps: usize,
    max_count: usize,
) -> Result<Vec<usize>, BindError> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for item in items(obj, field, "step indices", max_count)? {
        let n = integer(&item, field)?
            .and_then(|n| usize::try_from(n).ok())
            .filter(|&n| n <= max_steps)
            .ok_or_else(|| {
                BindError::input(
                    field,
                    repr(&item),
                    format!(
                        "out of range: allowed a step 0 ≤ n ≤ max_steps = {max_steps} (step n starts at heel strike n)"
                    ),
                )
            })?;
        out.push(n);
    }
    Ok(out)
}

/// Pushed steps given by the caller (`disturb_steps`): at most `limits::MAX_PUSHES`
/// ints, each 0 ≤ n ≤ `max_steps` (`limits::pushes_within`, as `--disturb-steps`).
pub fn pushes(obj: Option<&Bound<'_, PyAny>>, max_steps: usize) -> Result<Vec<usize>, BindError> {
    let out = steps(obj, "disturb_steps", max_steps, limits::MAX_PUSHES)?;
    limits::pushes_within(&out, max_steps)?;
    Ok(out)
}

/// Four real numbers (a sequence, or a 1-D array of a real dtype: float, int), named
/// `field` (`action`, `tau`, `tau_high`).
pub fn four(obj: &Bound<'_, PyAny>, field: &str) -> Result<[f64; 4], BindError> {
    let v: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_array().to_vec()
    } else if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let kind = a.dtype().kind();
        if !matches!(kind, b'f' | b'i' | b'u') {
            return Err(BindError::wrong_type(
                field,
                format!("an array of dtype {}", a.dtype()),
                "real numbers (a float or int dtype)",
            ));
        }
        if a.ndim() != 1 {
            return Err(BindError::input(
                field,
                format!("an array of shape {:?}", a.shape()),
                "expected shape (4,)",
            ));
        }
        let list = a
            .call_method1("astype", ("float64",))
            .and_then(|f| f.call_method0("tolist"))
            .map_err(|e| passthrough(e, |e| BindError::input(field, "array", e.to_string())))?;
        list.extract().map_err(|e: PyErr| {
            passthrough(e, |e| BindError::input(field, "array", e.to_string()))
        })?
    } else {
        items(obj, field, "numbers", 4)?
            .iter()
            .map(|x| real(x, field))
            .collect::<Result<_, _>>()?
    };
    let n = v.len();
    v.try_into().map_err(|_| {
        BindError::input(
            field,
            format!("{n} numbers"),
            "expected 4 numbers, shape (4,)",
        )
    })
}
