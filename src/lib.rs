//! walkcycle: a planar three-link model of the human walking cycle — simulate it,
//! hold it against measured joint angles, find what it misses.
//!
//! Layers: physics ([`model`]), time integration and events ([`integrate`]), phases
//! and impacts ([`cycle`]), passive walkers ([`passive`]), measurements ([`data`]),
//! identification ([`fit`]), effects ([`effects`]), diagnosis ([`diagnose`]),
//! configuration ([`config`], [`requests`]), batches over many files and their
//! shards ([`batch`], [`shard`]), and thin boundaries ([`capi`], [`fmi2`],
//! [`cli`]) that only translate and validate.
pub mod batch;
pub mod boundary;
pub mod capi;
pub mod cli;
pub mod config;
pub mod cycle;
pub mod data;
pub mod diagnose;
pub mod effects;
pub mod fit;
pub mod fmi2;
pub mod fmi3;
pub mod gait;
pub mod integrate;
pub mod inverse;
pub mod knee_control;
pub mod model;
pub mod passive;
pub mod prosthesis;
pub mod requests;
pub mod shard;
pub mod signal;
