//! The sweep journal: an append-only file of records, each framed as
//! `[u32 LE payload length][u32 LE CRC32 of payload][bincode payload]`, after an 8-byte
//! magic header. A record counts only once [`JournalWriter::sync`] returned (fsync).
//!
//! A crash (power cut, SIGKILL mid-write) can only tear the *last* frame. On resume,
//! [`recover`] reads all complete frames and cuts a torn tail off the file; a bad frame
//! that is followed by further bytes cannot come from a torn append and is reported as
//! corruption instead of being skipped, so a journal is never silently mis-read.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Identifies a wheelwear journal, format version 1.
pub const MAGIC: &[u8; 8] = b"WWJRNL01";
/// Frame header: payload length and CRC32, both u32 little-endian.
const FRAME_HEADER_BYTES: usize = 8;
/// Largest payload accepted when reading; a larger length field is garbage (a sample with
/// snapshots is well under 1 MiB).
const MAX_RECORD_BYTES: u32 = 64 << 20;

#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    #[error("journal {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a wheelwear journal (bad magic header)")]
    BadMagic { path: PathBuf },
    #[error(
        "journal {path}: record at byte {offset} is corrupt ({why}) but more data follows; \
         refusing to guess (not a torn tail)"
    )]
    Corrupt {
        path: PathBuf,
        offset: u64,
        why: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> JournalError + '_ {
    move |source| JournalError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// What a journal holds.
#[derive(Debug)]
pub struct JournalContents<T> {
    /// The complete records, in file order.
    pub records: Vec<T>,
    /// Length of the valid prefix of the file, bytes.
    pub valid_bytes: u64,
    /// Bytes of a torn last frame after the valid prefix (0 if the file ended cleanly).
    pub torn_bytes: u64,
}

/// Frames one record.
pub fn frame<T: Serialize>(record: &T) -> Vec<u8> {
    // Encoding serde data into a Vec cannot fail.
    let payload =
        bincode::serde::encode_to_vec(record, bincode::config::standard()).unwrap_or_default();
    let mut out = Vec::with_capacity(FRAME_HEADER_BYTES + payload.len());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Parses a journal image (the whole file).
pub fn parse<T: DeserializeOwned>(
    path: &Path,
    bytes: &[u8],
) -> Result<JournalContents<T>, JournalError> {
    if bytes.len() < MAGIC.len() {
        // A journal whose header write was torn holds no record.
        if MAGIC.starts_with(bytes) {
            return Ok(JournalContents {
                records: Vec::new(),
                valid_bytes: 0,
                torn_bytes: bytes.len() as u64,
            });
        }
        return Err(JournalError::BadMagic {
            path: path.to_path_buf(),
        });
    }
    if &bytes[..MAGIC.len()] != MAGIC {
        return Err(JournalError::BadMagic {
            path: path.to_path_buf(),
        });
    }
    let mut records = Vec::new();
    let mut pos = MAGIC.len();
    while pos < bytes.len() {
        let rest = &bytes[pos..];
        let bad = |why: String, frame_end: usize| {
            if frame_end >= bytes.len() {
                Ok(())
            } else {
                Err(JournalError::Corrupt {
                    path: path.to_path_buf(),
                    offset: pos as u64,
                    why,
                })
            }
        };
        if rest.len() < FRAME_HEADER_BYTES {
            break; // torn frame header
        }
        let len = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let crc = u32::from_le_bytes([rest[4], rest[5], rest[6], rest[7]]);
        if len > MAX_RECORD_BYTES {
            // A garbage length at the very end is a torn header; anywhere else corruption.
            bad(format!("length field {len}"), bytes.len())?;
            break;
        }
        let end = FRAME_HEADER_BYTES + len as usize;
        if rest.len() < end {
            break; // torn payload
        }
        let payload = &rest[FRAME_HEADER_BYTES..end];
        if crc32fast::hash(payload) != crc {
            bad("checksum mismatch".into(), pos + end)?;
            break;
        }
        match bincode::serde::decode_from_slice::<T, _>(payload, bincode::config::standard()) {
            Ok((record, used)) if used == payload.len() => records.push(record),
            Ok(_) => {
                bad("record shorter than its frame".into(), pos + end)?;
                break;
            }
            Err(e) => {
                // A checksummed frame that does not decode is a format mismatch, never torn.
                return Err(JournalError::Corrupt {
                    path: path.to_path_buf(),
                    offset: pos as u64,
                    why: format!("undecodable record: {e}"),
                });
            }
        }
        pos += end;
    }
    Ok(JournalContents {
        records,
        valid_bytes: pos as u64,
        torn_bytes: (bytes.len() - pos) as u64,
    })
}

/// Reads a journal without modifying it (for `status`). A missing file is empty.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<JournalContents<T>, JournalError> {
    let mut bytes = Vec::new();
    match File::open(path) {
        Ok(mut f) => {
            f.read_to_end(&mut bytes).map_err(io_err(path))?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(JournalContents {
                records: Vec::new(),
                valid_bytes: 0,
                torn_bytes: 0,
            });
        }
        Err(e) => return Err(io_err(path)(e)),
    }
    parse(path, &bytes)
}

/// Reads a journal and cuts a torn last frame off the file, so appending can go on.
pub fn recover<T: DeserializeOwned>(path: &Path) -> Result<JournalContents<T>, JournalError> {
    let contents = read::<T>(path)?;
    if contents.torn_bytes > 0 {
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_err(path))?;
        f.set_len(contents.valid_bytes).map_err(io_err(path))?;
        f.sync_all().map_err(io_err(path))?;
    }
    Ok(contents)
}

/// Appends records; call [`JournalWriter::sync`] before any of them counts as done.
pub struct JournalWriter {
    file: File,
    path: PathBuf,
}

impl JournalWriter {
    /// Opens a journal for appending, creating it (with its header) if missing. Run
    /// [`recover`] first on an existing journal.
    pub fn open(path: &Path) -> Result<Self, JournalError> {
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .read(true)
            .open(path)
            .map_err(io_err(path))?;
        let len = file.metadata().map_err(io_err(path))?.len();
        if len == 0 {
            file.write_all(MAGIC).map_err(io_err(path))?;
            file.sync_all().map_err(io_err(path))?;
        }
        Ok(Self {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Writes one framed record (in a single `write` call, so a crash tears at most it).
    pub fn append<T: Serialize>(&mut self, record: &T) -> Result<(), JournalError> {
        self.file
            .write_all(&frame(record))
            .map_err(io_err(&self.path))
    }

    /// Makes every appended record durable (fsync of data).
    pub fn sync(&mut self) -> Result<(), JournalError> {
        self.file.sync_data().map_err(io_err(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A journal path in a fresh directory, removed when the guard drops.
    fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
        let (dir, path) = crate::scratch::scratch_dir(&format!("journal-{name}"));
        (dir, path.join("journal.bin"))
    }

    fn write(path: &Path, records: &[(u64, String)]) {
        let mut w = JournalWriter::open(path).unwrap();
        for r in records {
            w.append(r).unwrap();
        }
        w.sync().unwrap();
    }

    fn records() -> Vec<(u64, String)> {
        (0..5).map(|i| (i, format!("sample {i}"))).collect()
    }

    #[test]
    fn appended_records_read_back_in_order() {
        let (_dir, path) = scratch("order");
        write(&path, &records());
        let c = read::<(u64, String)>(&path).unwrap();
        assert_eq!(c.records, records());
        assert_eq!(c.torn_bytes, 0);
    }

    #[test]
    fn torn_last_record_is_discarded_for_every_cut_length() {
        let (_dir, path) = scratch("torn");
        write(&path, &records());
        let full = std::fs::read(&path).unwrap();
        let last_frame = frame(&records()[4]).len();
        // Cut anywhere inside the last frame: the first four records survive exactly.
        for cut in 1..last_frame {
            let c = parse::<(u64, String)>(&path, &full[..full.len() - cut]).unwrap();
            assert_eq!(c.records, records()[..4], "cut {cut}");
            assert_eq!(c.valid_bytes as usize, full.len() - last_frame);
        }
    }

    #[test]
    fn recover_truncates_the_torn_tail_so_appends_continue_cleanly() {
        let (_dir, path) = scratch("recover");
        write(&path, &records());
        let len = std::fs::metadata(&path).unwrap().len();
        OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(len - 3)
            .unwrap();
        let c = recover::<(u64, String)>(&path).unwrap();
        assert_eq!(c.records.len(), 4);
        assert_eq!(c.torn_bytes, frame(&records()[4]).len() as u64 - 3);
        write(&path, &[(9, "redone".into())]);
        let again = read::<(u64, String)>(&path).unwrap();
        assert_eq!(again.records.len(), 5);
        assert_eq!(again.records[4], (9, "redone".to_string()));
        assert_eq!(again.torn_bytes, 0);
    }

    #[test]
    fn flipped_byte_in_last_record_fails_its_checksum_and_is_dropped() {
        let (_dir, path) = scratch("flip-last");
        write(&path, &records());
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        bytes[n - 2] ^= 0x40;
        let c = parse::<(u64, String)>(&path, &bytes).unwrap();
        assert_eq!(c.records, records()[..4]);
    }

    #[test]
    fn corruption_before_the_tail_is_an_error_not_a_silent_truncation() {
        let (_dir, path) = scratch("flip-mid");
        write(&path, &records());
        let mut bytes = std::fs::read(&path).unwrap();
        // Last byte of the first record's payload.
        let first_end = MAGIC.len() + frame(&records()[0]).len();
        bytes[first_end - 1] ^= 0x01;
        let err = parse::<(u64, String)>(&path, &bytes).unwrap_err();
        assert!(
            matches!(err, JournalError::Corrupt { offset: 8, .. }),
            "{err}"
        );
    }

    #[test]
    fn foreign_file_is_refused() {
        let (_dir, path) = scratch("magic");
        std::fs::write(&path, b"y_mm,z_mm\n0,0\n").unwrap();
        assert!(matches!(
            read::<(u64, String)>(&path),
            Err(JournalError::BadMagic { .. })
        ));
    }
}
