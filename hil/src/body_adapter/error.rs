//! Why an adapter could not be built: each error names the channel, the
//! reading or the part at fault and lists what would have fitted.

/// Why an adapter could not be built.
#[derive(Debug, thiserror::Error)]
pub enum AdapterError {
    /// The map names a twin channel the world does not have.
    #[error(
        "reading {reading} (sensor channel {channel} `{name}`) needs twin channel `{twin_channel}`, which this world does not have; available: {available}"
    )]
    MissingTwinChannel {
        /// The firmware reading.
        reading: String,
        /// Schema index of the sensor channel that needs it.
        channel: usize,
        /// Its schema name.
        name: String,
        /// The twin channel the map asked for.
        twin_channel: String,
        /// The twin's channels.
        available: String,
    },
    /// A wired reading has no entry in the map.
    #[error(
        "reading {reading} (sensor channel {channel} `{name}`) has no twin channel in the map; mapped readings: {mapped}"
    )]
    UnmappedReading {
        /// The firmware reading.
        reading: String,
        /// Schema index.
        channel: usize,
        /// Schema name.
        name: String,
        /// Readings the map covers.
        mapped: String,
    },
    /// The twin channel measures something else.
    #[error("twin channel `{twin_channel}` is in {found}, but reading {reading} needs {expected}")]
    WrongUnit {
        /// The twin channel.
        twin_channel: String,
        /// The firmware reading.
        reading: String,
        /// What the part measures.
        expected: String,
        /// What the twin channel is in.
        found: String,
    },
    /// The wiring asks for a reading the reference board has no part for.
    #[error(
        "sensor channel {channel} `{name}` is wired to {reading}, which the reference board has no part for; supported: {supported}"
    )]
    UnsupportedReading {
        /// Schema index.
        channel: usize,
        /// Schema name.
        name: String,
        /// The reading.
        reading: String,
        /// What the board offers.
        supported: String,
    },
    /// The wiring drives an output the reference board does not have.
    #[error(
        "actuator channel {channel} is wired to {output}, which the reference board does not have; supported: Motor(0), Motor(1), Led(Red), Led(Green), Led(Blue)"
    )]
    UnsupportedOutput {
        /// Schema index.
        channel: usize,
        /// The output.
        output: String,
    },
    /// The wiring does not fit the schema.
    #[error("the wiring does not fit the body schema: {detail}")]
    Wiring {
        /// The firmware's [`WiringError`](emergent_firmware::board::WiringError).
        detail: String,
    },
    /// A driver refused to start against its virtual part.
    #[error("the {part} driver failed to start: {detail}")]
    Boot {
        /// Which part.
        part: &'static str,
        /// The driver's error.
        detail: String,
    },
}
