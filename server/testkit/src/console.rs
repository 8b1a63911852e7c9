//! Starting a `feedtrack serve` process the way an operator does and reading what it
//! prints first: its address, then its notice (the first start's sign-in URL, or that
//! authentication is off). Synchronous and on plain pipes, so a test's set-up and a
//! benchmark share it without a runtime.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// A console process, read up to its notice. Dropping it leaves the process running:
/// its owner kills or stops it.
pub struct Started {
    /// The process.
    pub child: Child,
    /// `http://HOST:PORT`, the dashboard's root, as the console printed it.
    pub root: String,
    /// The line printed after the address: the sign-in URL on a database without
    /// tokens, `AUTH OFF`, or what the console says instead.
    pub notice: String,
}

/// Spawns `command` (`feedtrack serve` and its arguments; the caller chooses where its
/// standard error goes) with its standard output piped, reads the address line and the
/// notice line, and reads the rest on a thread of its own so the console never blocks
/// on a full pipe. When no address comes, the process is killed and the error holds
/// what it printed.
pub fn start(mut command: Command) -> Result<Started, String> {
    let mut child = command
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("starting {:?}: {e}", command.get_program()))?;
    let mut reader = BufReader::new(child.stdout.take().expect("stdout is piped"));
    let mut line = String::new();
    let read = reader.read_line(&mut line);
    let Some(at) = line.find("http://").filter(|_| read.is_ok()) else {
        let _ = child.kill();
        let _ = child.wait();
        return Err(format!("the console printed no address: {line:?}"));
    };
    let root = line[at..]
        .split_whitespace()
        .next()
        .unwrap_or_default()
        .trim_end_matches('/')
        .to_string();
    let mut notice = String::new();
    if let Err(e) = reader.read_line(&mut notice) {
        let _ = child.kill();
        let _ = child.wait();
        return Err(format!("reading the console's notice: {e}"));
    }
    std::thread::spawn(move || std::io::copy(&mut reader, &mut std::io::sink()));
    Ok(Started {
        child,
        root,
        notice,
    })
}

impl Started {
    /// `http://HOST:PORT/api/v1/`, where the API is.
    pub fn api_base(&self) -> String {
        format!("{}/api/v1/", self.root)
    }

    /// The first admin's token: the notice's one-time sign-in code traded for it, as the
    /// dashboard does. `Ok(None)` when the notice offers no sign-in URL (a database that
    /// has tokens, or authentication off). When the code is refused, the console is
    /// stopped (nobody could command it) and the error says why.
    pub fn sign_in(&mut self) -> Result<Option<String>, String> {
        let Some(code) = crate::signin::sign_in_code(&self.notice) else {
            return Ok(None);
        };
        let (status, answer) = crate::signin::trade_sign_in_code(&self.root, code);
        let token = serde_json::from_str::<serde_json::Value>(&answer)
            .ok()
            .and_then(|v| v["token"].as_str().map(str::to_string));
        match (status, token) {
            (201, Some(token)) => Ok(Some(token)),
            _ => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                Err(format!("the sign-in code was refused: {status} {answer}"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shell(script: &str) -> Command {
        let mut c = Command::new("sh");
        c.args(["-c", script]);
        c
    }

    #[test]
    fn the_address_and_the_notice_are_read_and_the_rest_is_drained() {
        // More output than a pipe holds after the notice: the process must still end.
        let started = start(shell(
            "echo 'feedtrack: dashboard at http://127.0.0.1:9/ (sim-50m)'; \
             echo 'AUTH OFF: anyone can command'; head -c 200000 /dev/zero; exit 3",
        ))
        .unwrap();
        assert_eq!(started.root, "http://127.0.0.1:9");
        assert_eq!(started.api_base(), "http://127.0.0.1:9/api/v1/");
        assert_eq!(started.notice.trim_end(), "AUTH OFF: anyone can command");
        let mut started = started;
        assert_eq!(started.sign_in(), Ok(None));
        let mut child = started.child;
        assert_eq!(child.wait().unwrap().code(), Some(3));
    }

    #[test]
    fn a_process_that_prints_no_address_is_an_error_naming_what_it_printed() {
        let error = start(shell("echo 'the run database is in use'; exec sleep 30"))
            .err()
            .expect("no address, no console");
        assert!(error.contains("the run database is in use"), "{error}");
        let error = start(Command::new("/nonexistent/feedtrack"))
            .err()
            .expect("nothing to start");
        assert!(error.contains("/nonexistent/feedtrack"), "{error}");
    }
}
