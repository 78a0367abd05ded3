//! Reading and setting an instance's variables: typed by value reference for every C
//! type, and by variable as [`Value`] or as an exact `f64`.
//!
//! Each access is checked before it reaches the FMU (the value references exist and have
//! this type, the variable may be set now), because an FMU answers a wrong one with
//! Error, which would end the instance.

use std::ffi::{c_char, CStr};
use std::ptr;

use super::{c_string, fmi2_boolean, Instance};
use crate::binary::Api;
use crate::description::{Access, FmiVersion, Variable, VariableType};
use crate::error::FmuError;
use crate::state::{settable, READABLE, WRITABLE};
use crate::value::{exact_integer, Value};
use crate::{fmi2, fmi3};

impl Instance {
    /// The value of a scalar variable as `f64`, if exact (see [`Value::to_f64`]).
    pub fn get_f64(&mut self, variable: &Variable) -> Result<f64, FmuError> {
        if matches!(
            variable.variable_type,
            VariableType::String | VariableType::Binary | VariableType::Clock
        ) {
            return Err(type_mismatch(variable, "f64"));
        }
        let value = self.get_value(variable)?;
        value.to_f64().ok_or_else(|| FmuError::NotRepresentable {
            variable: variable.name.clone(),
            value: value.to_string(),
            target: "f64",
        })
    }

    /// Sets a scalar variable from an `f64`: floats as they are (rounded to Float32 for
    /// a Float32), integers and enumerations only if `value` is a whole number in the
    /// type's range, booleans only from 0 and 1.
    pub fn set_f64(&mut self, variable: &Variable, value: f64) -> Result<(), FmuError> {
        let typed = self.typed(variable, value)?;
        self.set_value(variable, &typed)
    }

    /// `value` as a value of `variable`'s type, if it is one exactly (see [`Self::set_f64`]).
    fn typed(&self, variable: &Variable, value: f64) -> Result<Value, FmuError> {
        let not_representable = |target| FmuError::NotRepresentable {
            variable: variable.name.clone(),
            value: value.to_string(),
            target,
        };
        let integer = |min: i128, max: i128, target| {
            exact_integer(value, min, max).ok_or_else(|| not_representable(target))
        };
        // The casts below are exact: `integer` checked the range.
        let typed = match variable.variable_type {
            VariableType::Float64 => Value::Float64(value),
            VariableType::Float32 => Value::Float32(value as f32),
            VariableType::Int8 => {
                Value::Int8(integer(i8::MIN.into(), i8::MAX.into(), "Int8")? as i8)
            }
            VariableType::UInt8 => Value::UInt8(integer(0, u8::MAX.into(), "UInt8")? as u8),
            VariableType::Int16 => {
                Value::Int16(integer(i16::MIN.into(), i16::MAX.into(), "Int16")? as i16)
            }
            VariableType::UInt16 => Value::UInt16(integer(0, u16::MAX.into(), "UInt16")? as u16),
            VariableType::Int32 => {
                Value::Int32(integer(i32::MIN.into(), i32::MAX.into(), "Int32")? as i32)
            }
            VariableType::UInt32 => Value::UInt32(integer(0, u32::MAX.into(), "UInt32")? as u32),
            VariableType::Int64 => {
                Value::Int64(integer(i64::MIN.into(), i64::MAX.into(), "Int64")? as i64)
            }
            VariableType::UInt64 => Value::UInt64(integer(0, u64::MAX.into(), "UInt64")? as u64),
            VariableType::Enumeration => {
                let (min, max) = match self.description().fmi_version {
                    FmiVersion::Fmi2 => (i32::MIN.into(), i32::MAX.into()),
                    FmiVersion::Fmi3 => (i64::MIN.into(), i64::MAX.into()),
                };
                Value::Enumeration(integer(min, max, "Enumeration")? as i64)
            }
            VariableType::Boolean => Value::Boolean(if value == 0.0 {
                false
            } else if value == 1.0 {
                true
            } else {
                return Err(not_representable("Boolean (0 or 1)"));
            }),
            VariableType::String | VariableType::Binary | VariableType::Clock => {
                return Err(type_mismatch(variable, "f64"));
            }
        };
        Ok(typed)
    }

    /// All elements of an FMI 3 array variable of a numeric or Boolean type as `f64`,
    /// row-major, in one call: `values` has as many elements as the array. An Int64 or
    /// UInt64 element beyond 2^53 is an error (see [`Value::to_f64`]).
    pub fn get_f64_array(
        &mut self,
        variable: &Variable,
        values: &mut [f64],
    ) -> Result<(), FmuError> {
        self.check_array(variable, values.len())?;
        let vr = [variable.value_reference];
        let n = values.len();
        // Float64 straight into `values`; the other types through their own values.
        let typed: Vec<Value> = match variable.variable_type {
            VariableType::Float64 => return self.read::<f64>(&vr, values),
            VariableType::Float32 => self.read_array(&vr, n, Value::Float32)?,
            VariableType::Int8 => self.read_array(&vr, n, Value::Int8)?,
            VariableType::UInt8 => self.read_array(&vr, n, Value::UInt8)?,
            VariableType::Int16 => self.read_array(&vr, n, Value::Int16)?,
            VariableType::UInt16 => self.read_array(&vr, n, Value::UInt16)?,
            VariableType::Int32 => self.read_array(&vr, n, Value::Int32)?,
            VariableType::UInt32 => self.read_array(&vr, n, Value::UInt32)?,
            VariableType::Int64 => self.read_array(&vr, n, Value::Int64)?,
            VariableType::UInt64 => self.read_array(&vr, n, Value::UInt64)?,
            VariableType::Boolean => self.read_array(&vr, n, Value::Boolean)?,
            _ => return Err(type_mismatch(variable, "a numeric array")),
        };
        for (out, value) in values.iter_mut().zip(typed) {
            *out = value.to_f64().ok_or_else(|| FmuError::NotRepresentable {
                variable: variable.name.clone(),
                value: value.to_string(),
                target: "f64",
            })?;
        }
        Ok(())
    }

    /// Sets all elements of an FMI 3 array variable of a numeric or Boolean type,
    /// row-major, in one call: each element as [`Self::set_f64`] takes a scalar (rounded
    /// to Float32 for a Float32; whole numbers in range for the integers, 0 or 1 for a
    /// Boolean, else an error and nothing set).
    pub fn set_f64_array(&mut self, variable: &Variable, values: &[f64]) -> Result<(), FmuError> {
        self.check_array(variable, values.len())?;
        self.check_settable(variable)?;
        let vr = [variable.value_reference];
        if variable.variable_type == VariableType::Float64 {
            return self.write::<f64>(&vr, values);
        }
        let typed = values
            .iter()
            .map(|&x| self.typed(variable, x))
            .collect::<Result<Vec<Value>, FmuError>>()?;
        // `typed` gives every element the variable's own type, so each `pick` below
        // keeps them all.
        macro_rules! write_as {
            ($variant:ident, $type:ty) => {{
                let xs: Vec<$type> = typed
                    .iter()
                    .filter_map(|v| match v {
                        Value::$variant(x) => Some(*x),
                        _ => None,
                    })
                    .collect();
                self.check_array(variable, xs.len())?;
                self.write::<$type>(&vr, &xs)
            }};
        }
        match variable.variable_type {
            VariableType::Float32 => write_as!(Float32, f32),
            VariableType::Int8 => write_as!(Int8, i8),
            VariableType::UInt8 => write_as!(UInt8, u8),
            VariableType::Int16 => write_as!(Int16, i16),
            VariableType::UInt16 => write_as!(UInt16, u16),
            VariableType::Int32 => write_as!(Int32, i32),
            VariableType::UInt32 => write_as!(UInt32, u32),
            VariableType::Int64 => write_as!(Int64, i64),
            VariableType::UInt64 => write_as!(UInt64, u64),
            VariableType::Boolean => write_as!(Boolean, bool),
            _ => Err(type_mismatch(variable, "a numeric array")),
        }
    }

    /// Reads one array of `n` elements through `T`'s getter, as values.
    fn read_array<T: Scalar>(
        &mut self,
        vr: &[u32],
        n: usize,
        value: fn(T) -> Value,
    ) -> Result<Vec<Value>, FmuError> {
        let mut raw = vec![T::default(); n];
        self.read(vr, &mut raw)?;
        Ok(raw.into_iter().map(value).collect())
    }

    /// An FMI 3 array of this FMU, of a numeric or Boolean type, with `count` elements.
    fn check_array(&self, variable: &Variable, count: usize) -> Result<(), FmuError> {
        if !self.description().owns(variable) {
            return Err(FmuError::ForeignVariable {
                variable: variable.name.clone(),
            });
        }
        if !variable.is_array() || self.description().fmi_version != FmiVersion::Fmi3 {
            return Err(type_mismatch(variable, "a numeric array"));
        }
        if !array_type(variable.variable_type) {
            return Err(type_mismatch(variable, "a numeric array"));
        }
        let elements = self
            .description()
            .element_count(variable)
            .map_err(|message| FmuError::InvalidArgument {
                operation: "array",
                message: format!("{}: {message}", variable.name),
            })?;
        if elements != count {
            return Err(FmuError::InvalidArgument {
                operation: "array",
                message: format!("{} has {elements} elements, not {count}", variable.name),
            });
        }
        Ok(())
    }

    /// The value of a scalar variable in its own type.
    pub fn get_value(&mut self, variable: &Variable) -> Result<Value, FmuError> {
        self.check_variable(variable)?;
        let vr = [variable.value_reference];
        Ok(match variable.variable_type {
            VariableType::Float32 => Value::Float32(self.read_one(variable)?),
            VariableType::Float64 => Value::Float64(self.read_one(variable)?),
            VariableType::Int8 => Value::Int8(self.read_one(variable)?),
            VariableType::UInt8 => Value::UInt8(self.read_one(variable)?),
            VariableType::Int16 => Value::Int16(self.read_one(variable)?),
            VariableType::UInt16 => Value::UInt16(self.read_one(variable)?),
            VariableType::Int32 => Value::Int32(self.read_one(variable)?),
            VariableType::UInt32 => Value::UInt32(self.read_one(variable)?),
            VariableType::Int64 => Value::Int64(self.read_one(variable)?),
            VariableType::UInt64 => Value::UInt64(self.read_one(variable)?),
            VariableType::Boolean => {
                let mut value = [false];
                self.read_booleans(&vr, &mut value)?;
                Value::Boolean(value[0])
            }
            VariableType::Enumeration => match self.description().fmi_version {
                FmiVersion::Fmi2 => Value::Enumeration(i64::from(self.read_one::<i32>(variable)?)),
                FmiVersion::Fmi3 => Value::Enumeration(self.read_one::<i64>(variable)?),
            },
            VariableType::String => Value::String(take_one(self.read_strings(&vr)?)),
            VariableType::Binary => Value::Binary(take_one(self.read_binaries(&vr)?)),
            VariableType::Clock => {
                return Err(type_mismatch(
                    variable,
                    "a value (clocks are not supported)",
                ))
            }
        })
    }

    /// Sets a scalar variable to a value of its own type (an Enumeration also from an
    /// integer value of its storage type).
    pub fn set_value(&mut self, variable: &Variable, value: &Value) -> Result<(), FmuError> {
        self.check_variable(variable)?;
        self.check_settable(variable)?;
        let vr = [variable.value_reference];
        let version = self.description().fmi_version;
        match (variable.variable_type, value) {
            (VariableType::Float32, Value::Float32(x)) => self.write::<f32>(&vr, &[*x]),
            (VariableType::Float64, Value::Float64(x)) => self.write::<f64>(&vr, &[*x]),
            (VariableType::Int8, Value::Int8(x)) => self.write::<i8>(&vr, &[*x]),
            (VariableType::UInt8, Value::UInt8(x)) => self.write::<u8>(&vr, &[*x]),
            (VariableType::Int16, Value::Int16(x)) => self.write::<i16>(&vr, &[*x]),
            (VariableType::UInt16, Value::UInt16(x)) => self.write::<u16>(&vr, &[*x]),
            (VariableType::Int32, Value::Int32(x)) => self.write::<i32>(&vr, &[*x]),
            (VariableType::UInt32, Value::UInt32(x)) => self.write::<u32>(&vr, &[*x]),
            (VariableType::Int64, Value::Int64(x)) => self.write::<i64>(&vr, &[*x]),
            (VariableType::UInt64, Value::UInt64(x)) => self.write::<u64>(&vr, &[*x]),
            (VariableType::Boolean, Value::Boolean(x)) => self.write_booleans(&vr, &[*x]),
            (VariableType::Enumeration, Value::Enumeration(x)) => match version {
                FmiVersion::Fmi2 => {
                    let x = i32::try_from(*x).map_err(|_| FmuError::NotRepresentable {
                        variable: variable.name.clone(),
                        value: x.to_string(),
                        target: "an FMI 2 Enumeration (Integer)",
                    })?;
                    self.write::<i32>(&vr, &[x])
                }
                FmiVersion::Fmi3 => self.write::<i64>(&vr, &[*x]),
            },
            (VariableType::Enumeration, Value::Int32(x)) if version == FmiVersion::Fmi2 => {
                self.write::<i32>(&vr, &[*x])
            }
            (VariableType::Enumeration, Value::Int64(x)) if version == FmiVersion::Fmi3 => {
                self.write::<i64>(&vr, &[*x])
            }
            (VariableType::String, Value::String(text)) => self.write_strings(&vr, &[text]),
            (VariableType::Binary, Value::Binary(bytes)) => self.write_binaries(&vr, &[bytes]),
            _ => Err(FmuError::TypeMismatch {
                variable: variable.name.clone(),
                variable_type: variable.variable_type,
                requested: value_kind(value),
            }),
        }
    }

    /// Checks the state and the variables, then reads `values` through `T`'s getter.
    fn read_checked<T: Scalar>(&mut self, vrs: &[u32], values: &mut [T]) -> Result<(), FmuError> {
        self.check_references(T::ACCESS, vrs, values.len(), false)?;
        self.read(vrs, values)
    }

    fn write_checked<T: Scalar>(&mut self, vrs: &[u32], values: &[T]) -> Result<(), FmuError> {
        self.check_references(T::ACCESS, vrs, values.len(), true)?;
        self.write(vrs, values)
    }

    fn read_one<T: Scalar>(&mut self, variable: &Variable) -> Result<T, FmuError> {
        let mut value = [T::default()];
        self.read(&[variable.value_reference], &mut value)?;
        Ok(value[0])
    }

    /// Reads through `T`'s getter; the variables were checked.
    fn read<T: Scalar>(&mut self, vrs: &[u32], values: &mut [T]) -> Result<(), FmuError> {
        let operation = self.pick((T::FMI2_GET, T::FMI3_GET));
        self.expect_state(operation, READABLE)?;
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            Api::Fmi2(api) => {
                let getter = T::fmi2_get(api).ok_or_else(|| self.missing(operation))?;
                // SAFETY: the getter's type is the header's; both slices have `vrs.len()`
                // elements (checked), which is the count passed.
                unsafe { getter(self.handle, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
            }
            Api::Fmi3(api) => {
                let getter = T::fmi3_get(api).ok_or_else(|| self.missing(operation))?;
                // SAFETY: as above; nValues is `values.len()`: the count for scalars, the
                // element count (checked by `check_array`) for one array.
                unsafe {
                    getter(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_mut_ptr(),
                        values.len(),
                    )
                }
            }
        };
        self.check(operation, status, mark).map(drop)
    }

    /// Writes through `T`'s setter; the variables were checked.
    fn write<T: Scalar>(&mut self, vrs: &[u32], values: &[T]) -> Result<(), FmuError> {
        let operation = self.pick((T::FMI2_SET, T::FMI3_SET));
        self.expect_state(operation, WRITABLE)?;
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            Api::Fmi2(api) => {
                let setter = T::fmi2_set(api).ok_or_else(|| self.missing(operation))?;
                // SAFETY: the setter's type is the header's; both slices have `vrs.len()`
                // elements (checked), which is the count passed.
                unsafe { setter(self.handle, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
            }
            Api::Fmi3(api) => {
                let setter = T::fmi3_set(api).ok_or_else(|| self.missing(operation))?;
                // SAFETY: as above; nValues is `values.len()`: the count for scalars, the
                // element count (checked by `check_array`) for one array.
                unsafe {
                    setter(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_ptr(),
                        values.len(),
                    )
                }
            }
        };
        self.check(operation, status, mark).map(drop)
    }

    fn read_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        match self.description().fmi_version {
            FmiVersion::Fmi3 => self.read::<bool>(vrs, values),
            FmiVersion::Fmi2 => {
                let mut integers = vec![fmi2::FALSE; values.len()];
                self.read::<fmi2::Boolean>(vrs, &mut integers)?;
                for (value, integer) in values.iter_mut().zip(integers) {
                    *value = integer != fmi2::FALSE;
                }
                Ok(())
            }
        }
    }

    fn write_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        match self.description().fmi_version {
            FmiVersion::Fmi3 => self.write::<bool>(vrs, values),
            FmiVersion::Fmi2 => {
                let integers: Vec<fmi2::Boolean> =
                    values.iter().map(|&value| fmi2_boolean(value)).collect();
                self.write::<fmi2::Boolean>(vrs, &integers)
            }
        }
    }

    fn read_strings(&mut self, vrs: &[u32]) -> Result<Vec<String>, FmuError> {
        let operation = self.pick(("fmi2GetString", "fmi3GetString"));
        self.expect_state(operation, READABLE)?;
        let mut pointers: Vec<*const c_char> = vec![ptr::null(); vrs.len()];
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            Api::Fmi2(api) => {
                let getter = api.get_string.ok_or_else(|| self.missing(operation))?;
                // SAFETY: one pointer slot per value reference.
                unsafe { getter(self.handle, vrs.as_ptr(), vrs.len(), pointers.as_mut_ptr()) }
            }
            Api::Fmi3(api) => {
                let getter = api.get_string.ok_or_else(|| self.missing(operation))?;
                // SAFETY: one pointer slot per value reference (scalars).
                unsafe {
                    getter(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        pointers.as_mut_ptr(),
                        pointers.len(),
                    )
                }
            }
        };
        self.check(operation, status, mark)?;
        // SAFETY: the FMU returned NUL-terminated strings (or NULL), valid until its next
        // call; they are copied now.
        Ok(pointers
            .into_iter()
            .map(|pointer| unsafe { c_text(pointer) })
            .collect())
    }

    fn write_strings(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        let operation = self.pick(("fmi2SetString", "fmi3SetString"));
        self.expect_state(operation, WRITABLE)?;
        let owned = values
            .iter()
            .map(|value| c_string(operation, "a string value", value))
            .collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<*const c_char> = owned.iter().map(|text| text.as_ptr()).collect();
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            Api::Fmi2(api) => {
                let setter = api.set_string.ok_or_else(|| self.missing(operation))?;
                // SAFETY: one NUL-terminated string per value reference, alive for the call.
                unsafe { setter(self.handle, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) }
            }
            Api::Fmi3(api) => {
                let setter = api.set_string.ok_or_else(|| self.missing(operation))?;
                // SAFETY: as above.
                unsafe {
                    setter(
                        self.handle,
                        vrs.as_ptr(),
                        vrs.len(),
                        pointers.as_ptr(),
                        pointers.len(),
                    )
                }
            }
        };
        self.check(operation, status, mark).map(drop)
    }

    fn read_binaries(&mut self, vrs: &[u32]) -> Result<Vec<Vec<u8>>, FmuError> {
        let operation = "fmi3GetBinary";
        self.expect_state(operation, READABLE)?;
        let Api::Fmi3(api) = &self.slot.binary().api else {
            return Err(self.fmi3_only(operation));
        };
        let getter = api.get_binary.ok_or_else(|| self.missing(operation))?;
        let mut sizes = vec![0usize; vrs.len()];
        let mut pointers: Vec<*const u8> = vec![ptr::null(); vrs.len()];
        let mark = self.callbacks.log.mark();
        // SAFETY: one size and one pointer slot per value reference (scalars).
        let status = unsafe {
            getter(
                self.handle,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                pointers.as_mut_ptr(),
                pointers.len(),
            )
        };
        self.check(operation, status, mark)?;
        Ok(pointers
            .into_iter()
            .zip(sizes)
            .map(|(pointer, size)| {
                if pointer.is_null() || size == 0 {
                    Vec::new()
                } else {
                    // SAFETY: the FMU returned `size` readable bytes at `pointer`, valid
                    // until its next call; they are copied now.
                    unsafe { std::slice::from_raw_parts(pointer, size) }.to_vec()
                }
            })
            .collect())
    }

    fn write_binaries(&mut self, vrs: &[u32], values: &[&[u8]]) -> Result<(), FmuError> {
        let operation = "fmi3SetBinary";
        self.expect_state(operation, WRITABLE)?;
        let Api::Fmi3(api) = &self.slot.binary().api else {
            return Err(self.fmi3_only(operation));
        };
        let setter = api.set_binary.ok_or_else(|| self.missing(operation))?;
        let sizes: Vec<usize> = values.iter().map(|value| value.len()).collect();
        let pointers: Vec<*const u8> = values.iter().map(|value| value.as_ptr()).collect();
        let mark = self.callbacks.log.mark();
        // SAFETY: one size and one pointer per value reference, the bytes alive for the call.
        let status = unsafe {
            setter(
                self.handle,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_ptr(),
                pointers.as_ptr(),
                pointers.len(),
            )
        };
        self.check(operation, status, mark).map(drop)
    }

    /// A variable this FMU owns, usable as a scalar signal.
    fn check_variable(&self, variable: &Variable) -> Result<(), FmuError> {
        if !self.description().owns(variable) {
            return Err(FmuError::ForeignVariable {
                variable: variable.name.clone(),
            });
        }
        if variable.is_array() {
            return Err(FmuError::ArrayVariable {
                variable: variable.name.clone(),
            });
        }
        Ok(())
    }

    /// The standard's rules for who may be set when, for the current state. In a state
    /// where nothing may be set, the call's own state check gives the error.
    fn check_settable(&self, variable: &Variable) -> Result<(), FmuError> {
        if !WRITABLE.contains(&self.state) {
            return Ok(());
        }
        settable(
            variable.causality,
            variable.variability,
            variable.initial,
            self.state,
        )
        .map_err(|reason| FmuError::NotSettable {
            variable: variable.name.clone(),
            state: self.state,
            reason: reason.to_string(),
        })
    }

    /// Every value reference names a scalar variable of this access family (and, for a
    /// setter, one that may be set now), and the slices match.
    fn check_references(
        &self,
        access: Access,
        vrs: &[u32],
        values: usize,
        setting: bool,
    ) -> Result<(), FmuError> {
        if vrs.len() != values {
            return Err(FmuError::InvalidArgument {
                operation: if setting { "set" } else { "get" },
                message: format!("{} value references but {values} values", vrs.len()),
            });
        }
        let description = self.description();
        for &vr in vrs {
            let mut candidates = description.by_reference(access, vr);
            let Some(variable) = candidates.next() else {
                return Err(FmuError::UnknownValueReference {
                    value_reference: vr,
                    access: access.as_str(),
                });
            };
            if variable.is_array() {
                return Err(FmuError::ArrayVariable {
                    variable: variable.name.clone(),
                });
            }
            // Of FMI 2 aliases, the one with the start value is the settable one.
            let settable = |candidate: &Variable| self.check_settable(candidate).is_ok();
            if setting && !settable(variable) && !candidates.any(settable) {
                return self.check_settable(variable);
            }
        }
        Ok(())
    }
}

macro_rules! scalar_accessors {
    ($($(#[$doc:meta])* $get:ident, $set:ident: $type:ty;)*) => {
        impl Instance {
            $(
                $(#[$doc])*
                ///
                /// Every value reference must name a scalar variable of this type.
                pub fn $get(&mut self, value_references: &[u32], values: &mut [$type]) -> Result<(), FmuError> {
                    self.read_checked::<$type>(value_references, values)
                }

                $(#[$doc])*
                ///
                /// Every value reference must name a scalar variable of this type that may
                /// be set in the current state.
                pub fn $set(&mut self, value_references: &[u32], values: &[$type]) -> Result<(), FmuError> {
                    self.write_checked::<$type>(value_references, values)
                }
            )*
        }
    };
}

scalar_accessors! {
    /// Float32 variables (FMI 3).
    get_float32, set_float32: f32;
    /// Float64 variables: FMI 3 Float64, FMI 2 Real.
    get_float64, set_float64: f64;
    /// Int8 variables (FMI 3).
    get_int8, set_int8: i8;
    /// UInt8 variables (FMI 3).
    get_uint8, set_uint8: u8;
    /// Int16 variables (FMI 3).
    get_int16, set_int16: i16;
    /// UInt16 variables (FMI 3).
    get_uint16, set_uint16: u16;
    /// Int32 variables: FMI 3 Int32, FMI 2 Integer and Enumeration.
    get_int32, set_int32: i32;
    /// UInt32 variables (FMI 3).
    get_uint32, set_uint32: u32;
    /// Int64 variables: FMI 3 Int64 and Enumeration.
    get_int64, set_int64: i64;
    /// UInt64 variables (FMI 3).
    get_uint64, set_uint64: u64;
}

impl Instance {
    /// Boolean variables.
    ///
    /// Every value reference must name a scalar variable of this type.
    pub fn get_boolean(
        &mut self,
        value_references: &[u32],
        values: &mut [bool],
    ) -> Result<(), FmuError> {
        self.check_references(Access::Boolean, value_references, values.len(), false)?;
        self.read_booleans(value_references, values)
    }

    /// Boolean variables.
    ///
    /// Every value reference must name a scalar variable of this type that may be set in
    /// the current state.
    pub fn set_boolean(
        &mut self,
        value_references: &[u32],
        values: &[bool],
    ) -> Result<(), FmuError> {
        self.check_references(Access::Boolean, value_references, values.len(), true)?;
        self.write_booleans(value_references, values)
    }

    /// String variables.
    pub fn get_string(&mut self, value_references: &[u32]) -> Result<Vec<String>, FmuError> {
        self.check_references(
            Access::String,
            value_references,
            value_references.len(),
            false,
        )?;
        self.read_strings(value_references)
    }

    /// String variables; a string must not contain NUL.
    pub fn set_string(
        &mut self,
        value_references: &[u32],
        values: &[&str],
    ) -> Result<(), FmuError> {
        self.check_references(Access::String, value_references, values.len(), true)?;
        self.write_strings(value_references, values)
    }

    /// Binary variables (FMI 3).
    pub fn get_binary(&mut self, value_references: &[u32]) -> Result<Vec<Vec<u8>>, FmuError> {
        self.check_references(
            Access::Binary,
            value_references,
            value_references.len(),
            false,
        )?;
        self.read_binaries(value_references)
    }

    /// Binary variables (FMI 3).
    pub fn set_binary(
        &mut self,
        value_references: &[u32],
        values: &[&[u8]],
    ) -> Result<(), FmuError> {
        self.check_references(Access::Binary, value_references, values.len(), true)?;
        self.write_binaries(value_references, values)
    }
}

/// A C scalar type with its getter and setter in each FMI version.
trait Scalar: Copy + Default {
    const ACCESS: Access;
    const FMI2_GET: &'static str;
    const FMI2_SET: &'static str;
    const FMI3_GET: &'static str;
    const FMI3_SET: &'static str;
    fn fmi2_get(_api: &fmi2::Api) -> Option<fmi2::GetFn<Self>> {
        None
    }
    fn fmi2_set(_api: &fmi2::Api) -> Option<fmi2::SetFn<Self>> {
        None
    }
    fn fmi3_get(api: &fmi3::Api) -> Option<fmi3::GetFn<Self>>;
    fn fmi3_set(api: &fmi3::Api) -> Option<fmi3::SetFn<Self>>;
}

macro_rules! scalar {
    ($type:ty, $access:ident, $fmi3_get:ident, $fmi3_set:ident $(, fmi2: $fmi2_name:literal, $fmi2_get:ident, $fmi2_set:ident)?) => {
        impl Scalar for $type {
            const ACCESS: Access = Access::$access;
            const FMI2_GET: &'static str = scalar!(@fmi2_name get $($fmi2_name)?);
            const FMI2_SET: &'static str = scalar!(@fmi2_name set $($fmi2_name)?);
            const FMI3_GET: &'static str = concat!("fmi3Get", stringify!($access));
            const FMI3_SET: &'static str = concat!("fmi3Set", stringify!($access));
            $(
                fn fmi2_get(api: &fmi2::Api) -> Option<fmi2::GetFn<Self>> {
                    api.$fmi2_get
                }
                fn fmi2_set(api: &fmi2::Api) -> Option<fmi2::SetFn<Self>> {
                    api.$fmi2_set
                }
            )?
            fn fmi3_get(api: &fmi3::Api) -> Option<fmi3::GetFn<Self>> {
                api.$fmi3_get
            }
            fn fmi3_set(api: &fmi3::Api) -> Option<fmi3::SetFn<Self>> {
                api.$fmi3_set
            }
        }
    };
    (@fmi2_name get $name:literal) => { concat!("fmi2Get", $name) };
    (@fmi2_name set $name:literal) => { concat!("fmi2Set", $name) };
    (@fmi2_name get) => { "(no FMI 2 getter)" };
    (@fmi2_name set) => { "(no FMI 2 setter)" };
}

scalar!(f32, Float32, get_float32, set_float32);
scalar!(f64, Float64, get_float64, set_float64, fmi2: "Real", get_real, set_real);
scalar!(i8, Int8, get_int8, set_int8);
scalar!(u8, UInt8, get_uint8, set_uint8);
scalar!(i16, Int16, get_int16, set_int16);
scalar!(u16, UInt16, get_uint16, set_uint16);
scalar!(i32, Int32, get_int32, set_int32, fmi2: "Integer", get_integer, set_integer);
scalar!(u32, UInt32, get_uint32, set_uint32);
scalar!(i64, Int64, get_int64, set_int64);
scalar!(u64, UInt64, get_uint64, set_uint64);
scalar!(bool, Boolean, get_boolean, set_boolean);

impl Scalar for fmi2::Boolean {
    const ACCESS: Access = Access::Boolean;
    const FMI2_GET: &'static str = "fmi2GetBoolean";
    const FMI2_SET: &'static str = "fmi2SetBoolean";
    const FMI3_GET: &'static str = "(FMI 3 uses bool)";
    const FMI3_SET: &'static str = "(FMI 3 uses bool)";
    fn fmi2_get(api: &fmi2::Api) -> Option<fmi2::GetFn<Self>> {
        api.get_boolean
    }
    fn fmi2_set(api: &fmi2::Api) -> Option<fmi2::SetFn<Self>> {
        api.set_boolean
    }
    fn fmi3_get(_api: &fmi3::Api) -> Option<fmi3::GetFn<Self>> {
        None
    }
    fn fmi3_set(_api: &fmi3::Api) -> Option<fmi3::SetFn<Self>> {
        None
    }
}

fn type_mismatch(variable: &Variable, requested: &'static str) -> FmuError {
    FmuError::TypeMismatch {
        variable: variable.name.clone(),
        variable_type: variable.variable_type,
        requested,
    }
}

fn value_kind(value: &Value) -> &'static str {
    match value {
        Value::Float32(_) => "Float32",
        Value::Float64(_) => "Float64",
        Value::Int8(_) => "Int8",
        Value::UInt8(_) => "UInt8",
        Value::Int16(_) => "Int16",
        Value::UInt16(_) => "UInt16",
        Value::Int32(_) => "Int32",
        Value::UInt32(_) => "UInt32",
        Value::Int64(_) => "Int64",
        Value::UInt64(_) => "UInt64",
        Value::Boolean(_) => "Boolean",
        Value::String(_) => "String",
        Value::Binary(_) => "Binary",
        Value::Enumeration(_) => "Enumeration",
        Value::Clock(_) => "Clock",
    }
}

fn take_one<T: Default>(values: Vec<T>) -> T {
    values.into_iter().next().unwrap_or_default()
}

/// A C string as text, empty for NULL, invalid UTF-8 replaced.
///
/// # Safety
/// `pointer` is NULL or NUL-terminated.
unsafe fn c_text(pointer: *const c_char) -> String {
    if pointer.is_null() {
        String::new()
    } else {
        // SAFETY: not NULL, NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(pointer) }
            .to_string_lossy()
            .into_owned()
    }
}

/// The types whose FMI 3 arrays are read and written as `f64` elements.
fn array_type(variable_type: VariableType) -> bool {
    !matches!(
        variable_type,
        VariableType::String
            | VariableType::Binary
            | VariableType::Clock
            | VariableType::Enumeration
    )
}
