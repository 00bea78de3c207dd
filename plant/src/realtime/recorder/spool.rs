//! The recording's bytes between the loop and the file: a pool of preallocated blocks. The loop
//! appends whole MCAP records to its current block (a copy, no allocation, lock or I/O) and
//! ships a block when it is full or old ([`FLUSH_EVERY`](super::FLUSH_EVERY)); the recorder's
//! thread writes shipped blocks to the file and hands them back.

use std::io;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::time::Duration;

/// Bytes a block holds.
pub const BLOCK: usize = 1 << 20;
/// Blocks in the pool: at 100 kHz, over a second of samples and commands.
pub const BLOCKS: usize = 32;
/// The longest the loop's side waits for a free block outside real time (the head, lock-step,
/// the end).
const FREE_TIMEOUT: Duration = Duration::from_secs(30);

/// The loop's side: the block it fills, and the pool's two queues.
pub(super) struct Spool {
    current: Vec<u8>,
    full: SyncSender<Vec<u8>>,
    free: Receiver<Vec<u8>>,
}

/// The writer's side: blocks to write, and where to hand them back.
pub(super) struct Drain {
    pub full: Receiver<Vec<u8>>,
    pub free: SyncSender<Vec<u8>>,
}

/// The pool, its blocks allocated and their pages touched (no page fault in the loop).
pub(super) fn pool() -> (Spool, Drain) {
    let (full_tx, full_rx) = sync_channel(BLOCKS);
    let (free_tx, free_rx) = sync_channel(BLOCKS);
    for _ in 1..BLOCKS {
        let _ = free_tx.try_send(touched());
    }
    (Spool { current: touched(), full: full_tx, free: free_rx }, Drain { full: full_rx, free: free_tx })
}

fn touched() -> Vec<u8> {
    let mut b = vec![0u8; BLOCK];
    b.clear();
    b
}

impl Spool {
    fn room(&self) -> usize {
        self.current.capacity() - self.current.len()
    }

    /// Whether `len` bytes fit now without waiting: in the current block, or in a free one
    /// taken for it (the current one shipped).
    pub fn room_for(&mut self, len: usize) -> bool {
        if self.room() >= len {
            return true;
        }
        match self.free.try_recv() {
            Ok(next) => self.ship(next).is_ok() && self.room() >= len,
            Err(_) => false,
        }
    }

    /// Ships the current block if it holds anything and a free block is at hand.
    pub fn flush(&mut self) -> io::Result<()> {
        if self.current.is_empty() {
            return Ok(());
        }
        match self.free.try_recv() {
            Ok(next) => self.ship(next),
            Err(_) => Ok(()),
        }
    }

    /// Ships what remains and closes the pool's queue to the writer.
    pub fn close(self) -> io::Result<()> {
        if !self.current.is_empty() {
            self.full.try_send(self.current).map_err(|_| gone())?;
        }
        Ok(())
    }

    fn ship(&mut self, next: Vec<u8>) -> io::Result<()> {
        let full = std::mem::replace(&mut self.current, next);
        if full.is_empty() {
            return Ok(());
        }
        self.full.try_send(full).map_err(|_| gone())
    }

    /// Appends `bytes`, waiting for free blocks where they do not fit (outside real time; the
    /// loop in real time asks [`Spool::room_for`] first).
    fn put(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            if self.room() == 0 {
                let next = self.free.recv_timeout(FREE_TIMEOUT).map_err(|_| gone())?;
                self.ship(next)?;
                continue;
            }
            let n = self.room().min(bytes.len());
            self.current.extend_from_slice(&bytes[..n]);
            bytes = &bytes[n..];
        }
        Ok(())
    }
}

fn gone() -> io::Error {
    io::Error::other("the recorder's writer thread is gone")
}

/// The MCAP writer's sink: the spool, shared with the loop's tap (which asks it for room).
pub(super) struct SpoolWriter(pub std::rc::Rc<std::cell::RefCell<Spool>>);

impl io::Write for SpoolWriter {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.0.borrow_mut().put(bytes)?;
        Ok(bytes.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Drain {
    /// Writes every shipped block to `out` and hands it back; `Ok(false)` once the loop's side
    /// is closed and everything is written. After a write error the blocks are still handed
    /// back (the loop goes on; the error is the recording's).
    pub fn write_shipped(&self, out: &mut impl io::Write, error: &mut Option<String>) -> bool {
        loop {
            match self.full.try_recv() {
                Ok(mut block) => {
                    if error.is_none()
                        && let Err(e) = out.write_all(&block)
                    {
                        *error = Some(e.to_string());
                    }
                    block.clear();
                    let _ = self.free.try_send(block);
                }
                Err(TryRecvError::Empty) => return true,
                Err(TryRecvError::Disconnected) => return false,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn bytes_come_out_in_order_across_blocks_and_the_pool_refills() {
        let (spool, drain) = pool();
        let spool = std::rc::Rc::new(std::cell::RefCell::new(spool));
        let mut w = SpoolWriter(spool.clone());
        let (mut out, mut error) = (Vec::new(), None);
        let mut sent = Vec::new();
        for i in 0..(3 * BLOCKS) {
            let record = vec![(i % 251) as u8; BLOCK / 3 + i];
            w.write_all(&record).unwrap_or_else(|e| panic!("{e}"));
            sent.extend_from_slice(&record);
            assert!(drain.write_shipped(&mut out, &mut error));
        }
        drop(w);
        let spool = std::rc::Rc::try_unwrap(spool).ok().map(|s| s.into_inner());
        spool.map(Spool::close).transpose().unwrap_or_else(|e| panic!("{e}"));
        assert!(!drain.write_shipped(&mut out, &mut error));
        assert_eq!((error, out.len()), (None, sent.len()));
        assert!(out == sent);
    }

    #[test]
    fn without_a_free_block_there_is_no_room_and_nothing_is_torn() {
        let (mut spool, drain) = pool();
        let mut taken = 0;
        while spool.room_for(BLOCK) {
            spool.put(&[7u8; BLOCK]).unwrap_or_else(|e| panic!("{e}"));
            taken += 1;
        }
        assert_eq!(taken, BLOCKS);
        let (mut out, mut error) = (Vec::new(), None);
        assert!(drain.write_shipped(&mut out, &mut error));
        assert_eq!(out.len(), (BLOCKS - 1) * BLOCK);
        assert!(spool.room_for(BLOCK));
    }
}
