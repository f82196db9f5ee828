//! EN 13201-5 indicators: TESTCASES.md A7 and T4.15, plus closed-form totals.

use roadlux::compliance::{
    self, ArrangementEnergyInput, EnergyInput, LitArea, OperatingProfile, Period,
};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn a7_arrangement() -> ArrangementEnergyInput {
    // 50 W per 30 m, carriageway 7 m (210 m² per luminaire), Ē = 10 lx.
    ArrangementEnergyInput {
        name: "single-sided".into(),
        spacing_m: 30.0,
        luminaires_per_spacing: 1.0,
        poles_per_spacing: 1.0,
        luminaire_power_w: 50.0,
        areas: vec![LitArea {
            name: "carriageway".into(),
            width_m: 7.0,
            eav_lx: 10.0,
        }],
    }
}

#[test]
fn a7_dp_and_de_full_power() {
    let r = compliance::energy(&EnergyInput {
        arrangements: vec![a7_arrangement()],
        profile: OperatingProfile::full_power(4000.0),
    })
    .unwrap();
    let a = &r.arrangements[0];
    assert_eq!(a.area_m2, 210.0);
    // A7: D_P = 50/(10·210) = 0.023810; D_E = 50·4000/210 = 952.38.
    assert!(rel(a.dp, 0.023810) < 2e-5, "{}", a.dp);
    assert!(rel(a.de, 952.38) < 1e-5, "{}", a.de);
    assert!(rel(r.total.dp, 0.023810) < 2e-5);
    assert!(rel(r.total.de, 952.38) < 1e-5);
    assert_eq!(r.assumptions.profile.periods[0].hours, 4000.0);
}

#[test]
fn a7_de_with_dimming_profile_and_standby() {
    // 1500 h @ 50 W + 2500 h @ 25 W + standby 0.5 W for the remaining 4760 h → 666.10 Wh/m².
    let profile = OperatingProfile {
        periods: vec![
            Period {
                hours: 1500.0,
                power_fraction: 1.0,
            },
            Period {
                hours: 2500.0,
                power_fraction: 0.5,
            },
        ],
        standby_power_w: 0.5,
        year_hours: 8760.0,
    };
    let r = compliance::energy(&EnergyInput {
        arrangements: vec![a7_arrangement()],
        profile,
    })
    .unwrap();
    assert_eq!(r.standby_hours, 4760.0);
    let a = &r.arrangements[0];
    assert!((a.annual_energy_wh - 139_880.0).abs() < 1e-9);
    assert!(rel(a.de, 666.10) < 1e-5, "{}", a.de);
    // D_P is independent of the profile.
    assert!(rel(a.dp, 0.023810) < 2e-5);
}

#[test]
fn t4_15_w_per_km_and_poles_per_km() {
    // One 90 W luminaire per 35 m: W/km = 2571.4, poles/km = 28.57.
    let mut a = a7_arrangement();
    a.spacing_m = 35.0;
    a.luminaire_power_w = 90.0;
    let r = compliance::energy(&EnergyInput {
        arrangements: vec![a],
        profile: OperatingProfile::full_power(4000.0),
    })
    .unwrap();
    let x = &r.arrangements[0];
    assert!((x.w_per_km - 2571.4).abs() < 0.05, "{}", x.w_per_km);
    assert!((x.poles_per_km - 28.57).abs() < 0.005, "{}", x.poles_per_km);
    assert!((r.total.w_per_km - 2571.4).abs() < 0.05);
}

#[test]
fn totals_combine_arrangements_per_metre_of_road() {
    // Carriageway: 2 × 100 W per 40 m (opposite), 10 m wide at 20 lx;
    // footway: 1 × 20 W per 20 m, 2 m wide at 5 lx. Per metre of road:
    // P = 200/40 + 20/20 = 6 W/m; Σ Ē·A = 20·10 + 5·2 = 210 lx·m²/m → D_P = 6/210.
    // 4000 h full power: energy 24000 Wh/m·yr over 12 m²/m → D_E = 2000 Wh/m².
    let carriageway = ArrangementEnergyInput {
        name: "opposite".into(),
        spacing_m: 40.0,
        luminaires_per_spacing: 2.0,
        poles_per_spacing: 2.0,
        luminaire_power_w: 100.0,
        areas: vec![LitArea {
            name: "carriageway".into(),
            width_m: 10.0,
            eav_lx: 20.0,
        }],
    };
    let footway = ArrangementEnergyInput {
        name: "footway".into(),
        spacing_m: 20.0,
        luminaires_per_spacing: 1.0,
        poles_per_spacing: 1.0,
        luminaire_power_w: 20.0,
        areas: vec![LitArea {
            name: "footway".into(),
            width_m: 2.0,
            eav_lx: 5.0,
        }],
    };
    let r = compliance::energy(&EnergyInput {
        arrangements: vec![carriageway, footway],
        profile: OperatingProfile::full_power(4000.0),
    })
    .unwrap();
    assert!(rel(r.total.dp, 6.0 / 210.0) < 1e-12);
    assert!(rel(r.total.de, 2000.0) < 1e-12);
    assert!(rel(r.total.w_per_km, 6000.0) < 1e-12);
    assert!(rel(r.total.poles_per_km, 50.0 + 50.0) < 1e-12);
    assert!(rel(r.total.kwh_per_km_year, 24_000.0) < 1e-12);
    assert!(rel(r.arrangements[0].dp, 200.0 / (20.0 * 400.0)) < 1e-12);
}

#[test]
fn bad_energy_input_names_the_fields() {
    let mut a = a7_arrangement();
    a.spacing_m = 0.0;
    a.areas[0].eav_lx = -1.0;
    let profile = OperatingProfile {
        periods: vec![
            Period {
                hours: 6000.0,
                power_fraction: 1.5,
            },
            Period {
                hours: 4000.0,
                power_fraction: 1.0,
            },
        ],
        standby_power_w: 0.5,
        year_hours: 8760.0,
    };
    let e = compliance::energy(&EnergyInput {
        arrangements: vec![a],
        profile,
    })
    .unwrap_err();
    let paths: Vec<&str> = e.problems.iter().map(|p| p.path.as_str()).collect();
    for want in [
        "profile.periods[0].power_fraction",
        "profile.periods",
        "arrangements[0].spacing_m",
        "arrangements[0].areas[0].eav_lx",
    ] {
        assert!(paths.contains(&want), "{want} missing in {paths:?}");
    }
}
