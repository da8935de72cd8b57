//! The MCAP container (<https://mcap.dev/spec>), read with every length checked against the
//! bytes it claims before anything is allocated or decompressed.
//!
//! Only what a log of `JointState` needs is read: schemas (their name), channels (topic,
//! message encoding, schema) and messages, at the top level or inside chunks; every other record
//! is skipped by its length. A chunk's `uncompressed_size` is checked against what is left of a
//! budget of [`MAX_LOG_BYTES`](super::MAX_LOG_BYTES) for the whole file before its zstd frame is
//! inflated into exactly that many bytes (a frame that inflates to more, or to less, is refused),
//! and its CRC is checked where the writer computed one. The `mcap` crate's reader is not used
//! here: it allocates and decompresses what a record declares, and loops on a chunk whose
//! declared size is wrong.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::ops::Range;

use super::MAX_LOG_BYTES;

/// The first and last bytes of every MCAP file.
pub const MAGIC: &[u8] = b"\x89MCAP0\r\n";

const FOOTER: u8 = 0x02;
const SCHEMA: u8 = 0x03;
const CHANNEL: u8 = 0x04;
const MESSAGE: u8 = 0x05;
const CHUNK: u8 = 0x06;

/// A channel: its topic, its messages' encoding and its schema's name (empty without one).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub topic: String,
    pub encoding: String,
    pub schema: String,
}

/// One message: its channel, its log time \[ns\] and where its data are.
#[derive(Debug, Clone, Copy)]
pub struct Message {
    pub channel: u16,
    pub log_time: u64,
    block: usize,
    start: usize,
    end: usize,
}

/// A bag's channels and messages, in file order; the messages' data borrow the file or a
/// decompressed chunk.
pub struct Bag<'a> {
    blocks: Vec<Cow<'a, [u8]>>,
    pub channels: BTreeMap<u16, Channel>,
    pub messages: Vec<Message>,
}

impl Bag<'_> {
    /// A message's serialized data.
    pub fn data(&self, m: &Message) -> &[u8] {
        &self.blocks[m.block][m.start..m.end]
    }
}

/// Reads a little-endian field, naming it when the record ends first.
struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
    record: &'static str,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = (self.bytes.len() - self.at) as u64;
        if n > left {
            return Err(format!(
                "a {} record's `{what}` needs {n} bytes, {left} are left in it",
                self.record
            ));
        }
        let b = &self.bytes[self.at..self.at + n as usize];
        self.at += n as usize;
        Ok(b)
    }
    fn int<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let b = self.take(N as u64, what)?;
        Ok(b.try_into().unwrap_or([0; N]))
    }
    fn u16(&mut self, what: &str) -> Result<u16, String> {
        self.int(what).map(u16::from_le_bytes)
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.int(what).map(u32::from_le_bytes)
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        self.int(what).map(u64::from_le_bytes)
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)?;
        let b = self.take(u64::from(n), what)?;
        String::from_utf8(b.to_vec())
            .map_err(|_| format!("a {} record's `{what}` is not UTF-8", self.record))
    }
    fn rest(&self) -> Range<usize> {
        self.at..self.bytes.len()
    }
}

/// Splits `bytes[at..]` into records (opcode, body range), each length checked.
fn records(
    bytes: &[u8],
    mut at: usize,
) -> impl Iterator<Item = Result<(u8, Range<usize>), String>> + '_ {
    std::iter::from_fn(move || {
        if at >= bytes.len() {
            return None;
        }
        let head = bytes.get(at..at + 9).ok_or_else(|| {
            format!(
                "it ends inside a record's opcode and length at byte {at} (a recording cut short?)"
            )
        });
        let record = head.and_then(|h| {
            let op = h[0];
            let len = u64::from_le_bytes(h[1..9].try_into().unwrap_or([0; 8]));
            let left = (bytes.len() - at - 9) as u64;
            if len > left {
                return Err(format!(
                    "the record at byte {at} declares {len} bytes, {left} are left in the file \
                     (a recording cut short?)"
                ));
            }
            let body = at + 9..at + 9 + len as usize;
            at = body.end;
            Ok((op, body))
        });
        if record.is_err() {
            at = bytes.len();
        }
        Some(record)
    })
}

/// Reads the channels and messages of an MCAP file. Errors say what is wrong and where.
pub fn read(bytes: &[u8]) -> Result<Bag<'_>, String> {
    if !bytes.starts_with(MAGIC) {
        return Err("it does not start with MCAP's magic bytes".into());
    }
    let mut bag = Bag {
        blocks: vec![Cow::Borrowed(bytes)],
        channels: BTreeMap::new(),
        messages: Vec::new(),
    };
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut budget = MAX_LOG_BYTES;
    let mut footer = None;
    for r in records(bytes, MAGIC.len()) {
        let (op, body) = r?;
        if op == FOOTER {
            footer = Some(body.end);
            break;
        }
        if op != CHUNK {
            take(&mut bag, &mut schemas, 0, op, body)?;
            continue;
        }
        let content = unpack(&bytes[body.clone()], body.start, &mut budget)?;
        let block = match content {
            Unpacked::Stored(range) => {
                let start = body.start + range.start;
                Cow::Borrowed(&bytes[start..body.start + range.end])
            }
            Unpacked::Inflated(v) => Cow::Owned(v),
        };
        bag.blocks.push(block);
        let index = bag.blocks.len() - 1;
        let list: Vec<(u8, Range<usize>)> = records(&bag.blocks[index], 0)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("in the chunk at byte {}: {e}", body.start - 9))?;
        for (op, inner) in list {
            if op == CHUNK {
                return Err(format!(
                    "the chunk at byte {} holds a chunk",
                    body.start - 9
                ));
            }
            take(&mut bag, &mut schemas, index, op, inner)
                .map_err(|e| format!("in the chunk at byte {}: {e}", body.start - 9))?;
        }
    }
    let end = footer.ok_or("it has no footer record (a recording cut short?)")?;
    if !bytes[end..].starts_with(MAGIC) {
        return Err("it does not end with MCAP's magic bytes after its footer".into());
    }
    Ok(bag)
}

/// Keeps a schema's name, a channel or a message found in `bag.blocks[block][body]`.
fn take(
    bag: &mut Bag<'_>,
    schemas: &mut BTreeMap<u16, String>,
    block: usize,
    op: u8,
    body: Range<usize>,
) -> Result<(), String> {
    let offset = body.start;
    let bytes = &bag.blocks[block][body];
    match op {
        SCHEMA => {
            let mut f = Fields {
                bytes,
                at: 0,
                record: "Schema",
            };
            let id = f.u16("id")?;
            let name = f.string("name")?;
            schemas.insert(id, name);
        }
        CHANNEL => {
            let mut f = Fields {
                bytes,
                at: 0,
                record: "Channel",
            };
            let id = f.u16("id")?;
            let schema_id = f.u16("schema_id")?;
            let topic = f.string("topic")?;
            let encoding = f.string("message_encoding")?;
            let schema = match schema_id {
                0 => String::new(),
                s => schemas.get(&s).cloned().ok_or_else(|| {
                    format!(
                        "channel {id} (`{topic}`) names schema {s}, which comes nowhere before it"
                    )
                })?,
            };
            bag.channels.insert(
                id,
                Channel {
                    topic,
                    encoding,
                    schema,
                },
            );
        }
        MESSAGE => {
            let mut f = Fields {
                bytes,
                at: 0,
                record: "Message",
            };
            let channel = f.u16("channel_id")?;
            f.u32("sequence")?;
            let log_time = f.u64("log_time")?;
            f.u64("publish_time")?;
            if !bag.channels.contains_key(&channel) {
                return Err(format!(
                    "a message on channel {channel}, which no Channel record before it defines"
                ));
            }
            let data = f.rest();
            bag.messages.push(Message {
                channel,
                log_time,
                block,
                start: offset + data.start,
                end: offset + data.end,
            });
        }
        _ => {}
    }
    Ok(())
}

/// A chunk's records: where they lie in the chunk's body, or inflated.
enum Unpacked {
    Stored(Range<usize>),
    Inflated(Vec<u8>),
}

/// Checks a chunk's header against its body and the budget, and gives its records.
fn unpack(body: &[u8], at: usize, budget: &mut u64) -> Result<Unpacked, String> {
    let mut f = Fields {
        bytes: body,
        at: 0,
        record: "Chunk",
    };
    let fail = |e: String| format!("the chunk at byte {}: {e}", at - 9);
    f.u64("message_start_time").map_err(fail)?;
    f.u64("message_end_time").map_err(fail)?;
    let size = f.u64("uncompressed_size").map_err(fail)?;
    let crc = f.u32("uncompressed_crc").map_err(fail)?;
    let compression = f.string("compression").map_err(fail)?;
    let n = f.u64("records").map_err(fail)?;
    let start = f.at;
    let records = f.take(n, "records").map_err(fail)?;
    if size > *budget {
        return Err(fail(format!(
            "it declares {size} bytes uncompressed, beyond the {} GiB a log may hold in all",
            MAX_LOG_BYTES >> 30
        )));
    }
    *budget -= size;
    let check = |content: &[u8]| {
        if crc != 0 && crc32fast::hash(content) != crc {
            return Err(fail(
                "its records do not match its CRC (a damaged file)".into(),
            ));
        }
        Ok(())
    };
    match compression.as_str() {
        "" => {
            if n != size {
                return Err(fail(format!(
                    "it is not compressed, yet declares {size} bytes uncompressed for {n} bytes \
                     of records"
                )));
            }
            check(records)?;
            Ok(Unpacked::Stored(start..start + n as usize))
        }
        "zstd" => {
            // Inflated into at most `size` bytes: a frame holding more is an error, not a
            // larger buffer.
            let v = zstd::bulk::decompress(records, size as usize).map_err(|e| {
                fail(format!(
                    "its zstd frame does not inflate into the {size} bytes it declares: {e}"
                ))
            })?;
            if v.len() as u64 != size {
                return Err(fail(format!(
                    "its zstd frame inflates to {} bytes, it declares {size}",
                    v.len()
                )));
            }
            check(&v)?;
            Ok(Unpacked::Inflated(v))
        }
        other => Err(fail(format!(
            "its compression is `{other}`; usde reads uncompressed and zstd chunks (`mcap \
             compress --compression zstd` rewrites a bag so)"
        ))),
    }
}
