//! Record framing and field parsing: [`frame`] finds a record's opcode and body (or how the file
//! is cut short), [`Fields`] reads the little-endian fields of a body, each read checked
//! against the body's end.

use std::collections::BTreeMap;
use std::ops::Range;

use super::{record_name, Problem};

/// Reads little-endian fields of one record body.
pub(super) struct Fields<'a> {
    body: &'a [u8],
    pub(super) pos: usize,
    record: &'static str,
}

impl<'a> Fields<'a> {
    #[inline]
    pub(super) fn new(body: &'a [u8], record: &'static str) -> Self {
        Self {
            body,
            pos: 0,
            record,
        }
    }

    pub(super) fn bad(&self, reason: impl Into<String>) -> Problem {
        Problem::Malformed {
            record: self.record,
            reason: reason.into(),
        }
    }

    #[inline]
    pub(super) fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], Problem> {
        match self.pos.checked_add(n).filter(|&e| e <= self.body.len()) {
            Some(end) => {
                let s = &self.body[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(self.past_end(field)),
        }
    }

    #[cold]
    fn past_end(&self, field: &str) -> Problem {
        self.bad(format!("field `{field}` runs past the end of the record"))
    }

    #[inline]
    pub(super) fn u16(&mut self, field: &str) -> Result<u16, Problem> {
        let b = self.take(2, field)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    #[inline]
    pub(super) fn u32(&mut self, field: &str) -> Result<u32, Problem> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    #[inline]
    pub(super) fn u64(&mut self, field: &str) -> Result<u64, Problem> {
        let b = self.take(8, field)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    pub(super) fn len_u32(&mut self, field: &str) -> Result<usize, Problem> {
        Ok(self.u32(field)? as usize)
    }

    pub(super) fn len_u64(&mut self, field: &str) -> Result<usize, Problem> {
        let n = self.u64(field)?;
        usize::try_from(n).map_err(|_| self.bad(format!("field `{field}` is too long ({n})")))
    }

    pub(super) fn string(&mut self, field: &str) -> Result<String, Problem> {
        let n = self.len_u32(field)?;
        let b = self.take(n, field)?;
        std::str::from_utf8(b)
            .map(str::to_owned)
            .map_err(|_| self.bad(format!("field `{field}` is not UTF-8")))
    }

    /// A `Map<string, string>`: byte length, then key/value pairs.
    pub(super) fn string_map(&mut self, field: &str) -> Result<BTreeMap<String, String>, Problem> {
        let n = self.len_u32(field)?;
        let body = self.take(n, field)?;
        let mut inner = Fields::new(body, self.record);
        let mut map = BTreeMap::new();
        while inner.pos < body.len() {
            let k = inner.string(field)?;
            let v = inner.string(field)?;
            if map.insert(k, v).is_some() {
                return Err(self.bad(format!("field `{field}` repeats a key")));
            }
        }
        Ok(map)
    }

    /// Byte range (within the body) of the next `n` bytes.
    pub(super) fn range(&mut self, n: usize, field: &str) -> Result<Range<usize>, Problem> {
        let start = self.pos;
        self.take(n, field)?;
        Ok(start..self.pos)
    }

    pub(super) fn end(&self) -> Result<(), Problem> {
        if self.pos == self.body.len() {
            Ok(())
        } else {
            Err(self.bad(format!(
                "{} unexpected bytes at the end of the record",
                self.body.len() - self.pos
            )))
        }
    }
}

/// One framed record: opcode, body range (in `bytes`), and the offset just past it.
pub(super) struct Frame {
    pub(super) opcode: u8,
    pub(super) body: Range<usize>,
}

/// Frame the record at `pos` of `bytes` (which ends at `limit`).
#[inline]
pub(super) fn frame(bytes: &[u8], pos: usize, limit: usize) -> Result<Frame, Problem> {
    let available = (limit - pos) as u64;
    if available < 9 {
        let record = bytes.get(pos).map_or("unknown", |&o| record_name(o));
        return Err(Problem::Truncated {
            record,
            needed: 9,
            available,
        });
    }
    let opcode = bytes[pos];
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[pos + 1..pos + 9]);
    let len = u64::from_le_bytes(len);
    let needed = len.saturating_add(9);
    if needed > available {
        return Err(Problem::Truncated {
            record: record_name(opcode),
            needed,
            available,
        });
    }
    let start = pos + 9;
    Ok(Frame {
        opcode,
        body: start..start + len as usize,
    })
}
