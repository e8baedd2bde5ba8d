//! The FMU's variables: the lockstep observation as outputs, the valve commands as inputs, and
//! the parameters (the seed, a string of `--set` overrides, an output folder, and a chosen set
//! of scene keys a user would sweep), each with its value reference, unit and start value.
//! The exporter writes `modelDescription.xml` from this and the FMU's library builds the same
//! list when it is instantiated, so the two agree by construction.

use crate::model::MachineModel;
use crate::scene::Scene;
use crate::sim::observe::ObsGroup;
use crate::sim::Sim;

/// What a variable is.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// The observation's value at this index (causality output).
    Output(usize),
    /// The valve command at this index (causality input, start 0).
    Input(usize),
    /// The scene's seed (Integer parameter).
    Seed,
    /// `--set` overrides, `KEY=VALUE` separated by `;` or line breaks (String parameter).
    Sets,
    /// A folder for `telemetry.csv`, `sensors.csv` and `summary.json` (String parameter; empty:
    /// none).
    Out,
    /// A scene key, set as `--set KEY=VALUE` (Real parameter).
    SceneKey(String),
}

/// A variable's start value.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// None (outputs: calculated).
    None,
    /// A Real's.
    Real(f64),
    /// An Integer's.
    Integer(i64),
    /// A String's.
    Str(String),
}

/// One FMI variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name (the telemetry column's, or the scene key's).
    pub name: String,
    /// Its value reference.
    pub vr: u32,
    /// What it is.
    pub kind: Kind,
    /// Its unit (FMI unit name), empty for Integer and String variables.
    pub unit: &'static str,
    /// Its start value.
    pub start: Start,
    /// What it is, in words.
    pub description: String,
}

impl Variable {
    /// `Real`, `Integer` or `String`.
    pub fn type_name(&self) -> &'static str {
        match self.kind {
            Kind::Seed => "Integer",
            Kind::Sets | Kind::Out => "String",
            _ => "Real",
        }
    }
}

/// The scene keys the FMU offers as Real parameters (where the scene has them), with units and
/// meanings; `<joint>` stands for each actuated joint.
pub const SCENE_PARAMETERS: &[(&str, &str, &str)] = &[
    (
        "hydraulics.supply_pressure_pa",
        "Pa",
        "Constant supply pressure",
    ),
    (
        "hydraulics.tank_pressure_pa",
        "Pa",
        "Tank (return) pressure",
    ),
    ("hydraulics.bulk_modulus_pa", "Pa", "Oil bulk modulus"),
    ("links.payload.mass_kg", "kg", "The payload link's mass"),
    (
        "estimation.gma_gamma",
        "1",
        "The GMA filter's gamma on the fed-back acceleration (eq. 19)",
    ),
    (
        "actuators.<joint>.cylinder.valve.overlap",
        "1",
        "Valve spool lap, a fraction of the stroke (> 0 overlapped)",
    ),
    (
        "actuators.<joint>.cylinder.valve.bandwidth_hz",
        "Hz",
        "Valve spool bandwidth",
    ),
    (
        "actuators.<joint>.cylinder.friction.viscous_n_s_m",
        "N.s/m",
        "Cylinder viscous friction",
    ),
];

/// The FMU's variables for one simulation, in value-reference order: outputs, inputs,
/// parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    /// Every variable; `vars[i].vr == i`.
    pub vars: Vec<Variable>,
    /// The observation's length (the outputs are `vars[..n_outputs]`).
    pub n_outputs: usize,
    /// The valve commands' count (the inputs follow the outputs).
    pub n_inputs: usize,
    /// The control period (s): every communication step is a whole number of them.
    pub control_period_s: f64,
    /// The scene's duration (s).
    pub duration_s: f64,
}

/// A dotted key's value in the scene as serialised, if it is a number.
fn scene_number(scene: &toml::Value, key: &str) -> Option<f64> {
    let mut v = scene;
    for part in key.split('.') {
        v = v.get(part)?;
    }
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// A URDF link's mass (kg), read from the URDF the model was loaded from.
fn urdf_link_mass(urdf_text: &str, link: &str) -> Option<f64> {
    let robot = urdf_rs::read_from_string(urdf_text).ok()?;
    robot
        .links
        .iter()
        .find(|l| l.name == link)
        .map(|l| l.inertial.mass.value)
}

impl Interface {
    /// The variables of `sim` (built from `scene` and `model`); `urdf_text` is the machine's
    /// URDF, for the start of a link mass the scene leaves to it.
    pub fn of(sim: &Sim, scene: &Scene, model: &MachineModel, urdf_text: Option<&str>) -> Self {
        let layout = sim.observation_layout();
        let mut vars = Vec::new();
        let group_of = |i: usize| {
            layout
                .groups
                .iter()
                .find(|(_, a, n)| i >= *a && i < a + n)
                .map_or(ObsGroup::Time, |g| g.0)
        };
        for (i, (name, unit)) in layout.names.iter().zip(&layout.units).enumerate() {
            vars.push(Variable {
                name: name.clone(),
                vr: 0,
                kind: Kind::Output(i),
                unit,
                start: Start::None,
                description: format!("observation, {}", group_of(i).name()),
            });
        }
        let n_outputs = vars.len();
        let commands = sim.command_names();
        for (j, name) in commands.iter().enumerate() {
            vars.push(Variable {
                name: name.clone(),
                vr: 0,
                kind: Kind::Input(j),
                unit: "1",
                start: Start::Real(0.0),
                description: "valve command, ±1 (held over each communication step)".into(),
            });
        }
        vars.push(Variable {
            name: "seed".into(),
            vr: 0,
            kind: Kind::Seed,
            unit: "",
            start: Start::Integer(scene.seed as i64),
            description: "the scene's seed (sensor noise, imperfections)".into(),
        });
        vars.push(Variable {
            name: "sets".into(),
            vr: 0,
            kind: Kind::Sets,
            unit: "",
            start: Start::Str(String::new()),
            description:
                "scene overrides as --set takes them, KEY=VALUE separated by ; or line breaks"
                    .into(),
        });
        vars.push(Variable {
            name: "out".into(),
            vr: 0,
            kind: Kind::Out,
            unit: "",
            start: Start::Str(String::new()),
            description: "a folder for telemetry.csv, sensors.csv and summary.json (empty: none)"
                .into(),
        });
        let empty = || toml::Value::Table(Default::default());
        let value = toml::Value::try_from(scene).unwrap_or_else(|_| empty());
        let default_actuator = toml::Value::try_from(crate::scene::ActuatorScene::default())
            .unwrap_or_else(|_| empty());
        let actuated: Vec<String> = model
            .joints
            .iter()
            .filter(|j| commands.iter().any(|c| c == &format!("{}_u", j.name)))
            .map(|j| j.name.clone())
            .collect();
        for (key, unit, what) in SCENE_PARAMETERS {
            let keys: Vec<String> = if key.contains("<joint>") {
                actuated.iter().map(|j| key.replace("<joint>", j)).collect()
            } else {
                vec![key.to_string()]
            };
            for k in keys {
                let start = scene_number(&value, &k)
                    .or_else(|| {
                        // A joint the scene's [actuators] leaves out has the defaults.
                        let rest = key.strip_prefix("actuators.<joint>.")?;
                        scene_number(&default_actuator, rest)
                    })
                    .or_else(|| {
                        let link = k.strip_prefix("links.")?.strip_suffix(".mass_kg")?;
                        urdf_link_mass(urdf_text?, link)
                    });
                if let Some(s) = start {
                    vars.push(Variable {
                        name: k.clone(),
                        vr: 0,
                        kind: Kind::SceneKey(k),
                        unit,
                        start: Start::Real(s),
                        description: (*what).into(),
                    });
                }
            }
        }
        for (i, v) in vars.iter_mut().enumerate() {
            v.vr = i as u32;
        }
        Interface {
            vars,
            n_outputs,
            n_inputs: commands.len(),
            control_period_s: 1.0 / scene.rates.control_hz,
            duration_s: scene.duration_s,
        }
    }

    /// The variable with value reference `vr`.
    pub fn var(&self, vr: u32) -> Option<&Variable> {
        self.vars.get(vr as usize)
    }

    /// Every unit the variables use, each once, in first-use order.
    pub fn units(&self) -> Vec<&'static str> {
        let mut u: Vec<&'static str> = Vec::new();
        for v in &self.vars {
            if !v.unit.is_empty() && !u.contains(&v.unit) {
                u.push(v.unit);
            }
        }
        u
    }
}
