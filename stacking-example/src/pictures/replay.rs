//! A `--record` file read back: its frames, each robot's phase timeline and log, and the
//! final tower, printed as `reach-stacking replay RUN.jsonl` prints them.

use crate::record::{Frame, TowerFrame};
use crate::scene::Team;
use crate::strategy::TaskLog;
use std::io::{BufRead, Write};
use thiserror::Error;

/// Why a record could not be read. Lines are counted from 1.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The file could not be read.
    #[error("line {line}: {error}")]
    Io {
        /// The line being read.
        line: usize,
        /// The reader's error (in the message, so it is not also a source).
        error: std::io::Error,
    },
    /// A line is not a record frame (a truncated or corrupt file).
    #[error("line {line}: not a record frame: {error}")]
    Json {
        /// The line.
        line: usize,
        /// What the parser found.
        error: serde_json::Error,
    },
    /// A frame is earlier than the one before it.
    #[error("line {line}: time {t} s is before the previous frame's {previous} s")]
    Order {
        /// The line.
        line: usize,
        /// Its time (s).
        t: f64,
        /// The previous frame's time (s).
        previous: f64,
    },
    /// A frame's robots are not those of the first frame.
    #[error("line {line}: the frame's robots differ from the first frame's")]
    Robots {
        /// The line.
        line: usize,
    },
    /// No frame at all.
    #[error("the record holds no frame")]
    Empty,
}

/// A record read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    frames: Vec<Frame>,
}

impl Replay {
    /// Reads JSON lines of [`Frame`]s (blank lines are skipped).
    ///
    /// # Errors
    /// [`RecordError`] naming the first bad line.
    pub fn read(reader: impl BufRead) -> Result<Replay, RecordError> {
        let mut frames: Vec<Frame> = Vec::new();
        for (index, text) in reader.lines().enumerate() {
            let line = index + 1;
            let text = text.map_err(|error| RecordError::Io { line, error })?;
            if text.trim().is_empty() {
                continue;
            }
            let frame: Frame =
                serde_json::from_str(&text).map_err(|error| RecordError::Json { line, error })?;
            if let Some(previous) = frames.last() {
                // A NaN time is out of order too.
                if frame.t.partial_cmp(&previous.t).is_none_or(|o| o.is_lt()) {
                    return Err(RecordError::Order {
                        line,
                        t: frame.t,
                        previous: previous.t,
                    });
                }
                let teams = |f: &Frame| f.robots.iter().map(|r| r.team).collect::<Vec<_>>();
                if teams(&frame) != teams(previous) {
                    return Err(RecordError::Robots { line });
                }
            }
            frames.push(frame);
        }
        if frames.is_empty() {
            return Err(RecordError::Empty);
        }
        Ok(Replay { frames })
    }

    /// Reads the record file at `path`.
    ///
    /// # Errors
    /// [`RecordError::Io`] (line 0) if it cannot be opened, else as [`Replay::read`].
    pub fn open(path: &std::path::Path) -> Result<Replay, RecordError> {
        let file = std::fs::File::open(path).map_err(|error| RecordError::Io { line: 0, error })?;
        Replay::read(std::io::BufReader::new(file))
    }

    /// A replay of frames already in memory (a match just played).
    ///
    /// # Errors
    /// [`RecordError::Empty`] for no frame.
    pub fn from_frames(frames: Vec<Frame>) -> Result<Replay, RecordError> {
        if frames.is_empty() {
            return Err(RecordError::Empty);
        }
        Ok(Replay { frames })
    }

    /// The frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The teams that played.
    pub fn teams(&self) -> Vec<Team> {
        self.frames[0].robots.iter().map(|r| r.team).collect()
    }

    /// `team`'s log as the frames hold it (phases, moves, camera frames, fits, grasps,
    /// events; the counters are left at zero).
    pub fn log(&self, team: Team) -> TaskLog {
        let mut log = TaskLog::default();
        for robot in self
            .frames
            .iter()
            .flat_map(|f| f.robots.iter().filter(|r| r.team == team))
        {
            let l = &robot.log;
            log.phases.extend(l.phases.iter().cloned());
            log.moves.extend(l.moves.iter().cloned());
            log.frames.extend(l.camera.iter().cloned());
            log.fits.extend(l.fits.iter().cloned());
            log.grasps.extend(l.grasps.iter().cloned());
            log.events.extend(l.events.iter().cloned());
        }
        log
    }

    /// `team`'s tower at the end: as the match was judged if the record says, else as it
    /// stood in the last frame.
    pub fn final_tower(&self, team: Team) -> Option<&TowerFrame> {
        let last = self.frames.last()?;
        let judged = last.judged.as_ref().map(|j| &j.towers);
        judged
            .unwrap_or(&last.towers)
            .iter()
            .find(|t| t.team == team)
    }

    /// Prints what `reach-stacking replay` prints: the record's span, then for each team
    /// its phase timeline, its events and its final tower.
    ///
    /// # Errors
    /// The writer's error.
    pub fn print(&self, out: &mut impl Write) -> std::io::Result<()> {
        let (first, last) = (&self.frames[0], &self.frames[self.frames.len() - 1]);
        let teams = self.teams();
        writeln!(
            out,
            "record: {} frames from {:.3} s to {:.3} s, {} blocks, robots: {}",
            self.frames.len(),
            first.t,
            last.t,
            last.blocks.len(),
            teams
                .iter()
                .map(|t| t.name())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
        for team in teams {
            let log = self.log(team);
            writeln!(out, "\n{} phases:", team.name())?;
            writeln!(
                out,
                "{:>9} {:>9}  {:<9} {:>5} {:>8}  note",
                "start s", "end s", "phase", "block", "plan ms"
            )?;
            for p in &log.phases {
                let block = p.block.map_or("-".to_string(), |b| b.to_string());
                writeln!(
                    out,
                    "{:>9.3} {:>9.3}  {:<9} {:>5} {:>8.2}  {}",
                    p.start,
                    p.end,
                    p.phase.name(),
                    block,
                    p.plan_ms,
                    p.note
                )?;
            }
            for (t, what) in &log.events {
                writeln!(out, "event at {t:.3} s: {what}")?;
            }
            self.print_tower(out, team)?;
        }
        Ok(())
    }

    fn print_tower(&self, out: &mut impl Write, team: Team) -> std::io::Result<()> {
        let last = &self.frames[self.frames.len() - 1];
        let Some(tower) = self.final_tower(team) else {
            return writeln!(out, "\n{} tower: not in the record", team.name());
        };
        let when = last.judged.as_ref().map_or(last.t, |j| j.t);
        writeln!(
            out,
            "\n{} tower at {:.3} s: {} blocks, height {:.4} m, score {:.1}",
            team.name(),
            when,
            tower.blocks.len(),
            tower.height,
            // No "-0.0" for an empty tower.
            tower.score + 0.0
        )?;
        writeln!(
            out,
            "{:>5} {:>5}  {:<11} {:>11}  upright",
            "layer", "block", "kind", "altitude mm"
        )?;
        for b in &tower.blocks {
            let kind = last
                .blocks
                .iter()
                .find(|f| f.id == b.id)
                .map_or("?", |f| f.kind.as_ref());
            writeln!(
                out,
                "{:>5} {:>5}  {:<11} {:>11.1}  {}",
                b.layer,
                b.id,
                kind,
                b.altitude_mm,
                if b.upright { "yes" } else { "no" }
            )?;
        }
        Ok(())
    }
}
