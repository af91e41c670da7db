//! The `t2grid` binary, run as a user runs it, in temporary directories.

use std::path::Path;
use std::process::{Command, Output};

fn t2grid(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_t2grid")).args(args).output().expect("run t2grid")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn flc_eval_prints_outputs_and_firing_intervals() {
    let o = t2grid(&["flc", "eval", "params/controllers/ch3_rt_it2flc.yaml", "--e", "0.3", "--de", "-0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let value = |name: &str| -> f64 {
        let line = text.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("no {name} in\n{text}"));
        line.split('=').nth(1).unwrap().trim().parse().unwrap()
    };
    let (y, yl, yr) = (value("y  ="), value("yl ="), value("yr ="));
    assert!(yl < y && y < yr && ((yl + yr) / 2.0 - y).abs() < 1e-8, "{text}");
    assert!(text.contains("PS    ZR    -> PS"), "{text}");
    assert!(text.contains("--all shows them"), "{text}");
}

#[test]
fn flc_surface_writes_the_csv_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let o = t2grid(&[
        "flc",
        "surface",
        "params/controllers/ch4_it2flc.yaml",
        "--grid",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "e,de,y,yl,yr");
    assert_eq!(lines.len(), 26);
    let row: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!((row[0], row[1]), (-1.0, -1.0));
    assert!(row[3] <= row[2] && row[2] <= row[4]);
}

#[test]
fn flc_plot_writes_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let o = t2grid(&[
        "flc",
        "plot",
        "params/controllers/ch3_rt_t1flc.yaml",
        "params/controllers/ch3_rt_it2flc.yaml",
        "--grid",
        "11",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for png in ["membership_functions.png", "control_surfaces.png"] {
        let bytes = std::fs::read(dir.path().join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
        assert!(bytes.len() > 10_000, "{png} is nearly empty");
    }
    assert!(stdout(&o).contains("roughness"));
}

#[test]
fn bad_input_exits_2_and_names_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    let text = std::fs::read_to_string("params/controllers/ch3_rt_it2flc.yaml")
        .unwrap()
        .replace("ku: 51.0", "ku: 51.0\n    kx: 2.0");
    std::fs::write(&bad, text).unwrap();
    let o = t2grid(&["flc", "eval", bad.to_str().unwrap(), "--e", "0", "--de", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("bad.yaml") && err.contains("`kx`") && err.contains("unknown parameter"), "{err}");

    let o = t2grid(&["flc", "eval", "params/controllers/ch3_rt_pi.yaml", "--e", "0", "--de", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("controller_type is pi"), "{}", stderr(&o));

    let o = t2grid(&["flc", "eval", "no/such/file.yaml", "--e", "0", "--de", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no/such/file.yaml") && stderr(&o).contains("cannot be read"), "{}", stderr(&o));
    assert!(!Path::new("no").exists());
}

#[test]
fn sim_writes_a_trace_and_metrics_and_compare_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let (out, bag) = (dir.path().join("run"), dir.path().join("bag"));
    let args = [
        "sim",
        "ch3_three_phase_fault",
        "--controller",
        "pi",
        "--out",
        out.to_str().unwrap(),
        "--bag",
        bag.to_str().unwrap(),
    ];
    let o = t2grid(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(bag.join("metadata.yaml").exists() && bag.join("bag_0.mcap").exists());
    let again = t2grid(&args);
    assert_eq!(again.status.code(), Some(2), "an existing bag is never overwritten");
    assert!(stderr(&again).contains("exists already"), "{}", stderr(&again));
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(csv.starts_with("t_s,stator_voltage_pu"));
    assert!(csv.lines().count() > 5000, "3 s at 0.5 ms");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let v = metrics["voltage_during_fault_pu"].as_f64().unwrap();
    assert!(v < 0.2, "a terminal fault collapses the voltage: {v}");

    let cmp = dir.path().join("cmp");
    let o = t2grid(&["compare", "ch3_three_phase_fault", "--no-bag", "--out", cmp.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    for row in ["pi ", "t1 ", "it2 "] {
        assert!(table.lines().any(|l| l.starts_with(row)), "no {row} row in\n{table}");
    }
    assert!(table.contains("0.150"), "the thesis's type-2 voltage beside ours:\n{table}");
    assert!(cmp.join("responses.png").exists() && cmp.join("comparison.json").exists());
}

#[test]
fn unknown_scenarios_and_bad_scenario_files_are_named() {
    let o = t2grid(&["sim", "ch9_nothing"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("ch9_nothing")
            && e.contains("known scenarios: battery_island_islanding")
            && e.contains("ch3_load_loss, ch3_remote_sag, ch3_slg_fault, ch3_three_phase_fault"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(
        &bad,
        "name: bad\nsystem: smib\nduration_s: 1\nevents:\n  - {at_s: 0.5, fault: fault_3ph, on: true, extra: 1}\n",
    )
    .unwrap();
    let o = t2grid(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.yaml"), "{}", stderr(&o));
    std::fs::write(
        &bad,
        "name: bad\nsystem: smib\nduration_s: 1\nevents:\n  - {at_s: 0.5, fault: fault_xyz, on: true}\n",
    )
    .unwrap();
    let o = t2grid(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no fault named `fault_xyz`") && stderr(&o).contains("t = 0.5"), "{}", stderr(&o));
    // Inputs that would hang the YAML parser or a read: a device, nesting 100 000 deep.
    let o = t2grid(&["sim", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/dev/zero: is not a regular file"), "{}", stderr(&o));
    let o = t2grid(&["sim", "ch3_three_phase_fault", "--controller-file", "/dev/zero", "--no-bag"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    let nested =
        format!("name: deep\nsystem: smib\nduration_s: 1\nevents: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    std::fs::write(&bad, nested).unwrap();
    let o = t2grid(&["sim", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nests collections deeper than 64 levels (line 4)"), "{}", stderr(&o));
}

#[test]
fn a_run_outside_its_physical_envelope_warns_and_fails_under_strict() {
    let dir = tempfile::tempdir().unwrap();
    // A DC link capacitor of 1 uF: the link collapses at once and the crowbar holds.
    let weak = dir.path().join("weak.yaml");
    std::fs::write(
        &weak,
        "name: weak\nsystem: smib\nduration_s: 1.0\nsystem_params: {dc_link: {c_f: 1.0e-6}}\nevents: []\n",
    )
    .unwrap();
    let out = dir.path().join("weak");
    let o = t2grid(&["sim", weak.to_str().unwrap(), "--no-bag", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("WARNING: the DC link (dc_link_pu) was below half its nominal"), "{}", stdout(&o));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["warnings"].as_array().map(Vec::len), Some(2), "{metrics}");
    let o = t2grid(&["sim", weak.to_str().unwrap(), "--no-bag", "--out", out.to_str().unwrap(), "--strict"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--strict: the run left its physical envelope"), "{}", stderr(&o));
    assert!(out.join("trace.csv").exists());
    // A gain that saturates the controller: its commands sit at their limits.
    let ku = dir.path().join("ku.yaml");
    let text =
        std::fs::read_to_string("params/controllers/ch3_rt_it2flc.yaml").unwrap().replace("ku: 51.0", "ku: 1.0e6");
    std::fs::write(&ku, text).unwrap();
    let o = t2grid(&[
        "sim",
        "ch3_three_phase_fault",
        "--controller-file",
        ku.to_str().unwrap(),
        "--no-bag",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stdout(&o).contains("command_d_pu sat at its extremes"), "{}", stdout(&o));
    // The thesis's own run has none.
    let o = t2grid(&["sim", "ch3_three_phase_fault", "--no-bag", "--out", out.to_str().unwrap(), "--strict"]);
    assert!(o.status.success() && !stdout(&o).contains("WARNING"), "{}", stdout(&o));
}

/// Every number argument at its extremes: refused with exit status 2 before any node joins a
/// domain, never a panic, the value in short form (`1e300`, not three hundred digits).
#[test]
fn extreme_numbers_on_the_command_line_are_refused_in_short_form() {
    let cases: &[&[&str]] = &[
        &["bag", "replay", "no_bag", "--rate", "1e-300"],
        &["bag", "replay", "no_bag", "--rate", "1e300"],
        &["bag", "replay", "no_bag", "--rate", "nan"],
        &["bag", "replay", "no_bag", "--discovery-s", "1e300"],
        &["bag", "replay", "no_bag", "--discovery-s=-1"],
        &["run", "ch3_three_phase_fault", "--no-bag", "--realtime", "1e-400"],
        &["run", "ch3_three_phase_fault", "--no-bag", "--realtime=-1e300"],
        &["run", "ch3_three_phase_fault", "--no-bag", "--realtime", "nan"],
        &["node", "plant", "--realtime", "inf"],
        &["node", "controller", "ch3_three_phase_fault", "--control-period-s", "1e300"],
        &["node", "controller", "ch3_three_phase_fault", "--control-period-s", "0"],
        &["compare", "ch3_three_phase_fault", "--no-bag", "--jobs", "1e300"],
        &["flc", "eval", "params/controllers/ch3_rt_it2flc.yaml", "--e", "nan", "--de", "0"],
        &["flc", "surface", "params/controllers/ch3_rt_it2flc.yaml", "--grid", "1e300", "--out", "s.csv"],
        &["tune", "params/tune/ch3_it2_fault.yaml", "--generations", "1e300"],
    ];
    for args in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_t2grid"))
            .args(*args)
            .env("ROS_DOMAIN_ID", "85")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        let longest_digits = e.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
        assert!(longest_digits < 20, "{args:?}: {e}");
        assert!(!e.contains("waiting for") && !e.contains("serving"), "{args:?} started a node: {e}");
    }
}

#[test]
fn reproduce_ch3_writes_a_report_for_every_scenario_the_same_for_any_number_of_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |jobs: &str| {
        let out = dir.path().join(format!("jobs{jobs}"));
        let o = t2grid(&["reproduce", "ch3", "--no-bag", "--jobs", jobs, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        (out, stdout(&o))
    };
    let (one, printed_one) = run("1");
    let (three, printed_three) = run("3");
    let report = std::fs::read_to_string(one.join("report.md")).unwrap();
    for s in ["ch3_three_phase_fault", "ch3_slg_fault", "ch3_wind_step", "ch3_remote_sag", "ch3_load_loss"] {
        assert!(report.contains(s), "{s} missing from the report");
        assert!(one.join(s).join("responses.png").exists(), "{s} plots");
        for entry in std::fs::read_dir(one.join(s)).unwrap() {
            let name = entry.unwrap().file_name();
            let (a, b) = (std::fs::read(one.join(s).join(&name)).unwrap(), std::fs::read(three.join(s).join(&name)));
            assert!(b.is_ok_and(|b| a == b), "{s}/{name:?} differs between one job and three");
        }
    }
    let same = |text: &str, out: &Path| text.replace(out.to_str().unwrap(), "OUT");
    assert_eq!(same(&printed_one, &one), same(&printed_three, &three));
    assert_eq!(
        std::fs::read_to_string(three.join("report.md")).unwrap().replace("jobs3", "jobs1"),
        report,
        "report.md"
    );
    let zero = t2grid(&["compare", "ch3_three_phase_fault", "--no-bag", "--jobs", "0"]);
    assert_eq!(zero.status.code(), Some(2));
    assert!(stderr(&zero).contains("--jobs 0"), "{}", stderr(&zero));
}

#[test]
fn a_system_file_with_a_control_period_below_the_step_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("params/systems")).unwrap();
    std::fs::create_dir_all(dir.path().join("params/scenarios")).unwrap();
    let smib = std::fs::read_to_string("params/systems/smib.yaml")
        .unwrap()
        .replace("control_period_s: 100.0e-6", "control_period_s: 20.0e-6");
    std::fs::write(dir.path().join("params/systems/smib.yaml"), smib).unwrap();
    std::fs::copy(
        "params/scenarios/ch3_three_phase_fault.yaml",
        dir.path().join("params/scenarios/ch3_three_phase_fault.yaml"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["sim", "ch3_three_phase_fault"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("control_period_s") && e.contains("at least half of step_s"), "{e}");
}

#[test]
fn run_over_ros2_writes_the_same_trace_as_sim() {
    let dir = tempfile::tempdir().unwrap();
    let (ros_out, sim_out) = (dir.path().join("ros"), dir.path().join("sim"));
    let o = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["run", "ch3_three_phase_fault", "--controller", "pi", "--no-bag", "--out", ros_out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "93")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("over ROS 2 lockstep"));
    let o =
        t2grid(&["sim", "ch3_three_phase_fault", "--controller", "pi", "--no-bag", "--out", sim_out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (std::fs::read(ros_out.join("trace.csv")).unwrap(), std::fs::read(sim_out.join("trace.csv")).unwrap());
    assert!(a == b, "the ROS 2 lockstep trace differs from the in-process one");
}

#[test]
fn scenario_plant_and_controller_nodes_in_three_processes_write_the_same_trace_as_sim() {
    let dir = tempfile::tempdir().unwrap();
    let (ros_out, sim_out) = (dir.path().join("ros"), dir.path().join("sim"));
    let env = [("ROS_DOMAIN_ID", "94"), ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")];
    let node = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_t2grid"))
            .arg("node")
            .args(args)
            .envs(env)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut controller = node(&["controller", "ch3_three_phase_fault", "--controller", "it2"]);
    // The plant is told nothing: it gets its scenario from /scenario over DDS.
    let plant = node(&["plant", "--out", ros_out.to_str().unwrap()]);
    let scenario = node(&["scenario", "ch3_three_phase_fault"]);
    let (plant, scenario) = (plant.wait_with_output().unwrap(), scenario.wait_with_output().unwrap());
    controller.kill().unwrap();
    controller.wait().unwrap();
    assert!(plant.status.success(), "{}", stderr(&plant));
    assert!(scenario.status.success(), "/scenario ends with the run: {}", stderr(&scenario));
    let o = t2grid(&[
        "sim",
        "ch3_three_phase_fault",
        "--controller",
        "it2",
        "--no-bag",
        "--out",
        sim_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (std::fs::read(ros_out.join("trace.csv")).unwrap(), std::fs::read(sim_out.join("trace.csv")).unwrap());
    assert!(a == b, "the three-process ROS 2 trace differs from the in-process one");
}

/// Start `t2grid node controller` on `domain`, to be killed by the test.
fn controller_process(domain: &str) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["node", "controller", "ch3_three_phase_fault", "--controller", "it2"])
        .env("ROS_DOMAIN_ID", domain)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// The plant node on `domain` with `-p` settings, its controller SIGKILLed after `kill_after`.
fn plant_losing_its_controller(domain: &str, params: &[&str], out: &std::path::Path) -> Output {
    let mut controller = controller_process(domain);
    let mut args = vec!["node", "plant", "ch3_three_phase_fault", "--out", out.to_str().unwrap()];
    for p in params {
        args.extend(["-p", p]);
    }
    let plant = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(&args)
        .env("ROS_DOMAIN_ID", domain)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Kill once the run is under way: the trace shows samples past the start-up.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    controller.kill().unwrap();
    controller.wait().unwrap();
    plant.wait_with_output().unwrap()
}

fn events(out: &std::path::Path) -> String {
    std::fs::read_to_string(out.join("events.csv")).unwrap()
}

#[test]
fn a_killed_controller_triggers_the_configured_fallback_and_the_record_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("zero");
    let o = plant_losing_its_controller("97", &["lockstep.fallback:=zero", "lockstep.timeout_s:=0.3"], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let ev = events(&out);
    let line = ev.lines().find(|l| l.contains("controller lost")).unwrap_or_else(|| panic!("no fallback event: {ev}"));
    assert!(line.contains("fallback zero") && line.contains("within 300ms"), "{line}");
    let t_lost: f64 = line.split(',').next().unwrap().parse().unwrap();
    // Lost after the controller answered samples (how many depends on the machine's load).
    assert!(t_lost > 0.002 && t_lost < 3.0, "{line}");
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (d, q) = (col("command_d_pu"), col("command_q_pu"));
    let after: Vec<&str> = trace
        .lines()
        .skip(1)
        .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() > t_lost + 1e-3)
        .collect();
    assert!(
        after.len() > 10
            && after.iter().all(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                v[d] == 0.0 && v[q] == 0.0
            })
    );

    let out = dir.path().join("trip");
    let o = plant_losing_its_controller("98", &["lockstep.fallback:=trip", "lockstep.timeout_s:=0.3"], &out);
    assert_eq!(o.status.code(), Some(1), "a trip ends the run with an error");
    assert!(stderr(&o).contains("tripped at t ="), "{}", stderr(&o));
    let ev = events(&out);
    assert!(ev.contains("run ended: tripped at t ="), "{ev}");
    let rows = std::fs::read_to_string(out.join("trace.csv")).unwrap().lines().count();
    assert!(rows > 20 && rows < 6001, "what was recorded before the trip is kept: {rows} rows");
}

#[test]
fn ctrl_c_stops_a_run_cleanly_with_its_record_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["run", "ch3_three_phase_fault", "--realtime", "0.5", "--no-bag", "--out", out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "99")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill").args(["-INT", &run.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let o = run.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "interrupted, not finished: {}", stderr(&o));
    assert!(stderr(&o).contains("stopped by a signal"), "{}", stderr(&o));
    let ev = events(&out);
    assert!(ev.contains("run stopped by a signal at"), "{ev}");
    let rows = std::fs::read_to_string(out.join("trace.csv")).unwrap().lines().count();
    assert!(rows > 10 && rows < 6001, "{rows} rows");
    assert!(stdout(&o).contains("loop delay p50"), "{}", stdout(&o));
}

#[test]
fn sigterm_during_sim_closes_the_bag_properly() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("long.yaml");
    std::fs::write(&scenario, "name: long\ndescription: steady\nsystem: smib\nduration_s: 500\nevents: []\n").unwrap();
    let bag = dir.path().join("bag");
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["sim", scenario.to_str().unwrap(), "--bag", bag.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(Command::new("kill").args(["-TERM", &run.id().to_string()]).status().unwrap().success());
    let o = run.wait_with_output().unwrap();
    assert!(stderr(&o).contains("stopped by a signal"), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(130), "the same status as `t2grid run` stopped by a signal");
    assert!(bag.join("metadata.yaml").exists(), "metadata.yaml written on SIGTERM");
    let info = t2grid(&["bag", "info", bag.to_str().unwrap()]);
    let text = stdout(&info);
    assert!(info.status.success() && !text.contains("not closed") && text.contains("/dfig/state"), "{text}");
    assert!(std::fs::read_to_string(out.join("events.csv")).unwrap().contains("run stopped by a signal"));
}

/// `t2grid sim ieee34_steady --buses-csv`: the EMT steady state of the feeder alone, published
/// taps held, against OpenDSS's solution of the same model (data/ieee34/golden), every bus
/// phase within 2e-3 pu and 0.2 degrees.
#[test]
fn ieee34_steady_buses_csv_matches_opendss() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("buses.csv");
    let out = dir.path().join("out");
    let o = t2grid(&[
        "sim",
        "ieee34_steady",
        "--buses-csv",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-bag",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("substation input 2042"), "{}", stdout(&o));
    let read = |p: &Path| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(p).unwrap();
        text.lines().map(|l| l.split(',').map(String::from).collect()).collect()
    };
    let ours = read(&csv);
    let golden = read(Path::new("data/ieee34/golden/opendss_ieee34Mod2_forced_taps_voltages.csv"));
    assert_eq!(ours[0], golden[0], "columns");
    let a800: f64 = golden.iter().find(|r| r[0] == "800" && r[1] == "1").unwrap()[3].parse().unwrap();
    let mut errors: Vec<(f64, f64, String)> = Vec::new();
    for g in &golden[1..] {
        let r = ours.iter().find(|r| r[0] == g[0] && r[1] == g[1]).unwrap_or_else(|| panic!("no {}.{}", g[0], g[1]));
        let f = |row: &Vec<String>, i: usize| row[i].parse::<f64>().unwrap();
        let dv = (f(r, 2) - f(g, 2)).abs();
        let da = ((f(r, 3) - (f(g, 3) - a800) + 540.0) % 360.0 - 180.0).abs();
        errors.push((dv, da, format!("{}.{}", g[0], g[1])));
    }
    errors.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (dv, da, n) in errors.iter().take(5) {
        eprintln!("{n:>10}: |dv| {dv:.2e} pu, |da| {da:.4} deg");
    }
    assert_eq!(ours.len(), golden.len());
    assert!(errors.iter().all(|e| e.0 < 2e-3 && e.1 < 0.2), "{:?}", &errors[..5]);
    assert!(out.join("buses.csv").exists() && out.join("events.csv").exists());
}

#[test]
fn a_controller_scenario_on_the_feeder_alone_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("s.yaml");
    std::fs::write(&scen, "name: s\nsystem: ieee34\nduration_s: 0.1\nevents:\n  - {at_s: 0.05, wind_m_s: 10.0}\n")
        .unwrap();
    let bag = dir.path().join("bag");
    let o = t2grid(&["sim", scen.to_str().unwrap(), "--bag", bag.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("wind speed 10 m/s"), "{}", stderr(&o));
    assert!(!bag.exists(), "bad input left a bag behind");
}

#[test]
fn bad_feeder_settings_are_bad_input_and_named() {
    let dir = tempfile::tempdir().unwrap();
    for (over, expect) in
        [("feeder: {script: data/nope.dss}", "data/nope.dss"), ("fault_bus: \"999\"", "no three-phase bus named `999`")]
    {
        let scen = dir.path().join("s.yaml");
        std::fs::write(&scen, format!("name: s\nsystem: ieee34\nsystem_params:\n  {over}\nduration_s: 0.1\n")).unwrap();
        let bag = dir.path().join("bag");
        let o = t2grid(&[
            "sim",
            scen.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
            "--bag",
            bag.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(expect) && stderr(&o).contains("building the plant"), "{}", stderr(&o));
        assert!(!bag.exists(), "bad input left a bag behind");
    }
}

/// A feeder-only run's bag: /grid/buses once a cycle, the load breaker's change, /clock.
#[test]
fn a_feeder_run_leaves_a_bag_with_its_buses() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("s.yaml");
    std::fs::write(
        &scen,
        "name: s\nsystem: ieee34\nduration_s: 0.5\nevents:\n  - {at_s: 0.25, breaker: load.s890, closed: false}\n",
    )
    .unwrap();
    let bag = dir.path().join("bag");
    let o = t2grid(&[
        "sim",
        scen.to_str().unwrap(),
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = stdout(&t2grid(&["bag", "info", bag.to_str().unwrap()]));
    let count = |topic: &str| -> u64 {
        let line = info.lines().find(|l| l.contains(&format!("Topic: {topic} "))).unwrap_or_else(|| panic!("{info}"));
        line.split("Count: ").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    assert_eq!(count("/grid/buses"), 31, "{info}"); // t = 0 and 30 cycles
    assert_eq!(count("/plant/breakers"), 2, "{info}");
    assert_eq!(count("/clock"), 501, "{info}");
}

#[test]
fn outputs_and_run_length_are_checked_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("long.yaml");
    std::fs::write(&long, "name: long\ndescription: steady\nsystem: smib\nduration_s: 1e7\nevents: []\n").unwrap();
    let bag = dir.path().join("bag");
    let started = std::time::Instant::now();
    let o = t2grid(&[
        "sim",
        long.to_str().unwrap(),
        "--bag",
        bag.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("duration_s 10000000") && stderr(&o).contains("GiB"), "{}", stderr(&o));
    assert!(started.elapsed().as_secs() < 10 && !bag.exists(), "refused up front, no bag left behind");
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    for args in [
        vec!["sim", "ch3_three_phase_fault", "--no-bag", "--out"],
        vec!["compare", "ch3_three_phase_fault", "--no-bag", "--out"],
    ] {
        let mut args = args.clone();
        args.push(file.to_str().unwrap());
        let o = t2grid(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains("is a file; expected a directory"), "{}", stderr(&o));
        assert!(!stdout(&o).contains("simulated in"), "nothing ran: {}", stdout(&o));
    }
}

#[test]
fn t2grid_runs_from_any_directory_and_says_where_it_looked_for_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], share: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_t2grid"));
        c.args(args).current_dir(dir.path()).env_remove("T2GRID_SHARE");
        if let Some(s) = share {
            c.env("T2GRID_SHARE", s);
        }
        c.output().unwrap()
    };
    // From a directory without params/: the source tree the binary was built from.
    let o = run(&["sim", "ch4_load_loss", "--controller", "pi", "--no-bag", "--out", "o"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("o/trace.csv").exists());
    // An explicit share directory.
    let repo = env!("CARGO_MANIFEST_DIR");
    let o = run(&["sim", "ch3_three_phase_fault", "--no-bag", "--out", "o2"], Some(repo));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["sim", "ch3_three_phase_fault", "--no-bag"], Some("/no/such/share"));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("looked in T2GRID_SHARE=/no/such/share"), "{}", stderr(&o));
}

/// A realtime run that cannot keep its deadlines (10 kHz over DDS at twice the wall clock) warns
/// while it runs and marks its metrics unreliable in the summary, events.csv and metrics.json.
#[test]
fn a_realtime_run_that_misses_its_deadlines_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt");
    let o = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["run", "ch3_three_phase_fault", "--realtime", "2", "--no-bag", "--out", out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "96")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: realtime:") && stderr(&o).contains("control deadlines missed"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("UNRELIABLE"), "{}", stdout(&o));
    assert!(events(&out).contains("the metrics are unreliable"), "{}", events(&out));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["realtime"]["reliable"], false);
    assert!(metrics["realtime"]["missed_share"].as_f64().unwrap() > 0.01);
}

/// A run over four processes whose plant trips (its controller killed): the scenario and the
/// recorder see the plant's /clock fall silent and end too, with status 1 and the bag closed.
#[test]
fn every_node_of_a_tripped_run_ends() {
    let dir = tempfile::tempdir().unwrap();
    let domain = "95";
    let node = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_t2grid"))
            .args(args)
            .env("ROS_DOMAIN_ID", domain)
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let bag = dir.path().join("bag");
    let out = dir.path().join("out");
    let scenario = node(&["node", "scenario", "ch3_three_phase_fault"]);
    let recorder = node(&["node", "record", "--bag", bag.to_str().unwrap()]);
    let mut controller = controller_process(domain);
    let plant = node(&[
        "node",
        "plant",
        "--wait-for-recorder",
        "-p",
        "lockstep.fallback:=trip",
        "-p",
        "lockstep.timeout_s:=0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    std::thread::sleep(std::time::Duration::from_millis(2500));
    controller.kill().unwrap();
    controller.wait().unwrap();
    let started = std::time::Instant::now();
    let plant = plant.wait_with_output().unwrap();
    assert_eq!(plant.status.code(), Some(1), "{}", stderr(&plant));
    for (name, p) in [("scenario", scenario), ("recorder", recorder)] {
        let o = p.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains("/clock stopped at t ="), "{name}: {}", stderr(&o));
    }
    assert!(started.elapsed().as_secs() < 40, "the nodes ended {} s after the trip", started.elapsed().as_secs());
    let info = t2grid(&["bag", "info", bag.to_str().unwrap()]);
    assert!(info.status.success() && !stdout(&info).contains("not closed"), "{}", stdout(&info));
}

/// Two turbines on one domain: two runs under two namespaces (`--ros-args -r __ns:=...`) side
/// by side give the traces each gives alone, byte for byte, and their names moved.
#[test]
fn two_namespaced_runs_on_one_domain_give_their_solo_traces() {
    let dir = tempfile::tempdir().unwrap();
    let run = |scenario: &str, controller: &str, ns: &str, bag: Option<&Path>| {
        let out = dir.path().join(ns.trim_start_matches('/'));
        let mut args = vec!["run", scenario, "--controller", controller, "--out", out.to_str().unwrap()];
        match bag {
            Some(b) => args.extend(["--bag", b.to_str().unwrap()]),
            None => args.push("--no-bag"),
        }
        let rule = format!("__ns:={ns}");
        args.extend(["--ros-args", "-r", &rule]);
        let child = Command::new(env!("CARGO_BIN_EXE_t2grid"))
            .args(&args)
            .env("ROS_DOMAIN_ID", "89")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        (child, out)
    };
    let bag = dir.path().join("bag1");
    let (first, out1) = run("ch3_three_phase_fault", "pi", "/turbine1", Some(&bag));
    let (second, out2) = run("ch3_slg_fault", "it2", "/turbine2", None);
    for child in [first, second] {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for (scenario, controller, out) in [("ch3_three_phase_fault", "pi", &out1), ("ch3_slg_fault", "it2", &out2)] {
        let alone = dir.path().join(format!("{scenario}-alone"));
        let o = t2grid(&["sim", scenario, "--controller", controller, "--no-bag", "--out", alone.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (a, b) = (std::fs::read(out.join("trace.csv")).unwrap(), std::fs::read(alone.join("trace.csv")).unwrap());
        assert!(a == b, "{scenario} under a namespace beside another run differs from its run alone");
    }
    let info = stdout(&t2grid(&["bag", "info", bag.to_str().unwrap()]));
    assert!(info.contains("Topic: /turbine1/dfig/rsc/error") && info.contains("Topic: /clock |"), "{info}");
    let bad = t2grid(&["run", "ch3_three_phase_fault", "--ros-args", "-r", "__ns:=/bad ns"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("__ns `/bad ns`"), "{}", stderr(&bad));
    let unknown = t2grid(&["run", "ch3_three_phase_fault", "--ros-args", "--enclave", "x"]);
    assert!(stderr(&unknown).contains("--ros-args --enclave: not supported"), "{}", stderr(&unknown));
}

/// Two controllers answering one plant (a PI and a type-2 on the same loop and domain): the
/// plant takes commands only from the one that answered its handshake, says so in events.csv,
/// and its trace is that controller's run alone, byte for byte.
#[test]
fn a_second_controller_on_the_loop_is_ignored_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let env = [("ROS_DOMAIN_ID", "88"), ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")];
    let node = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_t2grid"))
            .arg("node")
            .args(args)
            .envs(env)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut controllers = [
        node(&["controller", "ch3_three_phase_fault", "--controller", "pi"]),
        node(&["controller", "ch3_three_phase_fault", "--controller", "it2"]),
    ];
    let out = dir.path().join("ros");
    let plant = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["node", "plant", "ch3_three_phase_fault", "--out", out.to_str().unwrap()])
        .envs(env)
        .output()
        .unwrap();
    for c in &mut controllers {
        c.kill().unwrap();
        c.wait().unwrap();
    }
    assert!(plant.status.success(), "{}", stderr(&plant));
    let ev = events(&out);
    assert!(ev.contains("a second writer on /dfig/rsc/command") && ev.contains("ignored"), "{ev}");
    let ours = std::fs::read(out.join("trace.csv")).unwrap();
    let alone = |kind: &str| {
        let o = dir.path().join(kind);
        let r =
            t2grid(&["sim", "ch3_three_phase_fault", "--controller", kind, "--no-bag", "--out", o.to_str().unwrap()]);
        assert!(r.status.success(), "{}", stderr(&r));
        std::fs::read(o.join("trace.csv")).unwrap()
    };
    assert!(ours == alone("pi") || ours == alone("it2"), "the run mixed the two controllers' commands");
}

#[test]
fn a_controller_file_of_another_kind_than_the_one_named_is_refused() {
    let o = t2grid(&[
        "sim",
        "ch3_three_phase_fault",
        "--controller",
        "pi",
        "--controller-file",
        "params/controllers/ch3_rt_it2flc.yaml",
        "--no-bag",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a controller of kind it2"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = t2grid(&[
        "sim",
        "ch3_three_phase_fault",
        "--controller-file",
        "params/controllers/ch3_rt_pi.yaml",
        "--no-bag",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success() && stdout(&o).contains("ch3_rt_pi.yaml"), "{}", stderr(&o));
}

/// A short islanding of the microgrid (its three loops), as a scenario file in `dir`.
fn short_microgrid_islanding(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("short_islanding.yaml");
    let text = "name: short_islanding\nsystem: ieee34_microgrid\nduration_s: 0.3\ndisturbance_s: [0.1, 0.1]\ncontrollers:\n  pi:\n    dfig/rsc: params/controllers/ch5_dfig_pi.yaml\n    pv/inverter: params/controllers/ch5_pv_pi.yaml\n    battery/inverter: params/controllers/battery_pi.yaml\nevents:\n  - {at_s: 0.1, breaker: utility, closed: false}\n";
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_microgrid_over_ros2_with_a_controller_node_per_loop_writes_the_same_trace_as_sim() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_microgrid_islanding(dir.path());
    let scenario = scenario.to_str().unwrap();
    let (ros_out, sim_out, bag) = (dir.path().join("ros"), dir.path().join("sim"), dir.path().join("bag"));
    let o = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["run", scenario, "--bag", bag.to_str().unwrap(), "--out", ros_out.to_str().unwrap()])
        .env("ROS_DOMAIN_ID", "81")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = t2grid(&["sim", scenario, "--no-bag", "--out", sim_out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("island frequency"), "{}", stdout(&o));
    let (a, b) = (std::fs::read(ros_out.join("trace.csv")).unwrap(), std::fs::read(sim_out.join("trace.csv")).unwrap());
    assert!(a == b, "the ROS 2 lockstep trace of the microgrid differs from the in-process one");
    // The bag holds every loop and every unit's state.
    let o = t2grid(&["bag", "info", bag.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = stdout(&o);
    for topic in [
        "/dfig/rsc/error",
        "/pv/inverter/command",
        "/battery/inverter/error",
        "/dfig/state",
        "/pv/state",
        "/battery/state",
        "/grid/buses",
        "/plant/breakers",
    ] {
        assert!(info.contains(topic), "no {topic} in the bag: {info}");
    }
}

#[test]
fn the_microgrid_spread_over_four_processes_writes_the_same_trace_as_sim() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_microgrid_islanding(dir.path());
    let scenario = scenario.to_str().unwrap();
    let (ros_out, sim_out) = (dir.path().join("ros"), dir.path().join("sim"));
    let env = [("ROS_DOMAIN_ID", "82"), ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")];
    let mut controllers: Vec<std::process::Child> = ["dfig/rsc", "pv/inverter", "battery/inverter"]
        .iter()
        .map(|l| {
            Command::new(env!("CARGO_BIN_EXE_t2grid"))
                .args(["node", "controller", scenario, "--loop", l, "--controller", "pi"])
                .envs(env)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    let plant = Command::new(env!("CARGO_BIN_EXE_t2grid"))
        .args(["node", "plant", scenario, "--out", ros_out.to_str().unwrap()])
        .envs(env)
        .output()
        .unwrap();
    for c in &mut controllers {
        c.kill().unwrap();
        c.wait().unwrap();
    }
    assert!(plant.status.success(), "{}", stderr(&plant));
    let o = t2grid(&["sim", scenario, "--no-bag", "--out", sim_out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (std::fs::read(ros_out.join("trace.csv")).unwrap(), std::fs::read(sim_out.join("trace.csv")).unwrap());
    assert!(a == b, "the four-process ROS 2 trace of the microgrid differs from the in-process one");
}

#[test]
fn a_loop_without_a_controller_file_and_a_unit_off_the_feeder_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no_battery_file.yaml");
    let text = "name: no_battery_file\nsystem: ieee34_microgrid\nduration_s: 0.1\ncontrollers:\n  pi:\n    dfig/rsc: params/controllers/ch5_dfig_pi.yaml\n    pv/inverter: params/controllers/ch5_pv_pi.yaml\n";
    std::fs::write(&path, text).unwrap();
    let o = t2grid(&["sim", path.to_str().unwrap(), "--no-bag", "--out", dir.path().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("battery/inverter") && e.contains("--controller-file battery/inverter=FILE"), "{e}");
    // The same run with the missing loop's file given works up to the next problem: a PV on a
    // bus the feeder does not have.
    let path = dir.path().join("pv_off_the_feeder.yaml");
    std::fs::write(&path, format!("{text}system_params: {{pv: {{bus: '999'}}}}\n")).unwrap();
    let o = t2grid(&[
        "sim",
        path.to_str().unwrap(),
        "--controller-file",
        "battery/inverter=params/controllers/battery_pi.yaml",
        "--no-bag",
        "--out",
        dir.path().join("o2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("999"), "{}", stderr(&o));
    // A state of charge outside the pack's limits at start.
    let path = dir.path().join("soc.yaml");
    std::fs::write(&path, format!("{text}system_params: {{battery: {{soc: 0.05}}}}\n")).unwrap();
    let o = t2grid(&["sim", path.to_str().unwrap(), "--no-bag", "--out", dir.path().join("o3").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("battery.soc"), "{}", stderr(&o));
}
