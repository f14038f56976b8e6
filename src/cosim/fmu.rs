//! An FMI 2.0 co-simulation instance as a component.

use std::sync::Arc;

use crate::cosim::component::{
    Causality, Component, ComponentError, Counts, Exchange, Outputs, Type, Value, Values,
    Variability, Variable,
};
use crate::fmi::{self, FmiError, Fmu, ImportError, Instance, ModelDescription, VariableKind};

/// An instance of an FMU. Its variables are those of the model description; the variables
/// exchanged each step are resolved to value references once, in [`Component::bind`], and set
/// and read with one batched call per type (on the steps whose row is not recorded, of the
/// outputs the connections need only).
pub struct FmuComponent {
    // Dropped first: the instance is terminated and freed while its FMU is still unpacked.
    instance: Instance,
    fmu: Arc<Fmu>,
    name: String,
    variables: Vec<Variable>,
    value_references: Vec<u32>,
    set: References,
    get: References,
    /// Of each type, how many of `get` are read on every step (the connected outputs first).
    get_connected: Counts,
    get_all: Counts,
}

#[derive(Default)]
struct References {
    real: Vec<u32>,
    integer: Vec<u32>,
    boolean: Vec<u32>,
}

impl References {
    fn of(exchange: &Exchange, value_references: &[u32]) -> Result<References, ComponentError> {
        let resolve = |list: &[usize]| {
            list.iter()
                .map(|&k| value_references.get(k).copied())
                .collect::<Option<Vec<u32>>>()
                .ok_or_else(|| ComponentError::new("bind", "variable index out of range"))
        };
        Ok(References {
            real: resolve(&exchange.real)?,
            integer: resolve(&exchange.integer)?,
            boolean: resolve(&exchange.boolean)?,
        })
    }
}

impl FmuComponent {
    /// Instantiate `fmu` as a component named `instance_name`.
    pub fn new(
        fmu: Arc<Fmu>,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<FmuComponent, ImportError> {
        let instance = fmu.instantiate(instance_name, logging_on)?;
        let description = fmu.description();
        let variables = description.variables.iter().map(variable_of).collect();
        let value_references = description
            .variables
            .iter()
            .map(|v| v.value_reference)
            .collect();
        Ok(FmuComponent {
            instance,
            name: instance_name.to_owned(),
            variables,
            value_references,
            set: References::default(),
            get: References::default(),
            get_connected: Counts::default(),
            get_all: Counts::default(),
            fmu,
        })
    }

    pub fn description(&self) -> &ModelDescription {
        self.fmu.description()
    }

    /// The instance, for calls the engine does not make (e.g. getting and setting FMU state).
    pub fn instance(&mut self) -> &mut Instance {
        &mut self.instance
    }

    fn value_reference(&self, variable: usize) -> Result<u32, ComponentError> {
        self.value_references
            .get(variable)
            .copied()
            .ok_or_else(|| ComponentError::new("setValue", "variable index out of range"))
    }
}

/// The engine's view of a model-description variable.
pub fn variable_of(v: &fmi::ScalarVariable) -> Variable {
    let (ty, unit, start) = match &v.kind {
        VariableKind::Real { start, unit, .. } => {
            (Type::Real, unit.clone(), start.map(Value::Real))
        }
        VariableKind::Integer { start, .. } => (Type::Integer, None, start.map(Value::Integer)),
        VariableKind::Boolean { start } => (Type::Boolean, None, start.map(Value::Boolean)),
        VariableKind::String { start } => (Type::String, None, start.clone().map(Value::String)),
        VariableKind::Enumeration { start, .. } => {
            (Type::Enumeration, None, start.map(Value::Integer))
        }
    };
    Variable {
        name: v.name.clone(),
        ty,
        causality: match v.causality {
            fmi::Causality::Parameter => Causality::Parameter,
            fmi::Causality::CalculatedParameter => Causality::CalculatedParameter,
            fmi::Causality::Input => Causality::Input,
            fmi::Causality::Output => Causality::Output,
            fmi::Causality::Local => Causality::Local,
            fmi::Causality::Independent => Causality::Independent,
        },
        variability: match v.variability {
            fmi::Variability::Constant => Variability::Constant,
            fmi::Variability::Fixed => Variability::Fixed,
            fmi::Variability::Tunable => Variability::Tunable,
            fmi::Variability::Discrete => Variability::Discrete,
            fmi::Variability::Continuous => Variability::Continuous,
        },
        unit,
        start,
    }
}

#[cold]
#[inline(never)]
fn failed(e: FmiError) -> ComponentError {
    let message = if e.message.is_empty() {
        format!("returned {}", e.status)
    } else {
        format!("returned {}: {}", e.status, e.message)
    };
    ComponentError::new(e.function, message)
}

impl Component for FmuComponent {
    fn name(&self) -> &str {
        &self.name
    }

    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn bind(
        &mut self,
        set: &Exchange,
        get: &Exchange,
        connected: Counts,
    ) -> Result<(), ComponentError> {
        let all = get.counts();
        if connected.real > all.real
            || connected.integer > all.integer
            || connected.boolean > all.boolean
        {
            return Err(ComponentError::new(
                "bind",
                "more connected outputs than bound outputs",
            ));
        }
        self.set = References::of(set, &self.value_references)?;
        self.get = References::of(get, &self.value_references)?;
        self.get_connected = connected;
        self.get_all = all;
        Ok(())
    }

    fn set_value(&mut self, variable: usize, value: &Value) -> Result<(), ComponentError> {
        let vr = [self.value_reference(variable)?];
        let instance = &mut self.instance;
        match value {
            Value::Real(v) => instance.set_real(&vr, &[*v]),
            Value::Integer(v) => instance.set_integer(&vr, &[*v]),
            Value::Boolean(v) => instance.set_boolean(&vr, &[*v]),
            Value::String(v) => instance.set_string(&vr, &[v.as_str()]),
        }
        .map_err(failed)
    }

    fn setup_experiment(&mut self, start: f64, stop: f64) -> Result<(), ComponentError> {
        self.instance
            .setup_experiment(start, Some(stop), None)
            .map_err(failed)
    }

    fn enter_initialization_mode(&mut self) -> Result<(), ComponentError> {
        self.instance.enter_initialization_mode().map_err(failed)
    }

    fn exit_initialization_mode(&mut self) -> Result<(), ComponentError> {
        self.instance.exit_initialization_mode().map_err(failed)
    }

    // Inlined into the engine's set_step_get: one call per component and step.
    #[inline(always)]
    fn set_inputs(&mut self, values: &Values) -> Result<(), ComponentError> {
        let (refs, instance) = (&self.set, &mut self.instance);
        if !refs.real.is_empty() {
            instance
                .set_real(&refs.real, &values.real)
                .map_err(failed)?;
        }
        if !refs.integer.is_empty() {
            instance
                .set_integer(&refs.integer, &values.integer)
                .map_err(failed)?;
        }
        if !refs.boolean.is_empty() {
            instance
                .set_boolean(&refs.boolean, &values.boolean)
                .map_err(failed)?;
        }
        Ok(())
    }

    // Inlined into the engine's set_step_get: one call per component and step.
    #[inline(always)]
    fn get_outputs(&mut self, values: &mut Values, outputs: Outputs) -> Result<(), ComponentError> {
        let (refs, instance) = (&self.get, &mut self.instance);
        let n = match outputs {
            Outputs::Connected => self.get_connected,
            Outputs::All => self.get_all,
        };
        // `n` is at most the lists' lengths (checked in bind); a buffer too short is refused
        // by the instance's length check.
        if n.real != 0 {
            let values = values.real.get_mut(..n.real).unwrap_or_default();
            instance
                .get_real(&refs.real[..n.real], values)
                .map_err(failed)?;
        }
        if n.integer != 0 {
            let values = values.integer.get_mut(..n.integer).unwrap_or_default();
            instance
                .get_integer(&refs.integer[..n.integer], values)
                .map_err(failed)?;
        }
        if n.boolean != 0 {
            let values = values.boolean.get_mut(..n.boolean).unwrap_or_default();
            instance
                .get_boolean(&refs.boolean[..n.boolean], values)
                .map_err(failed)?;
        }
        Ok(())
    }

    // Inlined into the engine's set_step_get: one call per component and step.
    #[inline(always)]
    fn do_step(&mut self, time: f64, step: f64) -> Result<(), ComponentError> {
        self.instance.do_step(time, step).map_err(failed)
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        self.instance.terminate().map_err(failed)
    }
}
