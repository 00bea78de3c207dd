//! Baselines for `hil stress`: the plant's paced loop without the plant, over bare iceoryx2
//! publish-subscribe and over raw shared memory, with the same payloads. What the bridge adds is
//! the difference between its figures and these, measured in the same run.
//!
//! The pinger keeps the plant's schedule: sample k is released at t_k = t_0 + k·T and its answer
//! is due at t_{k+1}; the round trip is measured from t_k. The ponger answers every sample at
//! once. Both spin.

use std::sync::atomic::{AtomicU64, Ordering, fence};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use crate::clock;
use crate::latency::{LatencyHistogram, Percentiles};
use crate::sample::{Command, SensorSample, command_flags, sensor_flags};
use crate::service::{BridgeError, Namespace};

fn fail<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> BridgeError {
    move |e| BridgeError::Transport { what: what.into(), detail: format!("{e:?}") }
}

/// The pinger's side of a transport.
pub trait PingSide {
    /// Sends a sample.
    fn send(&mut self, s: &SensorSample) -> Result<(), BridgeError>;
    /// The next answer, if any.
    fn receive(&mut self) -> Result<Option<Command>, BridgeError>;
}

/// The ponger's side of a transport.
pub trait PongSide {
    /// The next sample, if any.
    fn receive(&mut self) -> Result<Option<SensorSample>, BridgeError>;
    /// Sends an answer.
    fn send(&mut self, c: &Command) -> Result<(), BridgeError>;
}

/// What a paced ping-pong measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PingReport {
    /// Ticks.
    pub cycles: u64,
    /// Ticks whose answer was not back in time.
    pub misses: u64,
    /// Answers that came after their deadline.
    pub late: u64,
    /// Round trip from the scheduled tick time to the answer's arrival, ns.
    pub round_trip: Percentiles,
}

/// Runs the paced pinger for `ticks` ticks at `rate_hz`, after a handshake with the ponger.
pub fn ping(side: &mut impl PingSide, rate_hz: f64, ticks: u64, timeout_ns: u64) -> Result<PingReport, BridgeError> {
    let hello = SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() };
    let give_up = clock::now_ns() + timeout_ns;
    'handshake: loop {
        if clock::now_ns() > give_up {
            return Err(BridgeError::Transport { what: "ping handshake".into(), detail: "no ponger answered".into() });
        }
        side.send(&hello)?;
        let until = clock::now_ns() + 1_000_000;
        while clock::now_ns() < until {
            while let Some(c) = side.receive()? {
                if c.flags & command_flags::HANDSHAKE != 0 {
                    break 'handshake;
                }
            }
        }
    }
    let period = (1e9 / rate_hz).round() as u64;
    let t0 = clock::now_ns() + 1_000_000;
    let mut report = PingReport::default();
    let mut rtt = LatencyHistogram::new();
    for k in 0..=ticks {
        let t_k = t0 + k * period;
        let mut answered = k == 0;
        loop {
            let now = clock::now_ns();
            while let Some(c) = side.receive()? {
                if c.flags & command_flags::HANDSHAKE != 0 || c.answers_seq >= k {
                    continue;
                }
                rtt.record(now.saturating_sub(t0 + c.answers_seq * period));
                if c.answers_seq + 1 == k && now <= t_k && !answered {
                    answered = true;
                } else {
                    report.late += 1;
                }
            }
            if now >= t_k {
                break;
            }
            std::hint::spin_loop();
        }
        if k > 0 && !answered {
            report.misses += 1;
        }
        if k < ticks {
            side.send(&SensorSample {
                seq: k,
                tick_time_ns: t_k,
                send_time_ns: clock::now_ns(),
                ..SensorSample::default()
            })?;
        }
    }
    side.send(&SensorSample { seq: ticks, flags: sensor_flags::END_OF_RUN, ..SensorSample::default() })?;
    report.cycles = ticks;
    report.round_trip = rtt.percentiles();
    Ok(report)
}

/// Answers every sample at once until the pinger's end of run; returns the answers sent.
pub fn pong(side: &mut impl PongSide, timeout_ns: u64) -> Result<u64, BridgeError> {
    let give_up = clock::now_ns() + timeout_ns;
    let mut answered = 0;
    let mut started = false;
    loop {
        while let Some(s) = side.receive()? {
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                return Ok(answered);
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                side.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() })?;
                started = true;
                continue;
            }
            side.send(&Command { answers_seq: s.seq, seq: answered, ..Command::default() })?;
            answered += 1;
        }
        if !started && clock::now_ns() > give_up {
            return Err(BridgeError::Transport { what: "pong".into(), detail: "no pinger came".into() });
        }
        std::hint::spin_loop();
    }
}

/// Bare iceoryx2 publish-subscribe, default settings but the buffers (no events, no checks).
pub struct Iceoryx2Side<
    Out: ZeroCopySend + Copy + std::fmt::Debug + 'static,
    In: ZeroCopySend + Copy + std::fmt::Debug + 'static,
> {
    _node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, Out, ()>,
    subscriber: Subscriber<ipc::Service, In, ()>,
}

impl<Out: ZeroCopySend + Copy + std::fmt::Debug + 'static, In: ZeroCopySend + Copy + std::fmt::Debug + 'static>
    Iceoryx2Side<Out, In>
{
    /// Opens `<ns>/bare/<out>` for sending and `<ns>/bare/<in>` for receiving.
    pub fn open(ns: &Namespace, role: &str, out: &str, input: &str) -> Result<Self, BridgeError> {
        let node = NodeBuilder::new()
            .name(&NodeName::new(&ns.name(role)).map_err(fail("node name"))?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(fail("creating a node"))?;
        let open = |leaf: &str| ServiceName::new(&ns.name(&format!("bare/{leaf}"))).map_err(fail("service name"));
        let publisher = node
            .service_builder(&open(out)?)
            .publish_subscribe::<Out>()
            .subscriber_max_buffer_size(16)
            .open_or_create()
            .map_err(fail("opening a bare service"))?
            .publisher_builder()
            .create()
            .map_err(fail("creating a bare publisher"))?;
        let subscriber = node
            .service_builder(&open(input)?)
            .publish_subscribe::<In>()
            .subscriber_max_buffer_size(16)
            .open_or_create()
            .map_err(fail("opening a bare service"))?
            .subscriber_builder()
            .buffer_size(16)
            .create()
            .map_err(fail("creating a bare subscriber"))?;
        Ok(Self { _node: node, publisher, subscriber })
    }

    fn put(&self, v: &Out) -> Result<(), BridgeError> {
        self.publisher.loan_uninit().map_err(fail("loan"))?.write_payload(*v).send().map_err(fail("send"))?;
        Ok(())
    }

    fn take(&self) -> Result<Option<In>, BridgeError> {
        Ok(self.subscriber.receive().map_err(fail("receive"))?.map(|s| *s.payload()))
    }
}

impl PingSide for Iceoryx2Side<SensorSample, Command> {
    fn send(&mut self, s: &SensorSample) -> Result<(), BridgeError> {
        self.put(s)
    }
    fn receive(&mut self) -> Result<Option<Command>, BridgeError> {
        self.take()
    }
}

impl PongSide for Iceoryx2Side<Command, SensorSample> {
    fn receive(&mut self) -> Result<Option<SensorSample>, BridgeError> {
        self.take()
    }
    fn send(&mut self, c: &Command) -> Result<(), BridgeError> {
        self.put(c)
    }
}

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
    pub fn open(ns: &Namespace, create: bool, timeout_ns: u64) -> Result<Self, BridgeError> {
        let err = |what: &str| BridgeError::Transport {
            what: what.into(),
            detail: std::io::Error::last_os_error().to_string(),
        };
        let name = std::ffi::CString::new(format!("/hil-raw-{ns}"))
            .map_err(|_| BridgeError::Namespace(ns.to_string(), "no NUL bytes"))?;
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
    fn send(&mut self, s: &SensorSample) -> Result<(), BridgeError> {
        self.region().ping.write(s);
        Ok(())
    }
    fn receive(&mut self) -> Result<Option<Command>, BridgeError> {
        let mut last = self.last;
        let c = self.region().pong.read(&mut last);
        self.last = last;
        Ok(c)
    }
}

impl PongSide for RawSide {
    fn receive(&mut self) -> Result<Option<SensorSample>, BridgeError> {
        let mut last = self.last;
        let s = self.region().ping.read(&mut last);
        self.last = last;
        Ok(s)
    }
    fn send(&mut self, c: &Command) -> Result<(), BridgeError> {
        self.region().pong.write(c);
        Ok(())
    }
}

/// Burns one CPU for `seconds` (the competing load of `hil stress --load cpu`).
pub fn burn(seconds: f64) {
    let end = clock::now_ns() + (seconds * 1e9) as u64;
    let mut x = 1u64;
    while clock::now_ns() < end {
        for _ in 0..1000 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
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
