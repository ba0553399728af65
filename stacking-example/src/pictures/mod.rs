//! Pictures of a run: a `--record` file read back and its timeline and tower printed
//! ([`replay`]), SVG plots of an evaluation ([`plots`]), and with the `rerun` feature the
//! world as a rerun recording (`rrd`: bodies, links, camera, detections, plans, the
//! tracker's estimate, scalars and the phase log over sim time).
//!
//! The recording and the plots are drawn from data only: the record's frames (ground truth,
//! and the strategy's log shared out over them, see [`crate::record`]) and the run reports.
//! Nothing here touches the simulation, so a recording made today can be drawn tomorrow.
//!
//! ```
//! use reach_stacking::pictures::replay::{Replay, RecordError};
//! let line = r#"{"t":0.0,"turntable_angle":0.0,"blocks":[],"robots":[]}"#;
//! let replay = Replay::read(format!("{line}\n{line}\n").as_bytes())?;
//! assert_eq!(replay.frames().len(), 2);
//! let bad = Replay::read(format!("{line}\n{{\"t\":0.1,").as_bytes());
//! assert!(matches!(bad, Err(RecordError::Json { line: 2, .. })));
//! # Ok::<(), RecordError>(())
//! ```

pub mod plots;
pub mod replay;
#[cfg(feature = "rerun")]
pub mod rrd;
