//! Which twin channel feeds each firmware reading: the one thing a world
//! with other sensor names changes.
//!
//! What it must not know: parts, units, the wiring (the adapter checks the
//! map against those when it is built).

use emergent_firmware::board::Reading;

use super::inputs::INPUTS;

/// Which twin channel feeds each firmware [`Reading`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelMap {
    entries: Vec<(Reading, String)>,
}

impl ChannelMap {
    /// An empty map.
    pub fn empty() -> Self {
        Self {
            entries: Vec::new(),
        }
    }

    /// The map for the twin's default `SensorsConfig` and the reference
    /// board: each input's reference channel from the board's input table.
    pub fn reference() -> Self {
        let mut m = Self::empty();
        for input in &INPUTS {
            m.set(input.reading, input.reference_channel);
        }
        m
    }

    /// Feeds `reading` from twin channel `twin_channel`, replacing any
    /// previous entry.
    pub fn set(&mut self, reading: Reading, twin_channel: &str) {
        self.entries.retain(|(r, _)| *r != reading);
        self.entries.push((reading, twin_channel.to_owned()));
    }

    /// The twin channel feeding `reading`.
    pub fn get(&self, reading: Reading) -> Option<&str> {
        self.entries
            .iter()
            .find(|(r, _)| *r == reading)
            .map(|(_, n)| n.as_str())
    }

    /// Every entry, in insertion order.
    pub fn entries(&self) -> impl Iterator<Item = (Reading, &str)> {
        self.entries.iter().map(|(r, n)| (*r, n.as_str()))
    }
}

impl Default for ChannelMap {
    fn default() -> Self {
        Self::reference()
    }
}
