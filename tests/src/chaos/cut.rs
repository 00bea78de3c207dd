//! Across hosts: the link itself cut. For a `link_cut` round the controller's relay runs in a
//! network namespace of its own, joined to the host's by a veth pair, as the README's
//! across-hosts test does it (root needed); the cut takes the host's end of the pair down for the
//! round's time, then up again. Where the namespace cannot be made (not root, no `ip`), the round
//! is skipped and says why: it is never reported as held.

use std::net::Ipv4Addr;
use std::process::Command;

use anyhow::{Result, bail};

use crate::session::IP;

/// The link's lease in a `link_cut` round, ms: short, so that a round's cuts fall on both sides
/// of it (a cut beyond it closes the session, which the relays must rebuild).
pub const CUT_LEASE_MS: u64 = 1000;

/// A network namespace joined to the host's by a veth pair, removed when dropped.
pub struct Netns {
    /// Its name (`ip netns`).
    pub name: String,
    host_if: String,
    /// The host end's address: where the plant's relay listens.
    pub host_addr: Ipv4Addr,
}

fn ip(args: &[&str]) -> Result<(), String> {
    match Command::new(IP).args(args).output() {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => Err(format!("`ip {}`: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim())),
        Err(e) => Err(format!("`ip` (iproute2) could not run: {e}")),
    }
}

impl Netns {
    /// Makes the namespace and the pair for `round` of this process (names and a /30 subnet of
    /// 10.213.0.0/16 of their own), or says why it cannot.
    pub fn make(round: usize) -> Result<Self, String> {
        // SAFETY: geteuid has no preconditions and cannot fail.
        if unsafe { libc::geteuid() } != 0 {
            return Err("not root: a network namespace and a veth pair need root".into());
        }
        let tag = (u64::from(std::process::id()) * 1000 + round as u64) % 0xff_ffff;
        let name = format!("hil-chaos-{tag:06x}");
        let (host_if, ns_if) = (format!("hc{tag:06x}a"), format!("hc{tag:06x}b"));
        let block = ((tag & 0x3fff) << 2) as u32;
        let (third, fourth) = ((block >> 8) as u8, (block & 0xff) as u8);
        let host_addr = Ipv4Addr::new(10, 213, third, fourth + 1);
        let ns_addr = Ipv4Addr::new(10, 213, third, fourth + 2);
        ip(&["netns", "add", &name])?;
        let netns = Self { name, host_if, host_addr };
        let n = netns.name.as_str();
        ip(&["link", "add", &netns.host_if, "type", "veth", "peer", "name", &ns_if])?;
        ip(&["link", "set", &ns_if, "netns", n])?;
        ip(&["addr", "add", &format!("{host_addr}/30"), "dev", &netns.host_if])?;
        ip(&["link", "set", &netns.host_if, "up"])?;
        ip(&["netns", "exec", n, "ip", "addr", "add", &format!("{ns_addr}/30"), "dev", &ns_if])?;
        ip(&["netns", "exec", n, "ip", "link", "set", &ns_if, "up"])?;
        ip(&["netns", "exec", n, "ip", "link", "set", "lo", "up"])?;
        Ok(netns)
    }

    /// A free port on the host end: the plant's relay's TLS endpoint.
    pub fn endpoint(&self) -> Result<String> {
        let socket = std::net::TcpListener::bind((self.host_addr, 0))?;
        Ok(format!("tls/{}:{}", self.host_addr, socket.local_addr()?.port()))
    }

    /// Takes the host's end of the pair down (`true`) or up again.
    pub fn cut(&self, down: bool) -> Result<()> {
        if let Err(e) = ip(&["link", "set", &self.host_if, if down { "down" } else { "up" }]) {
            bail!("cutting the link: {e}");
        }
        Ok(())
    }
}

impl Drop for Netns {
    fn drop(&mut self) {
        // The pair goes with the namespace that holds one end of it.
        let _ = ip(&["netns", "del", &self.name]);
        let _ = ip(&["link", "del", &self.host_if]);
    }
}
