//! The IEEE 34-bus feeder read from its OpenDSS model (data/ieee34/opendss_34bus, Mod2 with the
//! published taps forced) against the original IEEE PES data keyed independently as CSV
//! (data/ieee34/ieee34_csv_sdpf): segment lengths, line impedances and susceptances, loads,
//! capacitors, the XFM-1 transformer and the regulator taps.

use std::collections::HashMap;
use std::path::Path;
use t2grid::plant::feeder::{Connection, FeederData, LoadModel};

const FT: f64 = 0.3048;
const MILE: f64 = 1609.344;

fn feeder() -> FeederData {
    FeederData::load(Path::new("data/ieee34/opendss_34bus/Run_IEEE34Mod2.dss")).unwrap()
}

fn csv(name: &str) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(Path::new("data/ieee34/ieee34_csv_sdpf").join(name)).unwrap();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<String> = lines.next().unwrap().split(',').map(|s| s.trim().to_string()).collect();
    lines.map(|l| head.iter().cloned().zip(l.split(',').map(|s| s.trim().to_string())).collect()).collect()
}

fn f(row: &HashMap<String, String>, k: &str) -> f64 {
    row[k].parse().unwrap_or_else(|_| panic!("{k} in {row:?}"))
}

#[test]
fn every_ieee_segment_has_its_length_and_impedance() {
    let feeder = feeder();
    let configs: HashMap<String, HashMap<String, String>> =
        csv("line_configurations.csv").into_iter().map(|r| (r["config"].clone(), r)).collect();
    let mut checked = 0;
    for seg in csv("line_segments.csv") {
        // The CSV names the regulators' output buses 815 and 853, OpenDSS 814r and 852r.
        let alias = |x: &str| match x {
            "815" => "814r".to_string(),
            "853" => "852r".to_string(),
            _ => x.to_lowercase(),
        };
        let (a, b) = (alias(&seg["bus1"]), alias(&seg["bus2"]));
        let Some(config) = configs.get(&seg["config"]) else { continue }; // regulators, XFM-1, switches
                                                                          // Mod2 splits a segment with distributed load at bus midB.
        let mid = format!("mid{b}");
        let parts: Vec<_> = feeder
            .lines
            .iter()
            .filter(|l| {
                let (x, y) = (&l.from.bus, &l.to.bus);
                (x == &a && (y == &b || y == &mid)) || (x == &mid && y == &b)
            })
            .collect();
        assert!(!parts.is_empty(), "segment {a}-{b} not in the model");
        let length: f64 = parts.iter().map(|l| l.length_m).sum();
        assert!((length - f(&seg, "length") * FT).abs() < 1e-6, "{a}-{b}: {length} m");
        // Phase a (or the single phase) self impedance and susceptance, per mile.
        let l = parts[0];
        let w = 2.0 * std::f64::consts::PI * 60.0;
        let (r, x, bsh) = (l.r_ohm_per_m[0][0] * MILE, l.x_ohm_per_m[0][0] * MILE, w * l.c_f_per_m[0][0] * MILE * 1e6);
        let single = l.r_ohm_per_m.len() == 1;
        let key = |k3: &str| {
            // Single-phase lines: the CSV keys their one conductor by the phase it is on.
            if single {
                let p = ["a", "b", "c"][l.from.phases[0] as usize - 1];
                let k = k3.replace("aa", &format!("{p}{p}"));
                if config.get(&k).is_some_and(|v| v != "0.0000") {
                    return k;
                }
            }
            k3.to_string()
        };
        assert!((r - f(config, &key("raa"))).abs() < 2e-4, "{a}-{b} r {r}");
        assert!((x - f(config, &key("xaa"))).abs() < 2e-4, "{a}-{b} x {x}");
        assert!((bsh - f(config, &key("baa"))).abs() < 2e-3, "{a}-{b} b {bsh}");
        if !single {
            assert!((l.r_ohm_per_m[0][1] * MILE - f(config, "rab")).abs() < 2e-4, "{a}-{b} rab");
            assert!((l.x_ohm_per_m[1][2] * MILE - f(config, "xbc")).abs() < 2e-4, "{a}-{b} xbc");
        }
        checked += 1;
    }
    assert_eq!(checked, 32, "every segment with a line configuration");
}

#[test]
fn loads_capacitors_transformer_and_taps_are_the_ieee_data() {
    let feeder = feeder();
    let total = |rows: Vec<HashMap<String, String>>, k: &str| -> f64 {
        rows.iter().map(|r| (1..=3).map(|p| f(r, &format!("{k}_ph{p}"))).sum::<f64>()).sum()
    };
    let ieee_kw = total(csv("spot_loads.csv"), "kw") + total(csv("distributed_loads.csv"), "kw");
    let ieee_kvar = total(csv("spot_loads.csv"), "kvar") + total(csv("distributed_loads.csv"), "kvar");
    let kw: f64 = feeder.loads.iter().map(|l| l.kw).sum();
    let kvar: f64 = feeder.loads.iter().map(|l| l.kvar).sum();
    assert!((kw - ieee_kw).abs() < 1e-9 && (kvar - ieee_kvar).abs() < 1e-9, "{kw} {kvar} vs {ieee_kw} {ieee_kvar}");
    let s890 = feeder.loads.iter().find(|l| l.name == "s890").unwrap();
    assert_eq!(
        (s890.connection, s890.model, s890.kw, s890.kvar),
        (Connection::Delta, LoadModel::ConstantI, 450.0, 225.0)
    );
    for c in csv("capacitors.csv") {
        let cap = feeder.capacitors.iter().find(|x| x.terminal.bus == c["bus"]).unwrap();
        assert_eq!(cap.kvar, 3.0 * f(&c, "kvar_ph1"));
    }
    let x = &csv("transformers.csv")[0];
    let xfm = feeder.transformers.iter().find(|t| t.name == "xfm1").unwrap();
    assert_eq!((xfm.kva, xfm.windings[0].2, xfm.windings[1].2), (f(x, "kva"), f(x, "kv_high"), f(x, "kv_low")));
    assert!(
        ((xfm.r_pct[0] + xfm.r_pct[1]) / 100.0 - f(x, "rpu")).abs() < 1e-12
            && (xfm.x_pct / 100.0 - f(x, "xpu")).abs() < 1e-12
    );
    for reg in csv("regulators.csv").into_iter().filter(|r| r["config"] != "reg0") {
        for (p, phase) in ["a", "b", "c"].iter().enumerate() {
            let name = format!("{}{phase}", reg["config"]);
            let t = feeder.transformers.iter().find(|t| t.name == name).unwrap();
            let tap = 1.0 + 0.00625 * f(&reg, &format!("tap_{}", p + 1));
            assert!((t.windings[1].3 - tap).abs() < 1e-12, "{name} tap {} vs {tap}", t.windings[1].3);
        }
    }
    let creg1a = feeder.regulators.iter().find(|r| r.name == "creg1a").unwrap();
    assert_eq!((creg1a.vreg_v, creg1a.band_v, creg1a.pt_ratio, creg1a.ct_primary_a), (122.0, 2.0, 120.0, 100.0));
    assert_eq!((creg1a.r_v, creg1a.x_v, creg1a.delay_s), (2.7, 1.6, 15.0));
    let creg2a = feeder.regulators.iter().find(|r| r.name == "creg2a").unwrap();
    assert_eq!((creg2a.vreg_v, creg2a.r_v, creg2a.x_v, creg2a.delay_s), (124.0, 2.5, 1.5, 30.0));
    assert_eq!(feeder.source, (69.0, 1.05, 30.0, 200000.0));
}

#[test]
fn a_malformed_script_names_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.dss");
    std::fs::write(&p, "New object=circuit.x basekv=69\nNew Line.L1 Bus1=a Bus2=b LineCode=999 Length=1 units=kft\n")
        .unwrap();
    let e = FeederData::load(&p).unwrap_err().to_string();
    assert!(e.contains("bad.dss:2") && e.contains("linecode 999 is not defined"), "{e}");
    std::fs::write(&p, "New Line.L1 Bus1=a Length=(1 2\n").unwrap();
    let e = FeederData::load(&p).unwrap_err().to_string();
    assert!(e.contains("bad.dss:1") && e.contains("unclosed"), "{e}");
}
