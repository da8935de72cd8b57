//! Hostile ROS 2 bags (issue 33): every size a chunk declares is checked before it is
//! decompressed, the whole file's decompressed content is bounded, and a damaged or cut file is
//! an error that says where, never a hang, an abort or a panic. The bags are written by the MCAP
//! project's own Rust writer (the `mcap` crate), then damaged.

use std::io::Cursor;
use std::time::Instant;

use usde_sim::log::{Layout, Log, MAX_LOG_BYTES};

#[derive(serde::Serialize)]
struct JointState {
    stamp: (i32, u32),
    frame_id: String,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

fn joints() -> Vec<String> {
    vec!["joint_1".into(), "joint_2".into()]
}

/// A bag of `n` JointState messages at 1 kHz on `/joint_states` (the joints in another order,
/// a gripper among them), in chunks of `chunk` bytes compressed with `compression`, or in no
/// chunk.
fn bag(n: usize, compression: Option<mcap::Compression>, chunk: Option<u64>) -> Vec<u8> {
    let mut out = Vec::new();
    let mut w = mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(chunk)
        .use_chunks(chunk.is_some())
        .create(Cursor::new(&mut out))
        .unwrap();
    let schema = w
        .add_schema("sensor_msgs/msg/JointState", "ros2msg", b"")
        .unwrap();
    let channel = w
        .add_channel(schema, "/joint_states", "cdr", &Default::default())
        .unwrap();
    for i in 0..n {
        let ns = i as u64 * 1_000_000;
        let t = i as f64 * 1e-3;
        let m = JointState {
            stamp: ((ns / 1_000_000_000) as i32, (ns % 1_000_000_000) as u32),
            frame_id: String::new(),
            name: vec!["joint_2".into(), "gripper".into(), "joint_1".into()],
            position: vec![0.2 * t, 0.01, 0.1 * t],
            velocity: vec![0.2, 0.0, 0.1],
            effort: vec![0.5 + t, 0.0, 1.0 - t],
        };
        let data = cdr::serialize::<_, _, cdr::CdrLe>(&m, cdr::Infinite).unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: i as u32,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, &data).unwrap();
    }
    w.finish().unwrap();
    drop(w);
    out
}

fn open(bytes: &[u8]) -> Result<Log, String> {
    let started = Instant::now();
    let r = Log::open("run.mcap", bytes, &joints(), &Layout::default()).map_err(|e| e.to_string());
    // A malformed bag is answered at once (a hang here was the bug; the bound is loose).
    assert!(started.elapsed().as_secs() < 20, "{:?}", started.elapsed());
    r
}

/// A top-level record: where its opcode is, its opcode, its body.
fn records(bytes: &[u8]) -> Vec<(usize, u8, std::ops::Range<usize>)> {
    let mut at = 8;
    let mut out = Vec::new();
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((at, bytes[at], at + 9..at + 9 + len));
        if bytes[at] == 0x02 {
            break;
        }
        at += 9 + len;
    }
    out
}

/// A chunk's fields, to be written back changed.
struct Chunk {
    size: u64,
    crc: u32,
    compression: String,
    records: Vec<u8>,
}

fn chunk_of(body: &[u8]) -> Chunk {
    let u64_at = |i: usize| u64::from_le_bytes(body[i..i + 8].try_into().unwrap());
    let n = u32::from_le_bytes(body[28..32].try_into().unwrap()) as usize;
    let compression = String::from_utf8(body[32..32 + n].to_vec()).unwrap();
    let len = u64_at(32 + n) as usize;
    Chunk {
        size: u64_at(16),
        crc: u32::from_le_bytes(body[24..28].try_into().unwrap()),
        compression,
        records: body[40 + n..40 + n + len].to_vec(),
    }
}

/// `bytes` with the first chunk replaced by `edit` of it (the lengths around it rewritten).
fn with_first_chunk(bytes: &[u8], edit: impl Fn(&mut Chunk)) -> Vec<u8> {
    let (at, _, body) = records(bytes)
        .into_iter()
        .find(|r| r.1 == 0x06)
        .expect("a chunk");
    let mut c = chunk_of(&bytes[body.clone()]);
    edit(&mut c);
    let mut new = Vec::new();
    new.extend_from_slice(&bytes[body.start..body.start + 16]);
    new.extend_from_slice(&c.size.to_le_bytes());
    new.extend_from_slice(&c.crc.to_le_bytes());
    new.extend_from_slice(&(c.compression.len() as u32).to_le_bytes());
    new.extend_from_slice(c.compression.as_bytes());
    new.extend_from_slice(&(c.records.len() as u64).to_le_bytes());
    new.extend_from_slice(&c.records);
    let mut out = bytes[..at].to_vec();
    out.push(0x06);
    out.extend_from_slice(&(new.len() as u64).to_le_bytes());
    out.extend_from_slice(&new);
    out.extend_from_slice(&bytes[body.end..]);
    out
}

fn refused(bytes: &[u8], says: &str) {
    let e = open(bytes).unwrap_err();
    assert!(e.contains(says), "wanted `{says}`, got: {e}");
}

#[test]
fn a_bag_reads_alike_in_zstd_chunks_in_plain_chunks_and_in_none() {
    let n = 3000;
    let zstd = open(&bag(n, Some(mcap::Compression::Zstd), Some(4096))).unwrap();
    assert!(
        records(&bag(n, Some(mcap::Compression::Zstd), Some(4096)))
            .iter()
            .filter(|r| r.1 == 0x06)
            .count()
            > 10
    );
    assert_eq!(zstd.len(), n);
    assert_eq!(zstd.q[0][1000], 0.1 * 1.0);
    assert_eq!(zstd.q[1][1000], 0.2 * 1.0);
    assert_eq!(zstd.tau[0][2000], 1.0 - 2.0);
    assert_eq!(zstd.qd.as_ref().unwrap()[1][5], 0.2);
    assert!((zstd.t[n - 1] - (n - 1) as f64 * 1e-3).abs() < 1e-12);
    for other in [
        bag(n, None, Some(4096)),
        bag(n, Some(mcap::Compression::Zstd), Some(1 << 20)),
        bag(n, None, None),
    ] {
        assert_eq!(open(&other).unwrap(), zstd);
    }
}

#[test]
fn a_chunk_whose_declared_size_is_wrong_is_refused_at_once() {
    let good = bag(2000, Some(mcap::Compression::Zstd), Some(8192));
    let size = chunk_of(&good[records(&good).into_iter().find(|r| r.1 == 0x06).unwrap().2]).size;
    for declared in [size + 1, size - 1, size * 2, size / 2, 1, 0, size + 4096] {
        let bad = with_first_chunk(&good, |c| c.size = declared);
        refused(&bad, "zstd frame");
    }
    // Beyond the whole file's budget: refused before anything is inflated.
    for declared in [MAX_LOG_BYTES + 1, 1 << 40, u64::MAX] {
        let bad = with_first_chunk(&good, |c| c.size = declared);
        refused(&bad, "beyond the 1 GiB a log may hold in all");
    }
    // The same for a plain chunk: its declared size is its records' length.
    let plain = bag(2000, None, Some(8192));
    for declared in [1, 100, 1 << 40] {
        let bad = with_first_chunk(&plain, |c| c.size = declared);
        let e = open(&bad).unwrap_err();
        assert!(e.contains("declares"), "{e}");
    }
}

#[test]
fn a_zstd_bomb_is_stopped_by_the_declared_size_and_the_budget() {
    let good = bag(500, Some(mcap::Compression::Zstd), Some(8192));
    // 32 frames of 64 MiB of zeros: 2 GiB inflated from a few kB.
    let zeros = vec![0_u8; 64 << 20];
    let frame = zstd::bulk::compress(&zeros, 1).unwrap();
    let bomb: Vec<u8> = (0..32).flat_map(|_| frame.iter().copied()).collect();
    assert!(bomb.len() < 1 << 20);
    for declared in [1000, 64 << 20, 1 << 30] {
        let bad = with_first_chunk(&good, |c| {
            c.records = bomb.clone();
            c.size = declared;
            c.crc = 0;
        });
        refused(&bad, "zstd frame does not inflate into");
    }
    let bad = with_first_chunk(&good, |c| {
        c.records = bomb.clone();
        c.size = 2 << 30;
    });
    refused(&bad, "beyond the 1 GiB");
}

#[test]
fn damaged_bags_are_errors_that_say_where() {
    let good = bag(300, Some(mcap::Compression::Zstd), Some(2048));
    refused(
        &with_first_chunk(&good, |c| c.crc ^= 1),
        "do not match its CRC",
    );
    refused(
        &with_first_chunk(&good, |c| c.compression = "lz4".into()),
        "its compression is `lz4`",
    );
    refused(
        &with_first_chunk(&good, |c| c.records.truncate(c.records.len() / 2)),
        "the chunk at byte",
    );
    // A record's length beyond the file.
    let (at, _, _) = records(&good)[1];
    let mut bad = good.clone();
    bad[at + 1..at + 9].copy_from_slice(&(1_u64 << 40).to_le_bytes());
    refused(&bad, "declares 1099511627776 bytes");
    // No footer, or cut anywhere: an error, never a panic.
    let footer = records(&good).into_iter().find(|r| r.1 == 0x02).unwrap().0;
    refused(&good[..footer], "no footer record");
    for n in (8..good.len()).step_by(7) {
        assert!(open(&good[..n]).is_err(), "cut at {n}");
    }
    // Every byte flipped in turn (a stride over the file): an answer or an error, at once.
    for i in (8..good.len()).step_by(3) {
        let mut bad = good.clone();
        bad[i] ^= 0xA5;
        let _ = open(&bad);
    }
}

/// The bag fuzzer's seeds (fuzz/corpus/log_bag) are this file's bags: zstd chunks, plain
/// chunks and none (`USDE_BLESS=1` writes them).
#[test]
fn the_bag_fuzzer_seeds_are_these_bags() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/log_bag");
    let seeds = [
        (
            "zstd-chunks.mcap",
            bag(200, Some(mcap::Compression::Zstd), Some(2048)),
        ),
        ("plain-chunks.mcap", bag(60, None, Some(2048))),
        ("no-chunks.mcap", bag(40, None, None)),
    ];
    for (name, bytes) in seeds {
        let path = dir.join(name);
        if std::env::var_os("USDE_BLESS").is_some() {
            std::fs::write(&path, &bytes).unwrap();
        }
        let committed = std::fs::read(&path).unwrap();
        assert!(
            committed.len() < 65536,
            "{name}: beyond the fuzzer's -max_len"
        );
        assert_eq!(open(&committed).unwrap(), open(&bytes).unwrap(), "{name}");
    }
}
