//! modelDescription.xml, generated from the variable table ([`ModelInfo`]), its GUID, the
//! checks the table must pass, and the drift check of the committed copy.
//!
//! The file is reproducible: no generation date, attributes in a fixed order, numbers written
//! so they read back to the same `f64` bits. The GUID is a SHA-256 of the file rendered
//! without it, so any change of the table changes the GUID, and an importer holding a stale
//! modelDescription.xml is refused at fmi2Instantiate.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use sha2::{Digest, Sha256};

use crate::logging::{Category, LOG_ALL, LOG_ALL_DESCRIPTION};
use crate::variables::{
    Causality, Initial, Kind, ModelInfo, Start, Variability, Variable, allowed_initials,
};

/// Environment variable that makes [`check_committed`] rewrite the committed file.
pub const BLESS_VARIABLE: &str = "VEHSIM_BLESS";

/// The complete FMI 2.0 co-simulation modelDescription.xml of `info`.
pub fn xml(info: &ModelInfo) -> String {
    render(info, Some(&guid(info)))
}

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`: the first 16 bytes of the SHA-256 of the model
/// description rendered without its `guid` attribute.
pub fn guid(info: &ModelInfo) -> String {
    let digest = Sha256::digest(render(info, None).as_bytes());
    let hex: String = digest[..16]
        .iter()
        .map(|byte| format!("{byte:02x}"))
        .collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// Compares the committed description at `path` with [`xml`]`(info)`, after [`validate`].
/// With `VEHSIM_BLESS=1` in the environment it writes the file instead (creating its folder).
pub fn check_committed(info: &ModelInfo, path: impl AsRef<Path>) -> Result<(), String> {
    let path = path.as_ref();
    validate(info)?;
    let generated = xml(info);
    if std::env::var(BLESS_VARIABLE).is_ok_and(|value| value == "1") {
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder)
                .map_err(|error| format!("cannot create {}: {error}", folder.display()))?;
        }
        return std::fs::write(path, generated)
            .map_err(|error| format!("cannot write {}: {error}", path.display()));
    }
    let committed = std::fs::read_to_string(path).map_err(|error| {
        format!(
            "cannot read {}: {error}; run with {BLESS_VARIABLE}=1 to write it",
            path.display()
        )
    })?;
    if committed == generated {
        return Ok(());
    }
    let (line, committed_line, generated_line) = first_difference(&committed, &generated);
    Err(format!(
        "{} differs from the variable table of `{}` at line {line}:\n  committed: {committed_line}\n  generated: {generated_line}\n\
         If the change of the table is intended, rerun with {BLESS_VARIABLE}=1 to rewrite the file.",
        path.display(),
        info.model_identifier,
    ))
}

fn first_difference<'a>(a: &'a str, b: &'a str) -> (usize, &'a str, &'a str) {
    let mut a_lines = a.lines();
    let mut b_lines = b.lines();
    let mut number = 1;
    loop {
        match (a_lines.next(), b_lines.next()) {
            (Some(x), Some(y)) if x == y => number += 1,
            (x, y) => {
                return (
                    number,
                    x.unwrap_or("(end of file)"),
                    y.unwrap_or("(end of file)"),
                );
            }
        }
    }
}

/// Checks everything the standard and this layer require of a table; the `Err` lists every
/// problem, one a line, each naming the variable or unit. fmi2Instantiate refuses a table that
/// fails it, and [`check_committed`] runs it.
pub fn validate(info: &ModelInfo) -> Result<(), String> {
    let mut problems = Vec::new();
    check_header(info, &mut problems);
    check_units(info, &mut problems);
    check_variables(info, &mut problems);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "the variable table of `{}` is invalid:\n{}",
            info.model_identifier,
            problems.join("\n")
        ))
    }
}

fn check_header(info: &ModelInfo, problems: &mut Vec<String>) {
    let id = info.model_identifier;
    let is_c_identifier = id
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !is_c_identifier {
        problems.push(format!(
            "modelIdentifier `{id}` is not a C identifier (letters, digits, _)"
        ));
    }
    if info.model_name.trim().is_empty() {
        problems.push("modelName is empty".to_owned());
    }
    let experiment = info.default_experiment;
    let times = [
        experiment.start_time,
        experiment.stop_time,
        experiment.step_size,
    ];
    if !times.iter().all(|t| t.is_finite())
        || experiment.stop_time <= experiment.start_time
        || experiment.step_size <= 0.0
    {
        problems.push(format!(
            "DefaultExperiment needs finite startTime < stopTime and stepSize > 0, got {experiment:?}"
        ));
    }
}

fn check_units(info: &ModelInfo, problems: &mut Vec<String>) {
    let mut names = HashSet::new();
    for unit in info.units {
        if unit.name.is_empty() {
            problems.push("a unit has an empty name".to_owned());
        }
        if !names.insert(unit.name) {
            problems.push(format!("unit `{}` is defined twice", unit.name));
        }
        let base = unit.base;
        if !base.factor.is_finite() || base.factor == 0.0 || !base.offset.is_finite() {
            problems.push(format!(
                "unit `{}`: BaseUnit factor must be finite and non-zero, offset finite",
                unit.name
            ));
        }
        let mut display_names = HashSet::new();
        for display in unit.display_units {
            if !display_names.insert(display.name) {
                problems.push(format!(
                    "unit `{}`: display unit `{}` is defined twice",
                    unit.name, display.name
                ));
            }
            if !display.factor.is_finite() || display.factor == 0.0 || !display.offset.is_finite() {
                problems.push(format!(
                    "unit `{}`: display unit `{}` needs a finite non-zero factor and a finite offset",
                    unit.name, display.name
                ));
            }
        }
    }
}

fn check_variables(info: &ModelInfo, problems: &mut Vec<String>) {
    match info.variables.first() {
        Some(time)
            if time.name == "time"
                && time.kind == Kind::Real
                && time.causality == Causality::Independent => {}
        _ => problems
            .push("value reference 0 must be `time`, a Real with causality independent".to_owned()),
    }
    if u32::try_from(info.variables.len()).is_err() {
        problems.push("more variables than value references".to_owned());
    }
    let mut names = HashSet::new();
    for (index, variable) in info.variables.iter().enumerate() {
        let name = variable.name;
        if !names.insert(name) {
            problems.push(format!("variable `{name}` is defined twice"));
        }
        if name.trim().is_empty() || name.chars().any(char::is_control) {
            problems.push(format!(
                "variable {index} has an empty name or control characters"
            ));
        }
        if variable.value_reference as usize != index {
            problems.push(format!(
                "`{name}` has value reference {} at position {index}; references must be dense: variables[i].value_reference == i",
                variable.value_reference
            ));
        }
        if variable.causality == Causality::Independent && index != 0 {
            problems.push(format!(
                "`{name}` is independent; only `time` (value reference 0) may be"
            ));
        }
        check_combination(variable, problems);
        check_start(variable, problems);
        check_unit(info, variable, problems);
        check_bounds(variable, problems);
    }
}

fn check_combination(variable: &Variable, problems: &mut Vec<String>) {
    let name = variable.name;
    let Some(allowed) = allowed_initials(variable.causality, variable.variability) else {
        problems.push(format!(
            "`{name}`: causality {} with variability {} is not allowed",
            causality_name(variable.causality),
            variability_name(variable.variability)
        ));
        return;
    };
    if let Some(initial) = variable.initial
        && !allowed.contains(&initial)
    {
        problems.push(format!(
            "`{name}`: initial {} is not allowed for causality {} and variability {}",
            initial_name(initial),
            causality_name(variable.causality),
            variability_name(variable.variability)
        ));
    }
    if variable.kind != Kind::Real && variable.variability == Variability::Continuous {
        problems.push(format!(
            "`{name}`: only Real variables may be continuous; use discrete"
        ));
    }
}

fn check_start(variable: &Variable, problems: &mut Vec<String>) {
    let name = variable.name;
    match (variable.needs_start(), variable.start) {
        (true, None) => problems.push(format!(
            "`{name}` needs a start value (an input, or initial exact/approx)"
        )),
        (false, Some(_)) => problems.push(format!(
            "`{name}` must not have a start value (initial calculated, or independent)"
        )),
        _ => {}
    }
    let kind_matches = match variable.start {
        None => true,
        Some(Start::Real(value)) => {
            if !value.is_finite() {
                problems.push(format!("`{name}`: start {value} is not finite"));
            }
            variable.kind == Kind::Real
        }
        Some(Start::Integer(_)) => variable.kind == Kind::Integer,
        Some(Start::Boolean(_)) => variable.kind == Kind::Boolean,
        Some(Start::String(text)) => {
            if text.contains('\0') {
                problems.push(format!("`{name}`: start contains a NUL character"));
            }
            variable.kind == Kind::String
        }
    };
    if !kind_matches {
        problems.push(format!(
            "`{name}`: start {:?} does not match its kind {:?}",
            variable.start, variable.kind
        ));
    }
}

fn check_unit(info: &ModelInfo, variable: &Variable, problems: &mut Vec<String>) {
    let name = variable.name;
    if variable.kind != Kind::Real && (variable.unit.is_some() || variable.display_unit.is_some()) {
        problems.push(format!("`{name}`: only Real variables have units"));
        return;
    }
    let unit = match variable.unit {
        None => {
            if let Some(display) = variable.display_unit {
                problems.push(format!("`{name}`: display unit `{display}` without a unit"));
            }
            return;
        }
        Some(unit_name) => match info.units.iter().find(|unit| unit.name == unit_name) {
            Some(unit) => unit,
            None => {
                problems.push(format!(
                    "`{name}`: unit `{unit_name}` is not in UnitDefinitions"
                ));
                return;
            }
        },
    };
    if let Some(display) = variable.display_unit
        && !unit.display_units.iter().any(|d| d.name == display)
    {
        problems.push(format!(
            "`{name}`: display unit `{display}` is not a display unit of `{}`",
            unit.name
        ));
    }
}

fn check_bounds(variable: &Variable, problems: &mut Vec<String>) {
    let name = variable.name;
    if variable.min.is_none() && variable.max.is_none() {
        return;
    }
    if !matches!(variable.kind, Kind::Real | Kind::Integer) {
        problems.push(format!(
            "`{name}`: only Real and Integer variables have min/max"
        ));
        return;
    }
    let min = variable.min.unwrap_or(f64::NEG_INFINITY);
    let max = variable.max.unwrap_or(f64::INFINITY);
    for bound in [variable.min, variable.max].into_iter().flatten() {
        let integral =
            bound.fract() == 0.0 && bound >= f64::from(i32::MIN) && bound <= f64::from(i32::MAX);
        if !bound.is_finite() || (variable.kind == Kind::Integer && !integral) {
            problems.push(format!(
                "`{name}`: bound {bound} is not a finite value of its kind"
            ));
        }
    }
    if min > max {
        problems.push(format!("`{name}`: min {min} > max {max}"));
    }
    let start = match variable.start {
        Some(Start::Real(value)) => Some(value),
        Some(Start::Integer(value)) => Some(f64::from(value)),
        _ => None,
    };
    if let Some(start) = start
        && !(min <= start && start <= max)
    {
        problems.push(format!("`{name}`: start {start} is outside [{min}, {max}]"));
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering

fn render(info: &ModelInfo, guid: Option<&str>) -> String {
    let mut out = String::with_capacity(256 * info.variables.len() + 4096);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str("<fmiModelDescription\n");
    attribute_line(&mut out, "fmiVersion", "2.0");
    attribute_line(&mut out, "modelName", info.model_name);
    if let Some(guid) = guid {
        attribute_line(&mut out, "guid", guid);
    }
    if !info.description.is_empty() {
        attribute_line(&mut out, "description", info.description);
    }
    if !info.version.is_empty() {
        attribute_line(&mut out, "version", info.version);
    }
    if !info.generation_tool.is_empty() {
        attribute_line(&mut out, "generationTool", info.generation_tool);
    }
    attribute_line(&mut out, "variableNamingConvention", "structured");
    out.push_str("  numberOfEventIndicators=\"0\">\n");

    render_co_simulation(info, &mut out);
    render_units(info, &mut out);
    render_log_categories(&mut out);
    let experiment = info.default_experiment;
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(experiment.start_time),
        real(experiment.stop_time),
        real(experiment.step_size)
    );
    out.push_str("  <ModelVariables>\n");
    for (index, variable) in info.variables.iter().enumerate() {
        render_variable(index + 1, variable, &mut out);
    }
    out.push_str("  </ModelVariables>\n");
    render_model_structure(info, &mut out);
    out.push_str("</fmiModelDescription>\n");
    out
}

fn render_co_simulation(info: &ModelInfo, out: &mut String) {
    out.push_str("  <CoSimulation\n");
    for (name, value) in [
        ("modelIdentifier", info.model_identifier),
        ("needsExecutionTool", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canInterpolateInputs", "false"),
        ("maxOutputDerivativeOrder", "0"),
        ("canRunAsynchronuously", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
    ] {
        out.push_str("  ");
        attribute_line(out, name, value);
    }
    out.push_str("    providesDirectionalDerivative=\"false\"/>\n");
}

fn render_units(info: &ModelInfo, out: &mut String) {
    if info.units.is_empty() {
        return;
    }
    out.push_str("  <UnitDefinitions>\n");
    for unit in info.units {
        let _ = writeln!(out, "    <Unit name=\"{}\">", escape(unit.name));
        let base = unit.base;
        out.push_str("      <BaseUnit");
        for (name, exponent) in [
            ("kg", base.kg),
            ("m", base.m),
            ("s", base.s),
            ("A", base.a),
            ("K", base.k),
            ("mol", base.mol),
            ("cd", base.cd),
            ("rad", base.rad),
        ] {
            if exponent != 0 {
                let _ = write!(out, " {name}=\"{exponent}\"");
            }
        }
        if base.factor != 1.0 {
            let _ = write!(out, " factor=\"{}\"", real(base.factor));
        }
        if base.offset != 0.0 {
            let _ = write!(out, " offset=\"{}\"", real(base.offset));
        }
        out.push_str("/>\n");
        for display in unit.display_units {
            let _ = write!(out, "      <DisplayUnit name=\"{}\"", escape(display.name));
            if display.factor != 1.0 {
                let _ = write!(out, " factor=\"{}\"", real(display.factor));
            }
            if display.offset != 0.0 {
                let _ = write!(out, " offset=\"{}\"", real(display.offset));
            }
            out.push_str("/>\n");
        }
        out.push_str("    </Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

fn render_log_categories(out: &mut String) {
    out.push_str("  <LogCategories>\n");
    let categories = Category::ALL
        .iter()
        .map(|c| (c.name(), c.description()))
        .chain([(LOG_ALL, LOG_ALL_DESCRIPTION)]);
    for (name, description) in categories {
        let _ = writeln!(
            out,
            "    <Category name=\"{}\" description=\"{}\"/>",
            escape(&name.to_string_lossy()),
            escape(description)
        );
    }
    out.push_str("  </LogCategories>\n");
}

fn render_variable(index: usize, variable: &Variable, out: &mut String) {
    let _ = write!(
        out,
        "    <!-- {index} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\"",
        escape(variable.name),
        variable.value_reference
    );
    if !variable.description.is_empty() {
        let _ = write!(out, " description=\"{}\"", escape(variable.description));
    }
    let _ = write!(
        out,
        " causality=\"{}\" variability=\"{}\"",
        causality_name(variable.causality),
        variability_name(variable.variability)
    );
    if let Some(initial) = variable.initial {
        let _ = write!(out, " initial=\"{}\"", initial_name(initial));
    }
    out.push_str(">\n      <");
    out.push_str(match variable.kind {
        Kind::Real => "Real",
        Kind::Integer => "Integer",
        Kind::Boolean => "Boolean",
        Kind::String => "String",
    });
    if let Some(unit) = variable.unit {
        let _ = write!(out, " unit=\"{}\"", escape(unit));
    }
    if let Some(display_unit) = variable.display_unit {
        let _ = write!(out, " displayUnit=\"{}\"", escape(display_unit));
    }
    for (name, bound) in [("min", variable.min), ("max", variable.max)] {
        if let Some(bound) = bound {
            let text = if variable.kind == Kind::Integer {
                // Validated integral and within i32.
                format!("{}", bound as i64)
            } else {
                real(bound)
            };
            let _ = write!(out, " {name}=\"{text}\"");
        }
    }
    match variable.start {
        Some(Start::Real(value)) => {
            let _ = write!(out, " start=\"{}\"", real(value));
        }
        Some(Start::Integer(value)) => {
            let _ = write!(out, " start=\"{value}\"");
        }
        Some(Start::Boolean(value)) => {
            let _ = write!(out, " start=\"{value}\"");
        }
        Some(Start::String(value)) => {
            let _ = write!(out, " start=\"{}\"", escape(value));
        }
        None => {}
    }
    out.push_str("/>\n    </ScalarVariable>\n");
}

/// Outputs: every output. InitialUnknowns: outputs computed in initialization (initial
/// approx or calculated) and calculated parameters. `dependencies` are left out: each unknown
/// may depend on every known.
fn render_model_structure(info: &ModelInfo, out: &mut String) {
    out.push_str("  <ModelStructure>\n");
    let outputs: Vec<usize> = indices_where(info, |v| v.causality == Causality::Output);
    let initial_unknowns: Vec<usize> = indices_where(info, |v| match v.causality {
        Causality::Output => matches!(
            v.initial_or_default(),
            Some(Initial::Approx | Initial::Calculated)
        ),
        Causality::CalculatedParameter => true,
        _ => false,
    });
    for (element, indices) in [("Outputs", outputs), ("InitialUnknowns", initial_unknowns)] {
        if indices.is_empty() {
            continue;
        }
        let _ = writeln!(out, "    <{element}>");
        for index in indices {
            let _ = writeln!(out, "      <Unknown index=\"{index}\"/>");
        }
        let _ = writeln!(out, "    </{element}>");
    }
    out.push_str("  </ModelStructure>\n");
}

/// 1-based indices (the ModelStructure's `index`) of the variables matching `keep`.
fn indices_where(info: &ModelInfo, keep: impl Fn(&Variable) -> bool) -> Vec<usize> {
    (1..)
        .zip(info.variables)
        .filter(|(_, variable)| keep(variable))
        .map(|(index, _)| index)
        .collect()
}

fn attribute_line(out: &mut String, name: &str, value: &str) {
    let _ = writeln!(out, "  {name}=\"{}\"", escape(value));
}

/// An `xs:double` that reads back to the same bits: Rust's shortest round-trip form, with an
/// exponent for very large or small magnitudes (`1e-7`, `1e21`) and `.0` on integral values.
fn real(value: f64) -> String {
    if value.is_nan() {
        "NaN".to_owned()
    } else if value.is_infinite() {
        if value > 0.0 { "INF" } else { "-INF" }.to_owned()
    } else {
        format!("{value:?}")
    }
}

/// Text for an attribute value in double quotes; line breaks and tabs as character references
/// so they survive attribute-value normalisation.
fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            '\n' => escaped.push_str("&#10;"),
            '\r' => escaped.push_str("&#13;"),
            '\t' => escaped.push_str("&#9;"),
            c => escaped.push(c),
        }
    }
    escaped
}

pub(crate) fn causality_name(causality: Causality) -> &'static str {
    match causality {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub(crate) fn variability_name(variability: Variability) -> &'static str {
    match variability {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial_name(initial: Initial) -> &'static str {
    match initial {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip_and_are_xs_double() {
        for value in [
            0.0,
            -0.0,
            1.0,
            3.6,
            0.1,
            1e-7,
            1e21,
            -2.5e-300,
            f64::MAX,
            f64::MIN_POSITIVE,
            std::f64::consts::PI,
            180.0 / std::f64::consts::PI,
        ] {
            let text = real(value);
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), value.to_bits(), "{text}");
            // xs:double lexical space: digits, one '.', exponent 'e' with a sign; no "inf".
            assert!(
                text.chars()
                    .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+')),
                "{text}"
            );
        }
        assert_eq!(real(1.0), "1.0");
        assert_eq!(real(f64::INFINITY), "INF");
        assert_eq!(real(f64::NEG_INFINITY), "-INF");
        assert_eq!(real(f64::NAN), "NaN");
    }

    #[test]
    fn escape_covers_markup_and_line_breaks() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>\n\t"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;&#10;&#9;"
        );
    }

    #[test]
    fn first_difference_reports_line_and_both_texts() {
        assert_eq!(first_difference("a\nb\nc", "a\nx\nc"), (2, "b", "x"));
        assert_eq!(first_difference("a\n", "a\nb\n"), (2, "(end of file)", "b"));
    }
}
