//! Child processes that answer JSON lines: the rollout workers and the sweep
//! cells run their simulations in them (libsumo holds one simulation per
//! process, and Debian's SUMO aborts the whole process on some assertions).
//! A child that dies, hangs past a timeout or answers garbage is reported
//! with why, and the caller decides what to do (run again, record it failed).
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;

/// A child with its stdin and a reader of its stdout lines.
pub struct ChildProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<std::io::Result<String>>,
}

impl ChildProcess {
    /// Starts `command` with piped stdin and stdout (its stderr as the command says).
    pub fn spawn(mut command: Command) -> std::io::Result<ChildProcess> {
        let mut child = command.stdin(Stdio::piped()).stdout(Stdio::piped()).spawn()?;
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, lines) = mpsc::channel();
        // a thread per child reads its lines as they come, so that a child
        // that writes much is never blocked on a full pipe
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(ChildProcess { child, stdin, lines })
    }

    /// Writes one line to the child's stdin; Err says why it could not.
    pub fn send(&mut self, line: &str) -> Result<(), String> {
        let stdin = self.stdin.as_mut().ok_or("its stdin is closed")?;
        writeln!(stdin, "{line}").and_then(|_| stdin.flush()).map_err(|e| format!("could not be written to ({e})"))
    }

    /// Closes the child's stdin (a worker's sign to finish).
    pub fn close_stdin(&mut self) {
        self.stdin = None;
    }

    /// The child's next stdout line, waiting at most `timeout`; Err says why
    /// none came (it died, and how; it hung; its pipe failed).
    pub fn receive(&mut self, timeout: Duration) -> Result<String, String> {
        match self.lines.recv_timeout(timeout) {
            Ok(Ok(line)) => Ok(line),
            Ok(Err(e)) => Err(format!("could not be read from ({e})")),
            Err(RecvTimeoutError::Timeout) => Err(format!("gave no answer in {} s", timeout.as_secs_f64())),
            Err(RecvTimeoutError::Disconnected) => Err(format!("died ({})", self.exit_status())),
        }
    }

    /// How the child ended, once its stdout closed (waiting up to a second
    /// for the exit to be reported).
    fn exit_status(&mut self) -> String {
        for _ in 0..100 {
            if let Ok(Some(status)) = self.child.try_wait() {
                return describe(status);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        "it closed its output but is still running".into()
    }

    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// Kills the child and reaps it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for ChildProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

/// An exit status in words: the signal's name for a SUMO abort (SIGABRT) or
/// an out-of-memory kill (SIGKILL).
pub fn describe(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status.signal() {
        Some(libc::SIGABRT) => "aborted: SIGABRT, as SUMO does on a failed assertion".into(),
        Some(libc::SIGKILL) => "killed: SIGKILL (the out-of-memory killer, or a kill -9)".into(),
        Some(libc::SIGSEGV) => "crashed: SIGSEGV".into(),
        Some(s) => format!("ended by signal {s}"),
        None => status.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_answers_dies_or_hangs_and_each_is_told_apart() {
        let mut cat = ChildProcess::spawn(Command::new("cat")).unwrap();
        cat.send("hello").unwrap();
        assert_eq!(cat.receive(Duration::from_secs(5)).unwrap(), "hello");
        assert!(cat.receive(Duration::from_millis(50)).unwrap_err().starts_with("gave no answer"));
        let mut command = Command::new("sh");
        command.args(["-c", "kill -ABRT $$"]);
        let mut aborting = ChildProcess::spawn(command).unwrap();
        let why = aborting.receive(Duration::from_secs(5)).unwrap_err();
        assert!(why.contains("SIGABRT"), "{why}");
    }
}
