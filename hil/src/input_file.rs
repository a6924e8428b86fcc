//! Files the rig reads from outside (scenarios, sweeps, dock designs,
//! lives, rows), read with a size cap: a huge or endless file (a path to
//! `/dev/zero`, a log given by mistake) is refused with its size and the
//! cap, never read until memory runs out.

use std::io::{ErrorKind, Read};
use std::path::Path;

/// Cap on a text input (a scenario, a sweep, a dock design): far above
/// any real one (the shipped ones are under 10 KiB).
pub const TEXT_CAP_BYTES: u64 = 1 << 20;

/// Cap on a binary input (a life-state file, a sweep row): far above the
/// largest life-state blob and any row.
pub const BINARY_CAP_BYTES: u64 = 16 << 20;

/// Reads at most `cap` bytes of `path`; a longer file is an
/// [`ErrorKind::InvalidData`] error saying so.
pub fn read(path: &Path, cap: u64) -> std::io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(cap + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(std::io::Error::new(
            ErrorKind::InvalidData,
            format!("larger than the {cap} bytes the rig reads from such a file"),
        ));
    }
    Ok(bytes)
}

/// [`read`] of a UTF-8 text file capped at [`TEXT_CAP_BYTES`].
pub fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read(path, TEXT_CAP_BYTES)?)
        .map_err(|e| std::io::Error::new(ErrorKind::InvalidData, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_endless_file_is_refused_at_the_cap_not_read_forever() {
        let e = read(Path::new("/dev/zero"), 4096).expect_err("refused");
        assert_eq!(e.kind(), ErrorKind::InvalidData);
        assert!(e.to_string().contains("4096 bytes"), "{e}");
    }

    #[test]
    fn a_file_at_the_cap_reads_whole_and_one_byte_more_is_refused() {
        let dir = tempfile::tempdir().expect("a temp dir");
        let path = dir.path().join("f");
        std::fs::write(&path, [7u8; 100]).expect("write");
        assert_eq!(read(&path, 100).expect("at the cap").len(), 100);
        assert!(read(&path, 99).is_err());
    }

    #[test]
    fn text_that_is_not_utf8_is_an_error() {
        let dir = tempfile::tempdir().expect("a temp dir");
        let path = dir.path().join("f.toml");
        std::fs::write(&path, [0xff, 0xfe, b'a']).expect("write");
        assert_eq!(
            read_text(&path).expect_err("refused").kind(),
            ErrorKind::InvalidData
        );
    }
}
