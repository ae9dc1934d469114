//! A `sinew node` in its own process, for the end-to-end tests over UDP: spawned on a free
//! port, it says where it listens; when the host is done it exits and prints its summary.

use std::ffi::OsStr;
use std::io::{BufRead, BufReader};
use std::process::{Child, ChildStdout, Command, Stdio};

/// A running `sinew node`.
pub struct NodeProcess {
    child: Child,
    stdout: BufReader<ChildStdout>,
    /// Where it listens (`HOST:PORT`).
    pub addr: String,
}

impl NodeProcess {
    /// Starts `sinew node ARGS --transport udp:127.0.0.1:0 --idle-exit 1` and reads the
    /// address it listens on from its first line.
    pub fn spawn<I, S>(args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sinew"))
            .arg("node")
            .args(args)
            .args(["--transport", "udp:127.0.0.1:0", "--idle-exit", "1"])
            .stdout(Stdio::piped())
            .spawn()
            .expect("sinew node starts");
        let mut stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        let mut first = String::new();
        stdout
            .read_line(&mut first)
            .expect("the node prints a line");
        let addr = first
            .strip_prefix("listening on ")
            .expect("the node says where it listens")
            .trim()
            .to_string();
        Self {
            child,
            stdout,
            addr,
        }
    }

    /// Waits for the node to exit (it does once the host has been silent for 1 s) and returns
    /// its summary line; panics with that line if it failed.
    pub fn finish(mut self) -> String {
        let status = self.child.wait().expect("the node runs");
        let mut summary = String::new();
        self.stdout
            .read_line(&mut summary)
            .expect("the node prints its summary");
        assert!(status.success(), "sinew node failed: {summary}");
        summary
    }
}
