//! What the engine needs from a component: its variables, the FMI-like life cycle, and batched
//! exchange of values in an order fixed once before the run.

use std::fmt;

use serde::Serialize;

/// The type of a variable, as in FMI 2.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
    /// Exchanged as an Integer.
    Enumeration,
}

impl Type {
    /// Whether values of this type are exchanged and recorded each step (strings are not).
    pub fn is_numeric(self) -> bool {
        !matches!(self, Type::String)
    }

    /// The buffer a value of this type travels in.
    pub(crate) fn lane(self) -> Option<Lane> {
        match self {
            Type::Real => Some(Lane::Real),
            Type::Integer | Type::Enumeration => Some(Lane::Integer),
            Type::Boolean => Some(Lane::Boolean),
            Type::String => None,
        }
    }
}

impl fmt::Display for Type {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
            Type::String => "String",
            Type::Enumeration => "Enumeration",
        };
        f.write_str(s)
    }
}

/// Which of the per-type buffers of [`Values`] a variable uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Lane {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        };
        f.write_str(s)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl fmt::Display for Variability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        };
        f.write_str(s)
    }
}

/// One variable of a component.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: Option<String>,
    pub start: Option<Value>,
}

impl Variable {
    /// A continuous Real variable: the common case for signals.
    pub fn real(name: &str, causality: Causality, unit: Option<&str>) -> Variable {
        Variable {
            name: name.to_owned(),
            ty: Type::Real,
            causality,
            variability: Variability::Continuous,
            unit: unit.map(str::to_owned),
            start: None,
        }
    }
}

/// A value to set before initialization (a start value or a parameter).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    /// Also the value of an Enumeration.
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// Parse `text` as a value of type `ty`: Reals as decimal numbers, Integers and Enumerations
    /// as whole numbers, Booleans as `true`/`false`/`1`/`0`, Strings as given.
    pub fn parse(ty: Type, text: &str) -> Result<Value, String> {
        let trimmed = text.trim();
        match ty {
            Type::Real => match trimmed.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Value::Real(v)),
                Ok(v) => Err(format!("{v} is not a finite number")),
                Err(_) => Err(format!("`{text}` is not a number")),
            },
            Type::Integer | Type::Enumeration => trimmed
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| format!("`{text}` is not a whole number ({ty})")),
            Type::Boolean => match trimmed.to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!("`{text}` is not a Boolean (true or false)")),
            },
            Type::String => Ok(Value::String(text.to_owned())),
        }
    }

    /// Whether this value may be given to a variable of type `ty`.
    pub fn fits(&self, ty: Type) -> bool {
        matches!(
            (self, ty),
            (Value::Real(_), Type::Real)
                | (Value::Integer(_), Type::Integer | Type::Enumeration)
                | (Value::Boolean(_), Type::Boolean)
                | (Value::String(_), Type::String)
        )
    }

    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
            Value::String(_) => "String",
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
        }
    }
}

/// Variables exchanged every step, by type, as indices into [`Component::variables`]. The order
/// here is the order of the values in the matching [`Values`] buffers.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Exchange {
    pub real: Vec<usize>,
    /// Integers and Enumerations.
    pub integer: Vec<usize>,
    pub boolean: Vec<usize>,
}

impl Exchange {
    pub fn is_empty(&self) -> bool {
        self.real.is_empty() && self.integer.is_empty() && self.boolean.is_empty()
    }

    /// Add `variable` to the list of its lane unless it is there; its slot in that lane.
    pub(crate) fn slot(&mut self, lane: Lane, variable: usize) -> usize {
        let list = match lane {
            Lane::Real => &mut self.real,
            Lane::Integer => &mut self.integer,
            Lane::Boolean => &mut self.boolean,
        };
        match list.iter().position(|&v| v == variable) {
            Some(k) => k,
            None => {
                list.push(variable);
                list.len() - 1
            }
        }
    }
}

/// How many values there are of each type: the first variables of an [`Exchange`] (and values
/// of its [`Values`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub real: usize,
    pub integer: usize,
    pub boolean: usize,
}

impl Exchange {
    /// The length of each list.
    pub fn counts(&self) -> Counts {
        Counts {
            real: self.real.len(),
            integer: self.integer.len(),
            boolean: self.boolean.len(),
        }
    }
}

impl Counts {
    pub fn is_empty(&self) -> bool {
        self.real == 0 && self.integer == 0 && self.boolean == 0
    }
}

/// Which of its bound outputs a [`Component::get_outputs`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outputs {
    /// Only those other components are connected to: of each type, the first
    /// [`Counts`] given to [`Component::bind`]. The other values keep what they held.
    Connected,
    /// Every bound output: the step's row is recorded.
    All,
}

/// Values of an [`Exchange`], by type, in its order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
}

impl Values {
    /// Zeroed buffers sized for `exchange`.
    pub fn for_exchange(exchange: &Exchange) -> Values {
        Values {
            real: vec![0.0; exchange.real.len()],
            integer: vec![0; exchange.integer.len()],
            boolean: vec![false; exchange.boolean.len()],
        }
    }
}

/// How the engine advances a component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Has state: advanced by [`Component::do_step`]; its outputs after `do_step(t, h)` are
    /// valid at `t + h`.
    Stepped,
    /// Its outputs are a function of time only (a signal source, such as a drive cycle). It has
    /// no inputs and is evaluated at each communication point through [`Component::set_time`],
    /// never stepped.
    Source,
}

/// A failed call into a component. The engine adds the component's name and the time.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentError {
    /// The call that failed, e.g. `fmi2DoStep`.
    pub call: &'static str,
    pub message: String,
}

impl ComponentError {
    pub fn new(call: &'static str, message: impl Into<String>) -> ComponentError {
        ComponentError {
            call,
            message: message.into(),
        }
    }
}

/// A component of a co-simulation: an FMU instance, a signal source, or a test double.
///
/// The engine calls, in this order: [`bind`](Component::bind) once; [`set_value`](Component::set_value)
/// for each start value and parameter; [`setup_experiment`](Component::setup_experiment);
/// [`enter_initialization_mode`](Component::enter_initialization_mode); `set_inputs` /
/// `get_outputs`; [`exit_initialization_mode`](Component::exit_initialization_mode); then per
/// step `set_inputs`, `do_step`, `get_outputs` (for a [`Role::Source`]: `set_time`,
/// `get_outputs`); finally [`terminate`](Component::terminate). Dropping the component frees it.
///
/// `get_outputs` reads all bound outputs ([`Outputs::All`]) only when the row is recorded;
/// on the other steps only those the connections need ([`Outputs::Connected`]).
pub trait Component: Send {
    fn name(&self) -> &str;

    fn variables(&self) -> &[Variable];

    fn role(&self) -> Role {
        Role::Stepped
    }

    /// Fix, for the whole run, which variables [`set_inputs`](Component::set_inputs) sets and
    /// [`get_outputs`](Component::get_outputs) reads, and in which order. Of each type, the
    /// first `connected` of `get` feed connections (read every step), the rest are recorded
    /// only. Called once, first.
    fn bind(
        &mut self,
        set: &Exchange,
        get: &Exchange,
        connected: Counts,
    ) -> Result<(), ComponentError>;

    /// Set a start value or parameter (before initialization). `variable` indexes
    /// [`variables`](Component::variables); the engine has checked the value's type.
    fn set_value(&mut self, variable: usize, value: &Value) -> Result<(), ComponentError>;

    fn setup_experiment(&mut self, start: f64, stop: f64) -> Result<(), ComponentError>;

    fn enter_initialization_mode(&mut self) -> Result<(), ComponentError>;

    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError>;

    /// Set the bound inputs, `values` in the order given to [`bind`](Component::bind).
    fn set_inputs(&mut self, values: &Values) -> Result<(), ComponentError>;

    /// Read the bound outputs (all, or only the connected ones) into `values`, in the order
    /// given to [`bind`](Component::bind).
    fn get_outputs(&mut self, values: &mut Values, outputs: Outputs) -> Result<(), ComponentError>;

    /// Advance from `time` to `time + step`.
    fn do_step(&mut self, time: f64, step: f64) -> Result<(), ComponentError>;

    /// For a [`Role::Source`]: the time its next `get_outputs` is for.
    fn set_time(&mut self, _time: f64) -> Result<(), ComponentError> {
        Ok(())
    }

    /// For a [`Role::Source`]: [`set_time`](Component::set_time), then
    /// [`get_outputs`](Component::get_outputs), in one call (the engine's, at each communication
    /// point).
    #[inline]
    fn outputs_at(
        &mut self,
        time: f64,
        values: &mut Values,
        outputs: Outputs,
    ) -> Result<(), ComponentError> {
        self.set_time(time)?;
        self.get_outputs(values, outputs)
    }

    /// One Gauss-Seidel step in one call (the engine's, so that a step costs one dynamic call per
    /// component instead of three): [`set_inputs`](Component::set_inputs) when there are
    /// `inputs`, [`do_step`](Component::do_step) from `time` over `step`, then
    /// [`get_outputs`](Component::get_outputs) when `outputs` are wanted. A failure comes with
    /// the time of the failed call: `time`, or `time + step` for reading the outputs.
    #[inline]
    fn set_step_get(
        &mut self,
        inputs: Option<&Values>,
        time: f64,
        step: f64,
        outputs: Option<(&mut Values, Outputs)>,
    ) -> Result<(), (ComponentError, f64)> {
        if let Some(values) = inputs {
            self.set_inputs(values).map_err(|e| (e, time))?;
        }
        self.do_step(time, step).map_err(|e| (e, time))?;
        if let Some((values, which)) = outputs {
            self.get_outputs(values, which)
                .map_err(|e| (e, time + step))?;
        }
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), ComponentError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_by_type() {
        assert_eq!(Value::parse(Type::Real, " 1.5e3"), Ok(Value::Real(1500.0)));
        assert!(Value::parse(Type::Real, "nan").is_err());
        assert!(
            Value::parse(Type::Real, "abc")
                .unwrap_err()
                .contains("`abc`")
        );
        assert_eq!(Value::parse(Type::Integer, "3"), Ok(Value::Integer(3)));
        assert!(Value::parse(Type::Integer, "3.5").is_err());
        assert_eq!(
            Value::parse(Type::Boolean, "TRUE"),
            Ok(Value::Boolean(true))
        );
        assert_eq!(Value::parse(Type::Boolean, "0"), Ok(Value::Boolean(false)));
        assert!(Value::parse(Type::Boolean, "yes").is_err());
        assert_eq!(
            Value::parse(Type::String, " a b "),
            Ok(Value::String(" a b ".into()))
        );
        assert!(Value::Integer(1).fits(Type::Enumeration));
        assert!(!Value::Integer(1).fits(Type::Real));
    }

    #[test]
    fn exchange_slots_are_stable_and_deduplicated() {
        let mut e = Exchange::default();
        assert_eq!(e.slot(Lane::Real, 4), 0);
        assert_eq!(e.slot(Lane::Integer, 2), 0);
        assert_eq!(e.slot(Lane::Real, 1), 1);
        assert_eq!(e.slot(Lane::Real, 4), 0);
        assert_eq!(e.real, [4, 1]);
        let v = Values::for_exchange(&e);
        assert_eq!((v.real.len(), v.integer.len(), v.boolean.len()), (2, 1, 0));
    }
}
