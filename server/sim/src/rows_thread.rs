//! A telemetry file written on a thread of its own, so the simulation does not wait for
//! the formatting, the encoding or the disk: rows go over in chunks through a bounded
//! channel, and the thread's error, if it stopped, is the error of the next push.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::Context;
use feedtrack_control::telemetry::COLUMN_COUNT;

/// One row's values, in column units (the same type as `csv::Row`, named here so that
/// this module does not depend on the formats that use it).
type Row = [f64; COLUMN_COUNT];

/// Rows handed to the writer thread at a time.
const CHUNK: usize = 1024;

/// The sending end of a writer thread.
pub(crate) struct RowThread {
    pending: Vec<Row>,
    sender: Option<SyncSender<Vec<Row>>>,
    thread: Option<JoinHandle<anyhow::Result<u64>>>,
    /// What the thread writes, for its errors ("telemetry CSV").
    what: &'static str,
}

impl RowThread {
    /// Starts the thread `name` running `body`, which writes every chunk it receives
    /// and returns the rows written once the channel closes.
    pub(crate) fn spawn(
        name: &str,
        what: &'static str,
        body: impl FnOnce(Receiver<Vec<Row>>) -> anyhow::Result<u64> + Send + 'static,
    ) -> anyhow::Result<Self> {
        // A few chunks in flight keep both threads busy without holding much memory.
        let (sender, receiver) = sync_channel::<Vec<Row>>(8);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || body(receiver))?;
        Ok(RowThread {
            pending: Vec::with_capacity(CHUNK),
            sender: Some(sender),
            thread: Some(thread),
            what,
        })
    }

    /// Queues one row.
    pub(crate) fn push(&mut self, row: Row) -> anyhow::Result<()> {
        self.pending.push(row);
        if self.pending.len() == CHUNK {
            let chunk = std::mem::replace(&mut self.pending, Vec::with_capacity(CHUNK));
            self.send(chunk)?;
        }
        Ok(())
    }

    fn send(&mut self, chunk: Vec<Row>) -> anyhow::Result<()> {
        let sender = self.sender.as_ref().expect("writer is open");
        if sender.send(chunk).is_err() {
            // The thread stopped early: its error says why.
            let what = self.what;
            return Err(self
                .join()
                .err()
                .unwrap_or_else(|| anyhow::anyhow!("{what} writer stopped")));
        }
        Ok(())
    }

    fn join(&mut self) -> anyhow::Result<u64> {
        self.sender = None;
        let what = self.what;
        match self.thread.take() {
            Some(t) => t
                .join()
                .map_err(|_| anyhow::anyhow!("{what} writer panicked"))?
                .with_context(|| format!("writing {what}")),
            None => Ok(0),
        }
    }

    /// Writes what is queued and waits for the thread; returns the rows written.
    pub(crate) fn finish(mut self) -> anyhow::Result<u64> {
        let rest = std::mem::take(&mut self.pending);
        if !rest.is_empty() {
            self.send(rest)?;
        }
        self.join()
    }
}
