//! The serve loop every board runs, the board images and the host's board
//! emulator alike: announce, then poll, telling the board's log what went
//! wrong, until the board says stop.
//!
//! What it must not know: how a board logs, forwards its log, stops or
//! resets; its [`ServeHooks`] say.
//!
//! Invariants: one frame at most per poll (see [`Agent::poll`]); the hooks
//! run between polls, never inside an organism tick, so tick costs never
//! include logging.

use embedded_io::{Read, ReadReady, Write};

use super::{Agent, AgentError, Event, TickCostMeter};
use crate::wire::{ErrorCode, WireError};

/// What went wrong in one poll, for the board's log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Remark {
    /// A bad frame was dropped (and answered with an error).
    BadFrame {
        /// Why it did not decode.
        error: WireError,
        /// Bad frames since power-on, this one included.
        so_far: u32,
    },
    /// A message was refused with this code.
    Refused(ErrorCode),
    /// An answer did not encode: only a build whose body exceeds the wire
    /// maxima gets here.
    Unencodable,
}

/// What a board does around the agent's polls.
pub trait ServeHooks<IO> {
    /// Says `remark` in the board's log.
    fn remark(&mut self, remark: Remark);

    /// Runs after each poll (forwarding captured log frames, reading a
    /// reset button); `false` stops serving.
    fn between_polls<const S: usize, const A: usize, const C: usize>(
        &mut self,
        agent: &mut Agent<'_, S, A, C>,
        io: &mut IO,
    ) -> bool;

    /// Whether a port error ends serving; a board that waits for a host
    /// (or whose port cannot fail) says no and polls on.
    fn gives_up_on(&mut self, error: &AgentError) -> bool;
}

impl<const S: usize, const A: usize, const C: usize> Agent<'_, S, A, C> {
    /// Announces the board, then serves the link until `hooks` stop it
    /// (`Ok`) or give up on a port error (`Err`, that error).
    pub fn serve<IO: Read + ReadReady + Write>(
        &mut self,
        io: &mut IO,
        meter: &mut impl TickCostMeter,
        hooks: &mut impl ServeHooks<IO>,
    ) -> Result<(), AgentError> {
        // A host that opens the port later asks for the hello; this one is
        // for a host already listening (a reset during a run).
        if let Err(e) = self.announce(io, meter)
            && hooks.gives_up_on(&e)
        {
            return Err(e);
        }
        loop {
            match self.poll(io, meter) {
                Ok(Event::BadFrame(error)) => hooks.remark(Remark::BadFrame {
                    error,
                    so_far: self.stats().bad_frames,
                }),
                Ok(Event::Refused(code)) => hooks.remark(Remark::Refused(code)),
                Ok(_) => {}
                Err(AgentError::Encode(_)) => hooks.remark(Remark::Unencodable),
                Err(e) if hooks.gives_up_on(&e) => return Err(e),
                Err(_) => {}
            }
            if !hooks.between_polls(self, io) {
                return Ok(());
            }
        }
    }
}
