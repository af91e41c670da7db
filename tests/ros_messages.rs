//! The ROS 2 messages: CDR layout against bytes rclpy produced for the same message (the
//! t2grid_msgs package built by scripts/ros_venv), and a loopback publish/subscribe between two
//! ros2-client participants (domain 91, traffic on 127.0.0.1 only).

use byteorder::LittleEndian;
use ros2_client::dds::rustdds::cdr_encoding;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
use std::time::{Duration, Instant};
use t2grid::ros::msgs::{
    type_names, BatteryState, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Float64, Header, PvState,
    SetBreakerRequest, SetBreakerResponse, StringMsg, Time, VoltageCommand,
};

/// rclpy 9.1.2 `serialize_message(ErrorSignals(seq=7, d=0.1, q=-0.2))`, the 4-byte encapsulation
/// header removed. Bytes 13..16 are alignment padding (rclpy leaves garbage there).
const RCLPY_ERROR_SIGNALS: &str = "0000000000000000010000000000000007000000000000009a9999999999b93f9a9999999999c9bf";

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn error_signals_serialize_as_rclpy_does() {
    let m = ErrorSignals { header: Header::default(), seq: 7, d: 0.1, q: -0.2 };
    let ours = cdr_encoding::to_vec::<_, LittleEndian>(&m).unwrap();
    let mut theirs = hex(&ours).into_bytes();
    // Blank the padding on both sides.
    let golden = RCLPY_ERROR_SIGNALS.as_bytes();
    assert_eq!(theirs.len(), golden.len(), "{}", hex(&ours));
    for b in &mut theirs[26..32] {
        *b = b'0';
    }
    assert_eq!(std::str::from_utf8(&theirs).unwrap(), std::str::from_utf8(golden).unwrap());
    let (back, _) = cdr_encoding::from_bytes::<ErrorSignals, LittleEndian>(&ours).unwrap();
    assert_eq!(back, m);
    assert_eq!(Time::from_secs(1.25), Time { sec: 1, nanosec: 250_000_000 });
}

/// The bag's own CDR serializer against cdr-encoding's (what rustdds puts on the wire), byte for
/// byte, for every message type, with strings of every length modulo 4 so that each padding case
/// after a string shows.
#[test]
fn bags_serialize_every_message_as_rustdds_does() {
    fn same<M: serde::Serialize + std::fmt::Debug>(m: &M) {
        let mut ours = Vec::new();
        t2grid::bag::serialize_into(m, &mut ours).unwrap();
        let theirs = cdr_encoding::to_vec::<_, LittleEndian>(m).unwrap();
        assert_eq!(&ours[..4], &[0, 1, 0, 0], "encapsulation header of {m:?}");
        assert_eq!(hex(&ours[4..]), hex(&theirs), "{m:?}");
    }
    for frame in ["", "a", "ab", "abc", "abcd", "bus 890"] {
        let header = Header { stamp: Time { sec: -3, nanosec: 999_999_999 }, frame_id: frame.into() };
        same(&ErrorSignals { header: header.clone(), seq: u64::MAX - 5, d: 0.1, q: -0.2 });
        same(&VoltageCommand { header: header.clone(), seq: 9, d: f64::MIN_POSITIVE, q: -1e300 });
        same(&DfigState { header: header.clone(), speed_pu: 1.2, crowbar_on: true, ..Default::default() });
        same(&PvState { header: header.clone(), irradiance_w_m2: 1000.0, ..Default::default() });
        same(&BatteryState { header: header.clone(), state_of_charge: 0.5, ..Default::default() });
        same(&BusVoltages {
            header: header.clone(),
            names: vec!["800.a".into(), frame.into(), "sourcebus.c".into()],
            v_pu: vec![1.05, 0.0, -0.5],
            angle_deg: vec![],
        });
        same(&BreakerState { header, names: vec![frame.into(), "fault_3ph".into()], closed: vec![true, false, true] });
        same(&SetBreakerRequest { name: frame.into(), closed: true });
        same(&SetBreakerResponse { accepted: false, message: frame.into() });
        same(&StringMsg { data: frame.into() });
    }
    same(&Clock { clock: Time { sec: 12, nanosec: 5 } });
    same(&Float64 { data: 10.0 });
}

#[test]
fn error_signals_cross_two_loopback_participants() {
    let domain = 91;
    // What rclpy's default `10` means: reliable, volatile, keep-last 10 (../ROS2.md).
    let qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let (pkg, ty) = type_names::ERROR_SIGNALS;
    let topic_name = Name::new("/dfig/rsc", "error").unwrap();

    let ctx_a = t2grid::ros::context(domain, true).unwrap();
    let mut node_a = ctx_a.new_node(NodeName::new("/", "t2grid_test_plant").unwrap(), NodeOptions::new()).unwrap();
    let topic_a = node_a.create_topic(&topic_name, MessageTypeName::new(pkg, ty), &qos).unwrap();
    let publisher = node_a.create_publisher::<ErrorSignals>(&topic_a, None).unwrap();

    let ctx_b = t2grid::ros::context(domain, true).unwrap();
    let mut node_b = ctx_b.new_node(NodeName::new("/", "t2grid_test_controller").unwrap(), NodeOptions::new()).unwrap();
    let topic_b = node_b.create_topic(&topic_name, MessageTypeName::new(pkg, ty), &qos).unwrap();
    let subscription = node_b.create_subscription::<ErrorSignals>(&topic_b, None).unwrap();

    // Publish until the subscriber has matched and received (discovery takes a moment).
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut seq = 0u64;
    let received = loop {
        assert!(Instant::now() < deadline, "nothing received in 20 s");
        seq += 1;
        let m = ErrorSignals {
            header: Header { stamp: Time::from_secs(seq as f64 * 1e-4), frame_id: String::new() },
            seq,
            d: 0.5,
            q: -0.25,
        };
        publisher.publish(m).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        if let Some((m, _)) = subscription.take().unwrap() {
            break m;
        }
    };
    assert!(received.seq >= 1 && received.seq <= seq);
    assert_eq!((received.d, received.q), (0.5, -0.25));
    assert_eq!(received.header.stamp, Time::from_secs(received.seq as f64 * 1e-4));
}
