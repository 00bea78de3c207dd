//! The raw shared-memory baseline: a POSIX shared-memory object with two one-slot mailboxes.

use std::sync::atomic::{AtomicU64, Ordering, fence};

use anyhow::Result;
use bridge::Namespace;
use bridge::clock;
use bridge::sample::{Command, SensorSample};

use super::{PingSide, PongSide};

/// A one-slot mailbox in shared memory: a sequence lock over the payload's 64-bit words (all
/// atomic, so a torn read is detected and retried, never undefined). The reader sees the newest
/// value; one overwritten before it was read is lost, as with a one-sample buffer.
#[repr(C, align(64))]
struct Mailbox<const N: usize> {
    version: AtomicU64,
    words: [AtomicU64; N],
}

impl<const N: usize> Mailbox<N> {
    fn write<T: Copy>(&self, value: &T) {
        debug_assert_eq!(std::mem::size_of::<T>(), 8 * N);
        // SAFETY: T is a #[repr(C)] sample of exactly N 64-bit words with no padding (checked by
        // the layout test of `sample`), so it can be read as [u64; N].
        let words: [u64; N] = unsafe { std::mem::transmute_copy(value) };
        let v = self.version.load(Ordering::Relaxed);
        self.version.store(v + 1, Ordering::Relaxed);
        fence(Ordering::Release);
        for (slot, w) in self.words.iter().zip(words) {
            slot.store(w, Ordering::Relaxed);
        }
        self.version.store(v + 2, Ordering::Release);
    }

    fn read<T: Copy>(&self, last: &mut u64) -> Option<T> {
        loop {
            let v1 = self.version.load(Ordering::Acquire);
            if v1 == *last {
                return None;
            }
            if v1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut words = [0u64; N];
            for (w, slot) in words.iter_mut().zip(&self.words) {
                *w = slot.load(Ordering::Relaxed);
            }
            fence(Ordering::Acquire);
            if self.version.load(Ordering::Relaxed) == v1 {
                *last = v1;
                // SAFETY: every bit pattern is a valid sample (u64, f64 and u32 fields only).
                return Some(unsafe { std::mem::transmute_copy(&words) });
            }
        }
    }
}

const SAMPLE_WORDS: usize = std::mem::size_of::<SensorSample>() / 8;
const COMMAND_WORDS: usize = std::mem::size_of::<Command>() / 8;

#[repr(C)]
struct RawRegion {
    ping: Mailbox<SAMPLE_WORDS>,
    pong: Mailbox<COMMAND_WORDS>,
}

/// Raw shared memory: a POSIX shared-memory object with two mailboxes, mapped by both sides.
pub struct RawSide {
    region: *const RawRegion,
    name: std::ffi::CString,
    owner: bool,
    last: u64,
}

impl RawSide {
    /// Creates (`create`) or opens the region `/hil-raw-<ns>`.
    pub fn open(ns: &Namespace, create: bool, timeout_ns: u64) -> Result<Self> {
        let err = |what: &str| anyhow::anyhow!("{what}: {}", std::io::Error::last_os_error());
        let name = std::ffi::CString::new(format!("/hil-raw-{ns}"))
            .map_err(|_| anyhow::anyhow!("namespace {ns} has a NUL byte"))?;
        let size = std::mem::size_of::<RawRegion>();
        let give_up = clock::now_ns() + timeout_ns;
        let fd = loop {
            let flags = if create { libc::O_CREAT | libc::O_RDWR | libc::O_TRUNC } else { libc::O_RDWR };
            // SAFETY: `name` is a valid NUL-terminated string.
            let fd = unsafe { libc::shm_open(name.as_ptr(), flags, 0o600) };
            if fd >= 0 {
                break fd;
            }
            if create || clock::now_ns() > give_up {
                return Err(err("opening the raw shared memory"));
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        // SAFETY: fd is an open shared-memory object; a new one is zero-filled by ftruncate, and
        // the opener waits until the creator has sized it.
        unsafe {
            if create && libc::ftruncate(fd, size as libc::off_t) != 0 {
                libc::close(fd);
                return Err(err("sizing the raw shared memory"));
            }
            loop {
                let mut st: libc::stat = std::mem::zeroed();
                if libc::fstat(fd, &mut st) == 0 && st.st_size as usize >= size {
                    break;
                }
                if clock::now_ns() > give_up {
                    libc::close(fd);
                    return Err(err("waiting for the raw shared memory to be sized"));
                }
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            let p = libc::mmap(std::ptr::null_mut(), size, libc::PROT_READ | libc::PROT_WRITE, libc::MAP_SHARED, fd, 0);
            libc::close(fd);
            if p == libc::MAP_FAILED {
                return Err(err("mapping the raw shared memory"));
            }
            Ok(Self { region: p as *const RawRegion, name, owner: create, last: 0 })
        }
    }

    fn region(&self) -> &RawRegion {
        // SAFETY: mapped for the life of self, with the size and alignment (page) of RawRegion;
        // all of it is atomics, so shared access from two processes is defined.
        unsafe { &*self.region }
    }
}

impl Drop for RawSide {
    fn drop(&mut self) {
        // SAFETY: unmapping what `open` mapped; unlinking the name this side created.
        unsafe {
            libc::munmap(self.region as *mut libc::c_void, std::mem::size_of::<RawRegion>());
            if self.owner {
                libc::shm_unlink(self.name.as_ptr());
            }
        }
    }
}

impl PingSide for RawSide {
    fn send(&mut self, s: &SensorSample) -> Result<()> {
        self.region().ping.write(s);
        Ok(())
    }
    fn receive(&mut self) -> Result<Option<Command>> {
        let mut last = self.last;
        let c = self.region().pong.read(&mut last);
        self.last = last;
        Ok(c)
    }
}

impl PongSide for RawSide {
    fn receive(&mut self) -> Result<Option<SensorSample>> {
        let mut last = self.last;
        let s = self.region().ping.read(&mut last);
        self.last = last;
        Ok(s)
    }
    fn send(&mut self, c: &Command) -> Result<()> {
        self.region().pong.write(c);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mailbox_round_trips_a_sample() {
        let m: Mailbox<SAMPLE_WORDS> =
            Mailbox { version: AtomicU64::new(0), words: std::array::from_fn(|_| AtomicU64::new(0)) };
        let mut last = 0;
        assert!(m.read::<SensorSample>(&mut last).is_none());
        let s = SensorSample { seq: 7, sim_time_s: 1.5, flags: 3, ..SensorSample::default() };
        m.write(&s);
        assert_eq!(m.read::<SensorSample>(&mut last), Some(s));
        assert!(m.read::<SensorSample>(&mut last).is_none(), "each value is read once");
        assert_eq!(SAMPLE_WORDS * 8, std::mem::size_of::<SensorSample>());
        assert_eq!(COMMAND_WORDS * 8, std::mem::size_of::<Command>());
    }
}
