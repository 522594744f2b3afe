//! Checkpoints: the whole world plus the scene that made it, in one file that
//! is either complete and verified or refused.
//!
//! Layout: magic `BALLAST\0`, format version (u32 LE), payload length (u64 LE),
//! CRC-32 of the payload (u32 LE), payload: the postcard encoding of the
//! [`Checkpoint`], deflated. Floats are stored as their bits, so a resumed run
//! continues bitwise. Deflate because the encoding is mostly redundant (zero
//! contact histories of neighbours not touching, forces on members at rest),
//! and a long study saves every stage and every 50 000 steps.
//! Version 6 checkpoints (the same encoding, not deflated) are still read, so
//! states saved by the earlier program are not lost. Writing goes to a temporary
//! file in the same folder, synced, then renamed over the old checkpoint: a kill
//! at any moment leaves either the old or the new file, never a torn one.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use flate2::read::DeflateDecoder;
use flate2::write::DeflateEncoder;
use flate2::Compression;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::dem::World;

/// First bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"BALLAST\0";
/// Format version this program writes: the encoding deflated.
pub const VERSION: u32 = 7;
/// The earlier format, the same encoding not deflated, which this program
/// still reads.
pub const UNDEFLATED_VERSION: u32 = 6;
const HEADER: usize = 8 + 4 + 8 + 4;

/// Whether the file at `path` starts with the checkpoint header (so a
/// command given a file can tell a checkpoint from a scene).
pub fn is_checkpoint(path: &Path) -> bool {
    let mut magic = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok()
        && magic == MAGIC
}

/// What a checkpoint holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Program version that wrote it.
    pub program: String,
    /// The scene (TOML, `--set` values applied) the world was built from.
    pub scene: String,
    /// The world.
    pub world: World,
    /// Progress of the tamping cycle, in a tamping scene.
    pub cycle: Option<crate::tamping::CycleState>,
    /// Progress through the stages, in a scene with stages.
    pub stage: Option<crate::stages::StageState>,
}

/// Why a checkpoint cannot be written or read.
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// The file system refused.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Not a checkpoint at all.
    #[error("{path} is not a ballast checkpoint (it does not start with the checkpoint header)")]
    NotACheckpoint {
        /// File.
        path: PathBuf,
    },
    /// Written by a program with another format.
    #[error(
        "{path} is checkpoint format version {found}; this program reads versions {UNDEFLATED_VERSION} and {VERSION} only"
    )]
    Version {
        /// File.
        path: PathBuf,
        /// Version in the file.
        found: u32,
    },
    /// Shorter (or longer) than its header says.
    #[error("{path} is truncated or padded: the header announces {expected} payload bytes, the file has {found}")]
    Truncated {
        /// File.
        path: PathBuf,
        /// Payload bytes announced.
        expected: u64,
        /// Payload bytes present.
        found: u64,
    },
    /// The payload does not match its checksum.
    #[error("{path} is corrupted: its checksum does not match its contents")]
    Corrupt {
        /// File.
        path: PathBuf,
    },
    /// The payload passed the checksum but does not decode.
    #[error("{path} cannot be decoded: {message}")]
    Decode {
        /// File.
        path: PathBuf,
        /// Decoder's message.
        message: String,
    },
}

/// Encodes a checkpoint, header included.
pub fn encode(checkpoint: &Checkpoint) -> Vec<u8> {
    let encoded = postcard::to_allocvec(checkpoint).expect("a world always serialises");
    let mut deflater = DeflateEncoder::new(Vec::new(), Compression::fast());
    deflater
        .write_all(&encoded)
        .expect("deflating into memory cannot fail");
    let payload = deflater
        .finish()
        .expect("deflating into memory cannot fail");
    let mut bytes = Vec::with_capacity(HEADER + payload.len());
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    bytes
}

/// Decodes and verifies the bytes of a checkpoint read from `path`.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    let path = path.to_path_buf();
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(CheckpointError::NotACheckpoint { path });
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated {
            path,
            expected: 0,
            found: 0,
        });
    }
    let word = |at: usize, n: usize| {
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(&bytes[at..at + n]);
        u64::from_le_bytes(b)
    };
    let found = word(8, 4) as u32;
    if found != VERSION && found != UNDEFLATED_VERSION {
        return Err(CheckpointError::Version { path, found });
    }
    let expected = word(12, 8);
    let crc = word(20, 4) as u32;
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != expected {
        return Err(CheckpointError::Truncated {
            path,
            expected,
            found: payload.len() as u64,
        });
    }
    if crc32fast::hash(payload) != crc {
        return Err(CheckpointError::Corrupt { path });
    }
    let inflated = if found == VERSION {
        Some(inflate(payload).map_err(|e| CheckpointError::Decode {
            path: path.clone(),
            message: format!("its payload does not inflate ({e})"),
        })?)
    } else {
        None
    };
    let encoded = inflated.as_deref().unwrap_or(payload);
    let mut checkpoint: Checkpoint =
        postcard::from_bytes(encoded).map_err(|e| CheckpointError::Decode {
            path,
            message: e.to_string(),
        })?;
    // a checkpoint written before the kernels followed a stage's μ = 0 kept
    // the frictional one: the world runs the kernel its laws call for
    checkpoint.world.resolve_effects();
    Ok(checkpoint)
}

/// The encoding a version 7 payload deflates.
fn inflate(payload: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut encoded = Vec::new();
    DeflateDecoder::new(payload).read_to_end(&mut encoded)?;
    Ok(encoded)
}

/// Writes `checkpoint` to `path` atomically (temporary file, sync, rename).
pub fn write(path: &Path, checkpoint: &Checkpoint) -> Result<(), CheckpointError> {
    let io = |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut file = File::create(&tmp).map_err(io)?;
    file.write_all(&encode(checkpoint)).map_err(io)?;
    file.sync_all().map_err(io)?;
    drop(file);
    std::fs::rename(&tmp, path).map_err(io)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // make the rename itself durable; not every file system allows it
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Reads and verifies the checkpoint at `path`.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}
