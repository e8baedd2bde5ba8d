//! `modelDescription.xml` (FMI 2.0, co-simulation) for an [`Interface`]: the unit
//! definitions, every variable with its causality, variability, unit and start value, and the
//! model structure (outputs that depend on no input directly: the loop closes through a
//! communication step, so an importer sees no algebraic loop).

use std::fmt::Write;

use super::interface::{Interface, Kind, Start};

/// The FMU's model identifier: its library is `binaries/linux64/boomlab.so`.
pub const MODEL_IDENTIFIER: &str = "boomlab";

/// Text safe in an XML attribute.
fn xml_attr(s: &str) -> String {
    crate::telemetry::xml::xml_escape(s, true)
}

/// A unit's SI base-unit exponents as FMI's `<BaseUnit>` attributes (empty: dimensionless).
fn base_unit(unit: &str) -> &'static str {
    match unit {
        "s" => r#"s="1""#,
        "m" => r#"m="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "m/s2" => r#"m="1" s="-2""#,
        "rad" => r#"rad="1""#,
        "rad/s" => r#"rad="1" s="-1""#,
        "rad/s2" => r#"rad="1" s="-2""#,
        "Pa" => r#"kg="1" m="-1" s="-2""#,
        "N" => r#"kg="1" m="1" s="-2""#,
        "kg" => r#"kg="1""#,
        "Hz" => r#"s="-1""#,
        "N.s/m" => r#"kg="1" s="-1""#,
        _ => "",
    }
}

/// A number as FMI writes a Real start: the shortest form that reads back exactly.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// A GUID for the description: a 128-bit FNV-1a hash of its text, as 8-4-4-4-12 hex digits,
/// so that the same scene gives the same FMU and any change gives another GUID.
pub fn guid_of(text: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// The description's text with `guid` in it.
fn render(iface: &Interface, model_name: &str, description: &str, guid: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" description=\"{}\" generationTool=\"boomlab {}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">",
        xml_attr(model_name),
        xml_attr(description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>"
    );
    s.push_str("  <UnitDefinitions>\n");
    for u in iface.units() {
        let b = base_unit(u);
        if b.is_empty() {
            let _ = writeln!(s, "    <Unit name=\"{}\"/>", xml_attr(u));
        } else {
            let _ = writeln!(
                s,
                "    <Unit name=\"{}\"><BaseUnit {b}/></Unit>",
                xml_attr(u)
            );
        }
    }
    s.push_str("  </UnitDefinitions>\n");
    s.push_str("  <LogCategories>\n    <Category name=\"logStatusError\" description=\"errors\"/>\n    <Category name=\"logStatusWarning\" description=\"warnings\"/>\n    <Category name=\"logAll\" description=\"every call and its outcome\"/>\n  </LogCategories>\n");
    let _ = writeln!(
        s,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(iface.duration_s),
        real(iface.control_period_s)
    );
    s.push_str("  <ModelVariables>\n");
    for (i, v) in iface.vars.iter().enumerate() {
        let (causality, variability, initial) = match v.kind {
            Kind::Output(_) => ("output", "continuous", " initial=\"calculated\""),
            Kind::Input(_) => ("input", "continuous", ""),
            _ => ("parameter", "fixed", " initial=\"exact\""),
        };
        let _ = writeln!(
            s,
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{initial}>",
            i + 1,
            xml_attr(&v.name),
            v.vr,
            xml_attr(&v.description)
        );
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" unit=\"{}\"", xml_attr(v.unit))
        };
        match &v.start {
            Start::None => {
                let _ = writeln!(s, "      <Real{unit}/>");
            }
            Start::Real(x) => {
                let _ = writeln!(s, "      <Real{unit} start=\"{}\"/>", real(*x));
            }
            Start::Integer(n) => {
                let _ = writeln!(s, "      <Integer start=\"{n}\"/>");
            }
            Start::Str(t) => {
                let _ = writeln!(s, "      <String start=\"{}\"/>", xml_attr(t));
            }
        }
        s.push_str("    </ScalarVariable>\n");
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for i in 0..iface.n_outputs {
        let _ = writeln!(s, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1);
    }
    s.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in 0..iface.n_outputs {
        let _ = writeln!(s, "      <Unknown index=\"{}\"/>", i + 1);
    }
    s.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

/// The description and its GUID (the hash of the description without one).
pub fn model_description(
    iface: &Interface,
    model_name: &str,
    description: &str,
) -> (String, String) {
    let guid = guid_of(&render(iface, model_name, description, ""));
    (render(iface, model_name, description, &guid), guid)
}
