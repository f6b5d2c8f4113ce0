//! A JSON document (a report's `--json`) as Python objects, numeric arrays as numpy arrays built
//! from one Rust vector each (`PyArray1::from_vec`, then a reshape): no Python object per element.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// The shape of a rectangular array of numbers (`[]` for a number) and whether every number is
/// an integer that fits an i64; `None` when `v` is not a rectangular array of numbers.
fn numeric_shape(v: &Value) -> Option<(Vec<usize>, bool)> {
    match v {
        Value::Number(n) => Some((Vec::new(), n.is_i64())),
        Value::Array(items) => {
            let first = items.first()?;
            let (inner, mut ints) = numeric_shape(first)?;
            for x in &items[1..] {
                let (s, i) = numeric_shape(x)?;
                if s != inner {
                    return None;
                }
                ints &= i;
            }
            let mut shape = vec![items.len()];
            shape.extend(inner);
            Some((shape, ints))
        }
        _ => None,
    }
}

/// The numbers of a rectangular array in row-major order.
fn flatten<T>(v: &Value, leaf: &impl Fn(&serde_json::Number) -> T, out: &mut Vec<T>) {
    match v {
        Value::Number(n) => out.push(leaf(n)),
        Value::Array(items) => items.iter().for_each(|x| flatten(x, leaf, out)),
        _ => {}
    }
}

fn as_f64(n: &serde_json::Number) -> f64 {
    n.as_f64().unwrap_or(f64::NAN)
}

fn as_i64(n: &serde_json::Number) -> i64 {
    n.as_i64().unwrap_or_default()
}

/// A rectangular array of numbers as an ndarray of `shape`.
fn ndarray<'py>(
    py: Python<'py>,
    v: &Value,
    shape: &[usize],
    ints: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if ints {
        let mut flat = Vec::new();
        flatten(v, &as_i64, &mut flat);
        Ok(PyArray1::from_vec(py, flat)
            .reshape(shape.to_vec())?
            .into_any())
    } else {
        let mut flat = Vec::new();
        flatten(v, &as_f64, &mut flat);
        Ok(PyArray1::from_vec(py, flat)
            .reshape(shape.to_vec())?
            .into_any())
    }
}

/// `v` as Python objects: null None, numbers int or float, objects dicts, a rectangular array
/// of numbers an ndarray (int64 when all are integers, else float64), an empty array an empty
/// float64 array, any other array a list.
pub fn value<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match n.as_i64() {
            Some(i) => i.into_pyobject(py)?.into_any(),
            None => as_f64(n).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) if items.is_empty() => {
            PyArray1::<f64>::from_vec(py, Vec::new()).into_any()
        }
        Value::Array(items) => match numeric_shape(v) {
            Some((shape, ints)) => ndarray(py, v, &shape, ints)?,
            None => {
                let list = PyList::empty(py);
                for x in items {
                    list.append(value(py, x)?)?;
                }
                list.into_any()
            }
        },
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, value(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// An array of records as columns: field -> an ndarray (n, ...) when every record holds an array
/// and they stack (equal shapes), the columns of the nested records when every record holds an
/// object, an int64 array (every record has an integer), a float64 array (numbers, NaN where a
/// record lacks the field or has null), a bool array, or else a list of the values (None where
/// absent).
pub fn columns<'py>(py: Python<'py>, rows: &[Value]) -> PyResult<Bound<'py, PyAny>> {
    let mut keys: Vec<&str> = Vec::new();
    for r in rows {
        if let Some(o) = r.as_object() {
            for k in o.keys() {
                if !keys.contains(&k.as_str()) {
                    keys.push(k);
                }
            }
        }
    }
    let d = PyDict::new(py);
    for k in keys {
        let cells: Vec<Option<&Value>> = rows
            .iter()
            .map(|r| r.get(k).filter(|x| !x.is_null()))
            .collect();
        let all = |f: fn(&Value) -> bool| cells.iter().all(|c| c.is_some_and(f));
        let numbers = cells.iter().all(|c| c.is_none_or(Value::is_number));
        let present: Vec<Value> = cells.iter().flatten().map(|x| (*x).clone()).collect();
        let full = present.len() == cells.len() && !present.is_empty();
        if full && all(Value::is_array) {
            // Rows of equal-shape numeric arrays stack into one ndarray (n, ...).
            let stacked = Value::Array(present);
            if let Some((shape, ints)) = numeric_shape(&stacked) {
                d.set_item(k, ndarray(py, &stacked, &shape, ints)?)?;
                continue;
            }
        }
        if full && all(Value::is_object) {
            let rows: Vec<Value> = cells.iter().flatten().map(|x| (*x).clone()).collect();
            d.set_item(k, columns(py, &rows)?)?;
            continue;
        }
        if all(Value::is_i64) {
            let col: Vec<i64> = cells
                .iter()
                .map(|c| c.and_then(Value::as_i64).unwrap_or_default())
                .collect();
            d.set_item(k, PyArray1::from_vec(py, col))?;
        } else if numbers && cells.iter().any(Option::is_some) {
            let col: Vec<f64> = cells
                .iter()
                .map(|c| c.and_then(Value::as_f64).unwrap_or(f64::NAN))
                .collect();
            d.set_item(k, PyArray1::from_vec(py, col))?;
        } else if all(Value::is_boolean) {
            let col: Vec<bool> = cells
                .iter()
                .map(|c| c.and_then(Value::as_bool).unwrap_or_default())
                .collect();
            d.set_item(k, PyArray1::from_vec(py, col))?;
        } else {
            let list = PyList::empty(py);
            for c in &cells {
                match c {
                    Some(x) => list.append(value(py, x)?)?,
                    None => list.append(py.None())?,
                }
            }
            d.set_item(k, list)?;
        }
    }
    Ok(d.into_any())
}
