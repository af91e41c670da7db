//! The ROS 2 messages: CDR layout against bytes rclpy produced for the same message (the
//! t2grid_msgs package built by scripts/ros_venv), and a loopback publish/subscribe between two
//! ros2-client participants (domain 91, traffic on 127.0.0.1 only).

use byteorder::LittleEndian;
use ros2_client::dds::rustdds::cdr_encoding;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
use std::time::{Duration, Instant};
use t2grid::ros::msgs::{type_names, ErrorSignals, Header, Time};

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
