//! Lines of the file: whole lines in slabs read side by side, and one line at a time.

use std::io::Read;
use std::ops::Range;

/// The lines of a slab of whole lines, split as [`Lines`] splits them: at `\n`, `\r\n` or a
/// lone `\r`; a last line without a terminator (the end of the file) is a line too.
pub(super) struct SlabLines<'a> {
    bytes: &'a [u8],
}

impl<'a> SlabLines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        SlabLines { bytes }
    }
}

impl<'a> Iterator for SlabLines<'a> {
    type Item = &'a [u8];

    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        if self.bytes.is_empty() {
            return None;
        }
        let bytes = self.bytes;
        match memchr::memchr2(b'\n', b'\r', bytes) {
            Some(i) => {
                let crlf = bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n');
                self.bytes = &bytes[i + if crlf { 2 } else { 1 }..];
                Some(&bytes[..i])
            }
            None => {
                self.bytes = &[];
                Some(bytes)
            }
        }
    }
}

/// The lines of a stream, read in large blocks into one buffer: a line ends at `\n`, `\r\n`
/// or a lone `\r` (as the CSV convention has it), and is handed out as a range of the buffer,
/// without its terminator, copied only when the buffer is compacted.
pub(super) struct Lines<R> {
    pub(super) reader: R,
    buffer: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    /// Bytes of the stream before the buffer's first.
    discarded: u64,
}

/// Bytes read at a time.
pub(super) const BLOCK_BYTES: usize = 256 * 1024;

impl<R: Read> Lines<R> {
    pub(crate) fn new(reader: R) -> Self {
        Lines {
            reader,
            buffer: vec![0; BLOCK_BYTES],
            start: 0,
            end: 0,
            eof: false,
            discarded: 0,
        }
    }

    /// Bytes of the stream handed out so far (lines and slabs consumed).
    pub(crate) fn position(&self) -> u64 {
        self.discarded + self.start as u64
    }

    /// Reads more bytes after what is buffered, moving the unread rest to the front first.
    fn fill(&mut self) -> std::io::Result<()> {
        if self.start > 0 {
            self.discarded += self.start as u64;
            self.buffer.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == self.buffer.len() {
            // A line longer than the buffer: the buffer grows with it.
            let len = self.buffer.len();
            self.buffer.resize(2 * len, 0);
        }
        loop {
            match self.reader.read(&mut self.buffer[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// The range of the next line in [`Self::line`], or `None` at the end of the stream.
    pub(crate) fn next_line(&mut self) -> std::io::Result<Option<Range<usize>>> {
        let mut searched = self.start;
        loop {
            let found = memchr::memchr2(b'\n', b'\r', &self.buffer[searched..self.end])
                .map(|i| searched + i);
            // Where to search again once more bytes are in.
            let resume = match found {
                // A `\r` last in the buffer may be the first half of `\r\n`: read on.
                Some(i) if self.buffer[i] == b'\r' && i + 1 == self.end && !self.eof => i,
                Some(i) => {
                    let line = self.start..i;
                    let crlf =
                        self.buffer[i] == b'\r' && i + 1 < self.end && self.buffer[i + 1] == b'\n';
                    self.start = i + if crlf { 2 } else { 1 };
                    return Ok(Some(line));
                }
                None if self.eof => {
                    if self.start == self.end {
                        return Ok(None);
                    }
                    let line = self.start..self.end;
                    self.start = self.end;
                    return Ok(Some(line));
                }
                None => self.end,
            };
            let offset = resume - self.start;
            self.fill()?;
            searched = self.start + offset;
        }
    }

    /// The bytes of a line [`Self::next_line`] handed out, until the next call.
    pub(crate) fn line(&self, range: Range<usize>) -> &[u8] {
        &self.buffer[range]
    }

    /// The range of the next run of whole lines of up to about `want` bytes, ending after a
    /// `\n` (or at the end of the stream: an empty range there); `None` where the buffer
    /// holds no `\n` to end one at. The range stays in the buffer until [`Self::consume`].
    pub(crate) fn next_slab(&mut self, want: usize) -> std::io::Result<Option<Range<usize>>> {
        if self.buffer.len() < 2 * want {
            self.buffer.resize(2 * want, 0);
        }
        while self.end - self.start < want && !self.eof {
            self.fill()?;
        }
        if self.eof {
            return Ok(Some(self.start..self.end));
        }
        let window = &self.buffer[self.start..self.end];
        Ok(memchr::memrchr(b'\n', window).map(|i| self.start..self.start + i + 1))
    }

    /// The bytes of a slab [`Self::next_slab`] handed out.
    pub(crate) fn slab(&self, range: Range<usize>) -> &[u8] {
        &self.buffer[range]
    }

    /// Marks everything up to `end` as read.
    pub(crate) fn consume(&mut self, end: usize) {
        self.start = end;
    }
}
