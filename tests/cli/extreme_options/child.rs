//! The child's stderr on a pseudo-terminal (so that it draws its progress bar) and its text.

use std::io::Read;
use std::os::fd::FromRawFd;

/// A terminal's text as lines: escape sequences (`ESC [ ... letter`) dropped, a carriage
/// return a line break (a progress bar redrawn in place, then the error line).
pub(super) fn plain(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\u{1b}' => {
                if chars.peek() == Some(&'[') {
                    chars.next();
                    for d in chars.by_ref() {
                        if d.is_ascii_alphabetic() {
                            break;
                        }
                    }
                }
            }
            '\r' => out.push('\n'),
            _ => out.push(c),
        }
    }
    out
}

/// A pseudo-terminal: (master, slave), the slave for the child's stderr (80 columns), or
/// `None` where the system has none.
pub(super) fn pty() -> Option<(std::fs::File, std::fs::File)> {
    // SAFETY: plain libc calls on a descriptor this function owns; each result is checked and
    // the descriptor closed on every failure path (or owned by the returned `File`).
    unsafe {
        let fd = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
        if fd < 0 {
            return None;
        }
        let master = std::fs::File::from_raw_fd(fd);
        if libc::grantpt(fd) != 0 || libc::unlockpt(fd) != 0 {
            return None;
        }
        let mut name = [0 as libc::c_char; 128];
        if libc::ptsname_r(fd, name.as_mut_ptr(), name.len()) != 0 {
            return None;
        }
        let ws = libc::winsize {
            ws_row: 24,
            ws_col: 80,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        libc::ioctl(fd, libc::TIOCSWINSZ, &ws);
        let path = std::ffi::CStr::from_ptr(name.as_ptr())
            .to_string_lossy()
            .into_owned();
        use std::os::unix::fs::OpenOptionsExt;
        let slave = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY)
            .open(path)
            .ok()?;
        Some((master, slave))
    }
}

/// Read all of `r` on a thread (a pseudo-terminal's master ends with EIO once the child is
/// gone: what was read is kept).
pub(super) fn drain<R: Read + Send + 'static>(mut r: R) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut out = Vec::new();
        let mut buf = [0u8; 8192];
        while let Ok(n) = r.read(&mut buf) {
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf[..n]);
        }
        out
    })
}

/// Wait until `buf` (a reader thread's text of an exited child) has not grown for 10 ms, at
/// most 2 s: the terminal's last writes reach the master after the child is gone.
pub(super) fn settle(buf: &std::sync::Mutex<Vec<u8>>) {
    let start = std::time::Instant::now();
    let mut seen = usize::MAX;
    while start.elapsed() < std::time::Duration::from_secs(2) {
        let n = buf.lock().unwrap().len();
        if n == seen {
            return;
        }
        seen = n;
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}
