//! Text to the host over semihosting, a line at a time (one host call per line, not per piece).

use core::fmt;

use cortex_m_semihosting::hio;

#[derive(Clone, Copy)]
enum Stream {
    Stdout,
    Stderr,
}

/// A line buffer that goes to the host's stdout or stderr when dropped. Text beyond its
/// capacity is cut (the longest line, with bits of 16 features, is about 250 bytes).
pub struct Line {
    buf: [u8; 512],
    len: usize,
    stream: Stream,
}

impl Line {
    /// A line for the host's standard output.
    pub fn stdout() -> Self {
        Line {
            buf: [0; 512],
            len: 0,
            stream: Stream::Stdout,
        }
    }

    /// A line for the host's standard error.
    pub fn stderr() -> Self {
        Line {
            stream: Stream::Stderr,
            ..Line::stdout()
        }
    }
}

impl fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.buf.len() - self.len;
        let n = s.len().min(room);
        let (Some(dst), Some(src)) = (
            self.buf.get_mut(self.len..self.len + n),
            s.as_bytes().get(..n),
        ) else {
            return Err(fmt::Error);
        };
        dst.copy_from_slice(src);
        self.len += n;
        if n < s.len() { Err(fmt::Error) } else { Ok(()) }
    }
}

impl Drop for Line {
    fn drop(&mut self) {
        let stream = match self.stream {
            Stream::Stdout => hio::hstdout(),
            Stream::Stderr => hio::hstderr(),
        };
        if let (Ok(mut s), Some(bytes)) = (stream, self.buf.get(..self.len)) {
            let _ = s.write_all(bytes);
        }
    }
}
