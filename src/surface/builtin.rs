//! The CIE standard r-tables R1–R4, C1, C2, W3, W4, embedded in the binary (`tables/*.csv`,
//! provenance in `tables/SOURCES.md`); the service reads no file at run time.

use std::sync::{Arc, OnceLock};

use super::csv::read_csv;
use super::{ClassSystem, Condition, RTable};

struct Spec {
    name: &'static str,
    csv: &'static str,
    /// Standard Q0 of the class, sr⁻¹ (STANDARDS.md §8.2).
    q0: f64,
    condition: Condition,
    system: ClassSystem,
    provenance: &'static str,
}

const ROADRAD: &str = "fglichttechnik/Radiance-RoadLighting-Simulation-Framework @ df005744";

static SPECS: [Spec; 8] = [
    Spec {
        name: "R1",
        csv: include_str!("../../tables/R1.csv"),
        q0: 0.10,
        condition: Condition::Dry,
        system: ClassSystem::R,
        provenance: "tables/R1.csv: RoadRad/src/3rdParty/R1/r1-table.dat",
    },
    Spec {
        name: "R2",
        csv: include_str!("../../tables/R2.csv"),
        q0: 0.07,
        condition: Condition::Dry,
        system: ClassSystem::R,
        provenance: "tables/R2.csv: RoadRad/src/3rdParty/R2/r2-table.dat",
    },
    Spec {
        name: "R3",
        csv: include_str!("../../tables/R3.csv"),
        q0: 0.07,
        condition: Condition::Dry,
        system: ClassSystem::R,
        provenance: "tables/R3.csv: RoadRad/src/3rdParty/R3/r3-table.dat",
    },
    Spec {
        name: "R4",
        csv: include_str!("../../tables/R4.csv"),
        q0: 0.08,
        condition: Condition::Dry,
        system: ClassSystem::R,
        provenance: "tables/R4.csv: RoadRad/src/3rdParty/R4/r4-table.dat",
    },
    Spec {
        name: "C1",
        csv: include_str!("../../tables/C1.csv"),
        q0: 0.10,
        condition: Condition::Dry,
        system: ClassSystem::C,
        provenance: "tables/C1.csv: RoadRad/src/3rdParty/C1/c1-table.dat",
    },
    Spec {
        name: "C2",
        csv: include_str!("../../tables/C2.csv"),
        q0: 0.07,
        condition: Condition::Dry,
        system: ClassSystem::C,
        provenance: "tables/C2.csv: RoadRad/src/3rdParty/C2/c2-table.dat",
    },
    Spec {
        name: "W3",
        csv: include_str!("../../tables/W3.csv"),
        q0: 0.196,
        condition: Condition::Wet,
        system: ClassSystem::W,
        provenance: "tables/W3.csv: RoadRad/src/3rdParty/C2W3/c2w3-table.dat",
    },
    Spec {
        name: "W4",
        csv: include_str!("../../tables/W4.csv"),
        q0: 0.247,
        condition: Condition::Wet,
        system: ClassSystem::W,
        provenance: "tables/W4.csv: RoadRad/src/3rdParty/C2W4/c2w4-table.dat",
    },
];

static NAMES: [&str; 8] = ["R1", "R2", "R3", "R4", "C1", "C2", "W3", "W4"];

fn tables() -> &'static [Arc<RTable>] {
    static T: OnceLock<Vec<Arc<RTable>>> = OnceLock::new();
    T.get_or_init(|| {
        SPECS
            .iter()
            .map(|s| {
                // Embedded at compile time and covered by tests: failing here is a build defect.
                let mut t =
                    read_csv(s.csv).unwrap_or_else(|e| panic!("tables/{}.csv: {e}", s.name));
                t.name = s.name.to_string();
                t.q0_nominal = Some(s.q0);
                t.condition = s.condition;
                t.class_system = Some(s.system);
                t.provenance =
                    format!("{} ({ROADRAD}), copied from ../shared/tables", s.provenance);
                Arc::new(t)
            })
            .collect()
    })
}

/// A built-in CIE table by name, case-insensitive: `R1`–`R4`, `C1`, `C2`, `W3`, `W4`
/// (also `CIE R3`, and RoadRad's `C2W3` / `C2W4` for the wet tables). Tables are at their class
/// standard Q0 (`q0_nominal`); use [`RTable::scaled_to_q0`] for a measured Q0.
pub fn builtin(name: &str) -> Option<Arc<RTable>> {
    let n = name.trim().to_ascii_uppercase();
    let n = n.strip_prefix("CIE ").map(str::trim).unwrap_or(&n);
    let n = match n {
        "C2W3" => "W3",
        "C2W4" => "W4",
        other => other,
    };
    let i = NAMES.iter().position(|&k| k == n)?;
    Some(tables()[i].clone())
}

/// Names of the built-in tables, in the order R1 R2 R3 R4 C1 C2 W3 W4.
pub fn builtin_names() -> &'static [&'static str] {
    &NAMES
}
