//! Readiness for a supervisor: the systemd notification protocol (`Type=notify`), spoken with
//! std's `UnixDatagram`, no new crate. `READY=1` is sent once every port is open and attached
//! (a client connecting from then on is served), `STOPPING=1` when shutdown begins. A failure to
//! notify is logged and ignored: the daemon serves whether or not anyone listens.

use std::os::unix::net::UnixDatagram;

use tracing::{debug, warn};

/// Why a notification could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum NotifyError {
    /// The socket could not be created or the datagram not sent.
    #[error("cannot notify the supervisor at {socket}")]
    Send {
        /// The socket address as given.
        socket: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The address is empty or relative (systemd gives an absolute path or `@abstract`).
    #[error("unusable notification socket address \"{0}\"")]
    Address(String),
}

/// Sends `message` (newline-separated `KEY=value` lines) to the notification socket `socket`:
/// an absolute path, or `@name` for a Linux abstract socket.
pub fn send(socket: &str, message: &str) -> Result<(), NotifyError> {
    let io = |source| NotifyError::Send { socket: socket.to_string(), source };
    let datagram = UnixDatagram::unbound().map_err(io)?;
    if let Some(name) = socket.strip_prefix('@') {
        #[cfg(target_os = "linux")]
        {
            use std::os::linux::net::SocketAddrExt;
            let addr = std::os::unix::net::SocketAddr::from_abstract_name(name.as_bytes()).map_err(io)?;
            datagram.send_to_addr(message.as_bytes(), &addr).map_err(io)?;
            return Ok(());
        }
        #[cfg(not(target_os = "linux"))]
        {
            let _ = name;
            return Err(NotifyError::Address(socket.to_string()));
        }
    }
    if !socket.starts_with('/') {
        return Err(NotifyError::Address(socket.to_string()));
    }
    datagram.send_to(message.as_bytes(), socket).map_err(io)?;
    Ok(())
}

/// Sends `message` to `socket` if one is configured; logs the outcome.
pub(crate) fn tell(socket: Option<&str>, message: &str) {
    let Some(socket) = socket else { return };
    match send(socket, message) {
        Ok(()) => debug!(socket, message, "supervisor notified"),
        Err(e) => warn!(error = %e, "supervisor notification failed"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_reaches_a_path_socket_and_bad_addresses_are_refused() {
        let dir = std::env::temp_dir().join(format!("cldnav-notify-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("notify.sock");
        let _ = std::fs::remove_file(&path);
        let listener = UnixDatagram::bind(&path).unwrap();
        send(path.to_str().unwrap(), "READY=1\nMAINPID=42").unwrap();
        let mut buf = [0u8; 64];
        let n = listener.recv(&mut buf).unwrap();
        assert_eq!(&buf[..n], b"READY=1\nMAINPID=42");
        assert!(matches!(send("relative.sock", "READY=1"), Err(NotifyError::Address(_))));
        assert!(matches!(send("", "READY=1"), Err(NotifyError::Address(_))));
        assert!(matches!(send(dir.join("none").to_str().unwrap(), "READY=1"), Err(NotifyError::Send { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn ready_reaches_an_abstract_socket() {
        use std::os::linux::net::SocketAddrExt;
        let name = format!("cldnav-notify-test-{}", std::process::id());
        let addr = std::os::unix::net::SocketAddr::from_abstract_name(name.as_bytes()).unwrap();
        let listener = UnixDatagram::bind_addr(&addr).unwrap();
        send(&format!("@{name}"), "READY=1").unwrap();
        let mut buf = [0u8; 16];
        let n = listener.recv(&mut buf).unwrap();
        assert_eq!(&buf[..n], b"READY=1");
    }
}
