//! Text to the host over semihosting, a line at a time (one host call per line, not per piece).

use core::fmt;

use cortex_m_semihosting::hio;

#[derive(Clone, Copy)]
enum Stream {
    Stdout,
    Stderr,
}

/// A line buffer that goes to the host's stdout or stderr when dropped. A line longer than the
/// buffer (the bench's JSON) goes out in several host calls, never cut.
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

impl Line {
    /// Sends what the buffer holds to the host and empties it.
    fn flush(&mut self) {
        let stream = match self.stream {
            Stream::Stdout => hio::hstdout(),
            Stream::Stderr => hio::hstderr(),
        };
        if let (Ok(mut s), Some(bytes)) = (stream, self.buf.get(..self.len)) {
            let _ = s.write_all(bytes);
        }
        self.len = 0;
    }
}

impl fmt::Write for Line {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let mut rest = s.as_bytes();
        while !rest.is_empty() {
            if self.len == self.buf.len() {
                self.flush();
            }
            let n = rest.len().min(self.buf.len() - self.len);
            let (Some(dst), Some((src, tail))) = (
                self.buf.get_mut(self.len..self.len + n),
                rest.split_at_checked(n),
            ) else {
                return Err(fmt::Error);
            };
            dst.copy_from_slice(src);
            self.len += n;
            rest = tail;
        }
        Ok(())
    }
}

impl Drop for Line {
    fn drop(&mut self) {
        self.flush();
    }
}

/// A name written as it is: `Display` of a `str` goes through `Formatter::pad` (width and
/// precision), 0.6 KiB of core linked for nothing.
pub struct Name(pub &'static str);

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}
