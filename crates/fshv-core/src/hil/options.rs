//! How a session runs (docs/hil.md): which loop the client runs ([`Rate`]: a step of T_f
//! or of T_s, MODEL.md §9), what paces the steps ([`Pace`]) and the server's
//! [`ServerOptions`]. Re-exported from
//! [`server`](super::server). A module of its own below the server, the plant loop and
//! the client, which all step by a [`Rate`]: in the server, the plant loop and the server
//! imported each other.

use super::frame::Kind;
use crate::error::{check, Result};
use core::str::FromStr;

/// Which loop the client runs, and so what a step is and what it commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rate {
    /// The client runs the fast loop: a step is T_f, the command u_c.
    Fast,
    /// The client runs only the slow loop: a step is T_s, the command δ_cmd, and the
    /// server runs the configured fast loop.
    Slow,
}

impl Rate {
    /// `"fast"` or `"slow"`.
    pub fn name(&self) -> &'static str {
        match self {
            Rate::Fast => "fast",
            Rate::Slow => "slow",
        }
    }

    /// The command kind a client of this rate sends.
    pub fn command_kind(&self) -> Kind {
        match self {
            Rate::Fast => Kind::UC,
            Rate::Slow => Kind::DeltaCmd,
        }
    }
}

impl FromStr for Rate {
    type Err = ();
    fn from_str(s: &str) -> core::result::Result<Self, ()> {
        match s {
            "fast" => Ok(Rate::Fast),
            "slow" => Ok(Rate::Slow),
            _ => Err(()),
        }
    }
}

/// What paces the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// The client's command triggers the next step (deterministic: for CI and replay).
    LockStep,
    /// One step per period of wall-clock (T_f or T_s); a command not in by the end of
    /// its step's period is counted, the newest received held over.
    RealTime,
    /// No waiting at all: steps back to back, each applying a command only if it is
    /// already there (a throughput check, or a plant feeding a logger).
    Free,
}

impl Pace {
    /// `"lockstep"`, `"realtime"` or `"free"`.
    pub fn name(&self) -> &'static str {
        match self {
            Pace::LockStep => "lockstep",
            Pace::RealTime => "realtime",
            Pace::Free => "free",
        }
    }
}

impl FromStr for Pace {
    type Err = ();
    fn from_str(s: &str) -> core::result::Result<Self, ()> {
        match s {
            "lockstep" => Ok(Pace::LockStep),
            "realtime" => Ok(Pace::RealTime),
            "free" => Ok(Pace::Free),
            _ => Err(()),
        }
    }
}

/// How a server runs its session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerOptions {
    /// The client's loop.
    pub rate: Rate,
    /// The pacing.
    pub pace: Pace,
    /// How long to wait for the client's hello, s (infinite: until stopped).
    pub hello_timeout_s: f64,
    /// Lock-step only: how long to wait for a command before holding the last one, s.
    /// After three such waits in a row the client is taken as gone and the session ends.
    pub command_timeout_s: f64,
    /// Keep every sensor frame and applied command
    /// ([`Report::record`](super::server::Report::record)).
    pub record: bool,
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            rate: Rate::Fast,
            pace: Pace::LockStep,
            hello_timeout_s: f64::INFINITY,
            command_timeout_s: 1.0,
            record: true,
        }
    }
}

impl ServerOptions {
    pub(super) fn validate(&self) -> Result<()> {
        // NaN and values <= 0 are refused; infinity means "until stopped"
        let h = self.hello_timeout_s;
        if h.is_nan() || h <= 0.0 {
            check("hello_timeout", h, false, "> 0 (s) or infinite")?;
        }
        check(
            "command_timeout",
            self.command_timeout_s,
            self.command_timeout_s > 0.0 && self.command_timeout_s <= 3600.0,
            "finite, > 0 and <= 3600 (s)",
        )
    }
}
