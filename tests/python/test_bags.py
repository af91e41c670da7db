"""t2grid's bags opened by readers nobody here wrote: rosbags (types registered from the schema
text inside the bag), mcap + mcap-ros2-support, pymcap-cli's `doctor`; the values against the
in-process trace; the /recorder's DDS bag against the in-process one; a SIGKILLed recording read
as it is and made whole by `t2grid bag recover`."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import ROOT, T2GRID, read_csv, wait_for
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Chunk, Message
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

CH3 = sorted(p.stem for p in (ROOT / "params/scenarios").glob("ch3_*.yaml"))
TOPICS = {
    "/scenario/timeline": "std_msgs/msg/String",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/plant/breakers": "t2grid_msgs/msg/BreakerState",
    "/dfig/state": "t2grid_msgs/msg/DfigState",
    "/dfig/rsc/error": "t2grid_msgs/msg/ErrorSignals",
    "/dfig/rsc/command": "t2grid_msgs/msg/VoltageCommand",
    "/dfig/rsc/loop_delay": "std_msgs/msg/Float64",
    "/dfig/wind_speed": "std_msgs/msg/Float64",
    "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
    "/grid/buses": "t2grid_msgs/msg/BusVoltages",
}


def t2grid_run(*args, env=None, timeout=300):
    p = subprocess.run([str(T2GRID), *map(str, args)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stderr
    return p.stdout


@pytest.fixture(scope="module")
def sim_bags(tmp_path_factory):
    """`t2grid sim` of every chapter-3 scenario with the type-2 controller: bag and trace."""
    root = tmp_path_factory.mktemp("sim")
    runs = {}
    for s in CH3:
        t2grid_run("sim", s, "--controller", "it2", "--bag", root / s, "--out", root / f"{s}-out")
        runs[s] = (root / s, root / f"{s}-out" / "trace.csv")
    return runs


def mcap_of(bag):
    (f,) = Path(bag).glob("*.mcap")
    return f


def test_rosbags_reads_every_message_with_types_from_the_bag(sim_bags):
    for s, (bag, _) in sim_bags.items():
        # An empty type store: every type, t2grid_msgs included, comes from the bag's schemas.
        with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
            assert {c.topic: c.msgtype for c in reader.connections} == TOPICS, s
            n = 0
            for conn, _, raw in reader.messages():
                msg = reader.deserialize(raw, conn.msgtype)
                n += 1
            assert n == reader.message_count > 10_000, s
            assert msg is not None


def test_mcap_ros2_decodes_every_message_and_the_values_are_the_trace(sim_bags):
    for s, (bag, trace_csv) in sim_bags.items():
        with open(mcap_of(bag), "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            assert reader.get_header().profile == "ros2"
            states, errors, commands = {}, [], 0
            for _, channel, message, decoded in reader.iter_decoded_messages():
                if channel.topic == "/dfig/state":
                    states[round(message.log_time * 1e-9, 6)] = decoded
                elif channel.topic == "/dfig/rsc/error":
                    errors.append(decoded.seq)
                elif channel.topic == "/dfig/rsc/command":
                    commands += 1
        assert errors == list(range(len(errors))) and commands == len(errors), s
        rows = read_csv(trace_csv)
        matched = 0
        for r in rows:
            st = states.get(round(float(r["t_s"]), 6))
            if st is None:
                continue
            matched += 1
            # The same floats: the bag and the trace read the same plant at the same instant.
            assert st.stator_voltage_pu == float(r["stator_voltage_pu"]), (s, r["t_s"])
            assert st.dc_link_pu == float(r["dc_link_pu"]) and st.speed_pu == float(r["speed_pu"]), (s, r["t_s"])
            assert st.stator_p_pu == float(r["stator_p_pu"]) and st.wind_m_s == float(r["wind_m_s"]), (s, r["t_s"])
        assert matched >= len(rows) // 2 - 1, (s, matched, len(rows))


def test_pymcap_doctor_finds_nothing(sim_bags):
    # doctor is slow in Python (about 3 s per MB); the 3 s fault bag is the representative.
    bag, _ = sim_bags["ch3_three_phase_fault"]
    doctor = Path(os.__file__).parents[2] / "bin" / "pymcap-cli"
    doctor = doctor if doctor.exists() else Path(os.environ.get("VIRTUAL_ENV", ROOT / ".venv")) / "bin" / "pymcap-cli"
    p = subprocess.run([str(doctor), "doctor", str(mcap_of(bag))], capture_output=True, text=True, timeout=300)
    out = p.stdout + p.stderr
    # rich wraps its lines at the terminal width, which a long temporary path can cross.
    assert p.returncode == 0 and "passed MCAP doctor checks" in " ".join(out.split()), out
    assert "error" not in out.lower().replace("errors: 0", ""), out


def raw_messages(bag):
    with open(mcap_of(bag), "rb") as f:
        return sorted((c.topic, m.log_time, bytes(m.data)) for _, c, m in make_reader(f).iter_messages())


def test_a_run_over_dds_records_the_in_process_bag(sim_bags, t2grid, tmp_path):
    """`t2grid run --bag` (the plant's messages reach the /recorder in process) against `t2grid sim`."""
    bag = tmp_path / "ros"
    run = t2grid("run", "ch3_three_phase_fault", "--controller", "it2", "--bag", bag, "--out", tmp_path / "out",
                 log=tmp_path / "run.log")
    assert run.wait(timeout=120) == 0, (tmp_path / "run.log").read_text()
    ours, theirs = raw_messages(bag), raw_messages(sim_bags["ch3_three_phase_fault"][0])
    assert len(ours) == len(theirs) and ours == theirs, "the run's bag differs from the in-process one"


def test_the_recorder_node_writes_the_in_process_bag_from_dds(sim_bags, t2grid, tmp_path):
    """`t2grid node record` in its own process, everything over DDS, against `t2grid sim`."""
    bag = tmp_path / "dds"
    recorder = t2grid("node", "record", "--bag", bag, log=tmp_path / "record.log")
    run = t2grid("run", "ch3_three_phase_fault", "--controller", "it2", "--no-bag", "--wait-for-recorder",
                 "--out", tmp_path / "out", log=tmp_path / "run.log")
    assert run.wait(timeout=120) == 0, (tmp_path / "run.log").read_text()
    assert recorder.wait(timeout=60) == 0, (tmp_path / "record.log").read_text()
    ours, theirs = raw_messages(bag), raw_messages(sim_bags["ch3_three_phase_fault"][0])
    assert len(ours) == len(theirs) and ours == theirs, "the /recorder's DDS bag differs from the in-process one"


def test_a_killed_recording_is_readable_and_recover_makes_it_whole(t2grid, tmp_path):
    bag = tmp_path / "killed"
    run = t2grid("run", "ch3_wind_step", "--controller", "it2", "--bag", bag, "--out", tmp_path / "out",
                 log=tmp_path / "run.log")
    wait_for(lambda: bag.exists() and mcap_of(bag).stat().st_size > 2_000_000, 60, "two MB of bag")
    time.sleep(1.5)
    run.send_signal(signal.SIGKILL)
    run.wait()
    assert not (bag / "metadata.yaml").exists()
    # Readable as it is, up to the last chunk on disk.
    read = 0
    with open(mcap_of(bag), "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                read += isinstance(record, Message)
        except Exception:  # the torn end
            pass
    assert read > 10_000, read
    info = subprocess.run([str(T2GRID), "bag", "info", str(bag)], capture_output=True, text=True)
    assert "not closed" in info.stdout, info.stdout
    out = t2grid_run("bag", "recover", bag)
    assert "ended early" in out, out
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        n = sum(1 for _ in reader.messages())
        assert n == reader.message_count >= read, (n, read)
    with open(mcap_of(bag), "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics.message_count == n


def test_replay_reaches_rclpy_and_cyclonedds_with_the_recorded_spacing(sim_bags, ros, domain, t2grid, tmp_path):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.internal import InvalidSample
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from rosgraph_msgs.msg import Clock
    from test_python_controller import CddsErrorSignals

    bag, _ = sim_bags["ch3_three_phase_fault"]
    expected = {}
    with open(mcap_of(bag), "rb") as f:
        for _, c, m in make_reader(f).iter_messages(topics=["/clock", "/dfig/rsc/error"]):
            expected.setdefault(c.topic, []).append(m.log_time * 1e-9)

    node = ros.node("t2grid_replay_listener")
    clock_arrivals = []
    # Arrival is the middleware's reception stamp, not the callback's time: on a loaded machine the
    # Python executor runs behind the wire, and a deep history keeps its backlog from dropping any.
    node.create_subscription(
        Clock, "/clock", lambda m, info: clock_arrivals.append((info["received_timestamp"] * 1e-9, m)), 10_000
    )
    dp = DomainParticipant(domain)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1_000_000_000), Policy.History.KeepLast(100_000))
    reader = DataReader(dp, Topic(dp, "rt/dfig/rsc/error", CddsErrorSignals), qos=qos)
    error_arrivals = []

    replay = t2grid("bag", "replay", bag, "--topics", "/clock", "/dfig/rsc/error", "--discovery-s", "2.5",
                    log=tmp_path / "replay.log")
    deadline = time.monotonic() + 60
    while replay.poll() is None and time.monotonic() < deadline:
        error_arrivals += [s for s in reader.take(N=10_000) if not isinstance(s, InvalidSample)]
        time.sleep(0.002)
    error_arrivals += [s for s in reader.take(N=100_000) if not isinstance(s, InvalidSample)]
    assert replay.wait(timeout=10) == 0, (tmp_path / "replay.log").read_text()
    drained = time.monotonic() + 10  # the executor's backlog, if it ran behind
    while len(clock_arrivals) < len(expected["/clock"]) and time.monotonic() < drained:
        time.sleep(0.1)

    for name, arrivals, recorded in [
        ("/clock (rclpy)", [a for a, _ in clock_arrivals], expected["/clock"]),
        # Python has no reception stamp here; the writer's stamp is when the replay sent it.
        ("/dfig/rsc/error (cyclonedds)", [s.sample_info.source_timestamp * 1e-9 for s in error_arrivals],
         expected["/dfig/rsc/error"]),
    ]:
        assert len(arrivals) >= 0.95 * len(recorded), (name, len(arrivals), len(recorded))
        span, recorded_span = arrivals[-1] - arrivals[0], recorded[-1] - recorded[0]
        assert abs(span - recorded_span) < 0.1 * recorded_span, (name, span, recorded_span)
        # And in between: a second into the bag is a second into the replay.
        mid = len(arrivals) // 3
        frac = (arrivals[mid] - arrivals[0]) / span
        assert abs(frac - (recorded[mid] - recorded[0]) / recorded_span) < 0.1, name
    stamps = [m.clock.sec + m.clock.nanosec * 1e-9 for _, m in clock_arrivals]
    assert stamps == sorted(stamps) and stamps[-1] == pytest.approx(expected["/clock"][-1], abs=1e-6)


def test_grid_buses_of_the_feeder_run_decode_with_rosbags(tmp_path):
    """The DFIG on the IEEE 34-bus feeder: /grid/buses once a cycle, every bus phase, decoded by
    rosbags from the bag's own schemas; the 890 fault shows at 890 and not at the substation."""
    scenario = tmp_path / "f.yaml"
    scenario.write_text(
        "name: f\nsystem: ieee34_dfig\nduration_s: 1.0\nevents:\n"
        "  - {at_s: 0.5, fault: fault_3ph, on: true}\n  - {at_s: 0.58, fault: fault_3ph, on: false}\n"
    )
    bag = tmp_path / "bag"
    t2grid_run("sim", scenario, "--controller", "it2", "--bag", bag, "--out", tmp_path / "out")
    frames = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        conns = [c for c in reader.connections if c.topic == "/grid/buses"]
        assert conns and conns[0].msgtype == "t2grid_msgs/msg/BusVoltages"
        for conn, t, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            frames.append((t * 1e-9, dict(zip(m.names, m.v_pu)), dict(zip(m.names, m.angle_deg))))
    assert 55 <= len(frames) <= 62, len(frames)  # 60 Hz over 1 s
    t, v, a = frames[-1]
    assert len(v) == 138 and {"800.a", "848.c", "890.b", "sourcebus.a"} <= set(v)
    assert abs(v["800.a"] - 1.05) < 2e-3 and abs(a["800.a"]) < 1e-6
    during = [f for f in frames if 0.53 < f[0] < 0.58]
    assert during and all(f[1]["890.a"] < 0.05 and abs(f[1]["800.a"] - 1.05) < 0.01 for f in during)


def test_a_damaged_chunk_is_refused_like_the_mcap_reader_and_recover_keeps_the_rest(sim_bags, tmp_path):
    import shutil

    source, _ = sim_bags["ch3_wind_step"]
    bag = tmp_path / "damaged"
    shutil.copytree(source, bag)
    with open(mcap_of(bag), "rb") as f:
        summary = make_reader(f).get_summary()
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 5
    damaged = chunks[2]
    data = bytearray(mcap_of(bag).read_bytes())
    data[damaged.chunk_start_offset + 2000] ^= 0x20  # a payload byte inside chunk 2
    mcap_of(bag).write_bytes(bytes(data))

    def mcap_reader_count(validate):
        with open(mcap_of(bag), "rb") as f:
            return sum(1 for _ in make_reader(f, validate_crcs=validate).iter_messages())

    with pytest.raises(Exception):
        mcap_reader_count(True)
    for command in (["info"], ["export", "--csv", tmp_path / "csv"]):
        p = subprocess.run([str(T2GRID), "bag", command[0], bag, *command[1:]], capture_output=True, text=True)
        assert p.returncode == 2 and "chunk 2 at byte" in p.stderr, p.stderr
    out = t2grid_run("bag", "recover", bag)
    assert "left out, damaged: chunk 2" in out, out
    # The messages of chunk 2 in the undamaged source: the mcap reader's chunk, its records
    # walked as the MCAP specification lays them out (opcode, u64 length, body).
    with open(mcap_of(source), "rb") as f:
        chunk_records = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    records, at, in_chunk_2 = chunk_records[2].data, 0, 0
    while at < len(records):
        in_chunk_2 += records[at] == 0x05
        at += 9 + int.from_bytes(records[at + 1:at + 9], "little")
    kept = mcap_reader_count(True)
    assert kept == summary.statistics.message_count - in_chunk_2 > 0
    assert f"rebuilt with {kept} messages" in out, out
    original = mcap_of(bag).with_name(mcap_of(bag).name + ".orig")
    assert original.read_bytes() == bytes(data), "the original is kept"


def test_the_recorder_node_records_a_pv_run_on_its_own_topics(t2grid, tmp_path):
    """A PV run (`pv_smib`) over DDS in three processes: `t2grid node record --scenario` takes the
    plant's own topics (/pv/state, /pv/inverter/*, /pv/irradiance) and its bag equals `t2grid
    sim`'s message for message."""
    scenario = "pv_smib_three_phase_fault"
    sim_bag = tmp_path / "sim"
    t2grid_run("sim", scenario, "--controller", "it2", "--bag", sim_bag, "--out", tmp_path / "sim-out")
    bag = tmp_path / "dds"
    recorder = t2grid("node", "record", "--scenario", scenario, "--bag", bag, log=tmp_path / "record.log")
    run = t2grid("run", scenario, "--controller", "it2", "--no-bag", "--wait-for-recorder",
                 "--out", tmp_path / "out", log=tmp_path / "run.log")
    assert run.wait(timeout=120) == 0, (tmp_path / "run.log").read_text()
    assert recorder.wait(timeout=60) == 0, (tmp_path / "record.log").read_text()
    ours, theirs = raw_messages(bag), raw_messages(sim_bag)
    assert {t for t, _, _ in ours} >= {"/pv/state", "/pv/inverter/error", "/pv/inverter/command"}
    assert len(ours) == len(theirs) and ours == theirs, "the /recorder's DDS bag of a PV run differs from sim's"
    with AnyReader([bag], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        topics = {c.topic for c in reader.connections}
        assert "/dfig/state" not in topics and "/pv/irradiance" in topics, topics
