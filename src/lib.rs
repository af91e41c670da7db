//! t2grid: a ROS 2 testbench for interval type-2 fuzzy control of DFIG wind turbines and
//! microgrids.
//!
//! Modules, dependencies flowing one way (DESIGN.md §1):
//! - [`frames`]: dq quantities and the abc / alpha-beta / dq transforms (below plant and control);
//! - [`fuzzy`]: type-1 and interval type-2 fuzzy sets, rule bases, inference, type reduction;
//! - [`input`]: reading input files: regular files of bounded size, YAML of bounded nesting;
//! - [`params`]: ROS 2 parameter files (the one configuration format of every node);
//! - [`control`]: the [`control::Controller`] trait, PI and fuzzy controllers;
//! - [`metrics`]: settling times, peaks, ISE, comparison tables;
//! - [`plant`]: the EMT engine and its component models;
//! - [`scenario`]: scenario files -> timed events;
//! - [`share`]: where the shipped params/ and data/ are found, from any directory;
//! - [`sim`]: the in-process simulator (plant + controller + events, no DDS);
//! - [`bag`]: rosbag2 MCAP bags - the writer, reading, recovery (no DDS);
//! - [`ros`]: ROS 2 messages, the nodes and their DDS links (ros2-client);
//! - [`plot`]: PNG figures (membership functions, control surfaces).
#![warn(missing_docs)]

pub mod bag;
pub mod control;
pub mod frames;
pub mod fuzzy;
pub mod input;
pub mod metrics;
pub mod params;
pub mod plant;
pub mod plot;
pub mod profiling;
pub mod ros;
pub mod scenario;
pub mod share;
pub mod sim;
pub mod tune;
