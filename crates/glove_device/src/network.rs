//! A network glove source: any hand tracker (camera-based, VR runtime, another glove) sends one UDP datagram
//! of JSON per sample to loopback, and the same pipeline as the P5 takes it from there.
//!
//! The message (documented in `docs/formats.md`):
//!
//! ```json
//! {"glove": 0, "time": 12.5, "hand": "right", "bends": [0.1, 0.8, 0.2, 0.9, 0.9],
//!  "position": [0.0, 0.05, 0.35], "orientation": [10.0, 0.0, 0.0], "buttons": 1}
//! ```
//!
//! `bends` are normalized (0 straight, 1 fully bent) in thumb, index, middle, ring, pinky order;
//! `raw_bends` (0..=63) may be sent instead. Everything but the bends is optional. Datagrams over
//! [`MAX_DATAGRAM`] bytes or that do not parse are counted and dropped, never a panic.

use crate::sample::{
    Buttons, FINGER_COUNT, GloveSample, Hand, Orientation, RAW_BEND_MAX, WristPose,
};
use crate::transport::{ConnectedGlove, DeviceEvent, GloveSlot};
use crossbeam_channel::{Receiver, unbounded};
use serde::Deserialize;
use std::collections::HashMap;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Largest datagram accepted, bytes.
pub const MAX_DATAGRAM: usize = 1024;
/// Default UDP port.
pub const DEFAULT_PORT: u16 = 47_610;
/// Highest glove number a sender may use.
pub const MAX_GLOVES: u32 = 15;

/// One network sample message.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetMessage {
    /// Glove number, 0..=15 (default 0).
    #[serde(default)]
    pub glove: u32,
    /// Sender's timestamp, seconds; when absent, the receiver's clock is used.
    pub time: Option<f64>,
    /// "right" or "left" (default right).
    pub hand: Option<String>,
    /// Normalized bends 0..=1, thumb first.
    pub bends: Option<[f64; FINGER_COUNT]>,
    /// Raw bends 0..=63, thumb first.
    pub raw_bends: Option<[f64; FINGER_COUNT]>,
    /// Wrist position, metres.
    pub position: Option<[f64; 3]>,
    /// Wrist yaw, pitch, roll, degrees.
    pub orientation: Option<[f64; 3]>,
    /// Button bit mask.
    #[serde(default)]
    pub buttons: u8,
}

/// Why a datagram was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetError {
    /// Too large.
    #[error("datagram of {0} bytes is over the {MAX_DATAGRAM}-byte limit")]
    Oversized(usize),
    /// Not valid JSON or not a sample message.
    #[error("not a glove sample message: {0}")]
    Malformed(String),
    /// Valid JSON with values out of range.
    #[error("invalid glove sample: {0}")]
    Invalid(String),
}

/// Parse one datagram into (glove, sample). `now` is the receiver's clock, used when the message has no time.
///
/// # Errors
/// Oversized, malformed or invalid messages.
pub fn parse_datagram(bytes: &[u8], now: f64) -> Result<(GloveSlot, GloveSample), NetError> {
    if bytes.len() > MAX_DATAGRAM {
        return Err(NetError::Oversized(bytes.len()));
    }
    let msg: NetMessage =
        serde_json::from_slice(bytes).map_err(|e| NetError::Malformed(e.to_string()))?;
    if msg.glove > MAX_GLOVES {
        return Err(NetError::Invalid(format!(
            "glove {} is over {MAX_GLOVES}",
            msg.glove
        )));
    }
    let bends = match (msg.bends, msg.raw_bends) {
        (Some(b), _) => b,
        (None, Some(r)) => r.map(|v| v / f64::from(RAW_BEND_MAX)),
        (None, None) => {
            return Err(NetError::Invalid(
                "needs `bends` (0..1) or `raw_bends` (0..63)".into(),
            ));
        }
    };
    if bends
        .iter()
        .any(|b| !(b.is_finite() && (0.0..=1.0).contains(b)))
    {
        return Err(NetError::Invalid(format!(
            "bends {bends:?} must be finite and within 0..=1"
        )));
    }
    let time = msg.time.unwrap_or(now);
    let mut sample = GloveSample::from_bends(time, bends.map(|b| b as f32));
    sample.hand = match msg.hand.as_deref() {
        None | Some("right") => Hand::Right,
        Some("left") => Hand::Left,
        Some(other) => {
            return Err(NetError::Invalid(format!(
                "hand {other:?} is not \"right\" or \"left\""
            )));
        }
    };
    if let Some(p) = msg.position {
        let orientation = msg.orientation.map(|o| Orientation {
            yaw: o[0] as f32,
            pitch: o[1] as f32,
            roll: o[2] as f32,
        });
        sample.wrist = Some(WristPose {
            position: p.map(|x| x as f32),
            orientation,
        });
    }
    sample.buttons = Buttons(msg.buttons);
    // The project's one set of ranges (`glove_data::validity`): what the receiver hands on, a recording holds.
    sample
        .check()
        .map_err(|e| NetError::Invalid(e.to_string()))?;
    Ok((msg.glove, sample))
}

/// Settings of a [`NetworkSource`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkConfig {
    /// Address to bind. Loopback by default: only programs on this machine can send.
    pub bind: SocketAddr,
    /// A glove that sends nothing for this long is reported disconnected.
    pub stale_after: Duration,
}

impl NetworkConfig {
    /// Listen on loopback port `port` (0: any free port), with the default staleness.
    pub fn loopback(port: u16) -> Self {
        NetworkConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], port)),
            stale_after: Duration::from_secs(1),
        }
    }
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig::loopback(DEFAULT_PORT)
    }
}

/// Receives network glove samples on a background thread; events arrive on [`NetworkSource::events`].
pub struct NetworkSource {
    events: Receiver<DeviceEvent>,
    stop: Arc<AtomicBool>,
    dropped: Arc<AtomicU64>,
    local: SocketAddr,
    thread: Option<JoinHandle<()>>,
}

impl NetworkSource {
    /// Bind and start receiving.
    ///
    /// # Errors
    /// When the address cannot be bound (e.g. the port is in use).
    pub fn bind(config: NetworkConfig) -> std::io::Result<NetworkSource> {
        let socket = UdpSocket::bind(config.bind)?;
        socket.set_read_timeout(Some(Duration::from_millis(20)))?;
        let local = socket.local_addr()?;
        let (tx, rx) = unbounded();
        let stop = Arc::new(AtomicBool::new(false));
        let dropped = Arc::new(AtomicU64::new(0));
        let (stop2, dropped2) = (stop.clone(), dropped.clone());
        let thread = std::thread::Builder::new()
            .name("glove-udp".into())
            .spawn(move || {
                let epoch = Instant::now();
                let mut last_seen: HashMap<GloveSlot, Instant> = HashMap::new();
                // One byte more than the limit, so oversized datagrams are recognised rather than truncated.
                let mut buf = vec![0u8; MAX_DATAGRAM + 1];
                while !stop2.load(Ordering::SeqCst) {
                    match socket.recv_from(&mut buf) {
                        Ok((n, _from)) => {
                            let now = epoch.elapsed().as_secs_f64();
                            match parse_datagram(&buf[..n], now) {
                                Ok((slot, sample)) => {
                                    if last_seen.insert(slot, Instant::now()).is_none() {
                                        let _ = tx.send(DeviceEvent::Connected {
                                            slot,
                                            info: Box::new(ConnectedGlove {
                                                path: format!("udp://{local}/{slot}"),
                                                geometry: Default::default(),
                                                head: Default::default(),
                                                defaults_used: vec![],
                                            }),
                                        });
                                    }
                                    if tx.send(DeviceEvent::Sample { slot, sample }).is_err() {
                                        return;
                                    }
                                }
                                Err(e) => {
                                    dropped2.fetch_add(1, Ordering::Relaxed);
                                    let _ = tx.send(DeviceEvent::BadReport {
                                        slot: u32::MAX,
                                        error: e.to_string(),
                                    });
                                }
                            }
                        }
                        Err(e)
                            if matches!(
                                e.kind(),
                                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                            ) => {}
                        Err(_) => {
                            // Transient socket errors (e.g. ICMP port unreachable echoes) are skipped.
                            dropped2.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                    let stale: Vec<GloveSlot> = last_seen
                        .iter()
                        .filter(|(_, t)| t.elapsed() > config.stale_after)
                        .map(|(s, _)| *s)
                        .collect();
                    for slot in stale {
                        last_seen.remove(&slot);
                        let _ = tx.send(DeviceEvent::Disconnected {
                            slot,
                            reason: format!(
                                "no datagram for {:.1} s",
                                config.stale_after.as_secs_f64()
                            ),
                        });
                    }
                }
            })?;
        Ok(NetworkSource {
            events: rx,
            stop,
            dropped,
            local,
            thread: Some(thread),
        })
    }

    /// The address actually bound (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The event channel.
    pub fn events(&self) -> &Receiver<DeviceEvent> {
        &self.events
    }

    /// Datagrams dropped as oversized, malformed or invalid.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl Drop for NetworkSource {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_full_and_minimal_messages() {
        let (g, s) = parse_datagram(
            br#"{"glove":2,"time":1.5,"hand":"left","bends":[0,0.5,1,0.25,0.75],"position":[0,0.1,0.3],"orientation":[10,0,-5],"buttons":3}"#,
            9.0,
        )
        .unwrap();
        assert_eq!(g, 2);
        assert_eq!(s.time, 1.5);
        assert_eq!(s.hand, Hand::Left);
        assert_eq!(s.raw_bends, [0, 32, 63, 16, 47]);
        assert_eq!(s.wrist.unwrap().orientation.unwrap().roll, -5.0);
        assert_eq!(s.buttons, Buttons(3));
        let (g, s) = parse_datagram(br#"{"raw_bends":[0,63,0,63,0]}"#, 9.0).unwrap();
        assert_eq!((g, s.time, s.raw_bends), (0, 9.0, [0, 63, 0, 63, 0]));
        assert!(s.wrist.is_none());
    }

    #[test]
    fn rejects_bad_messages() {
        assert!(matches!(
            parse_datagram(&[b' '; 2000], 0.0),
            Err(NetError::Oversized(2000))
        ));
        assert!(matches!(
            parse_datagram(b"\xff\x00", 0.0),
            Err(NetError::Malformed(_))
        ));
        assert!(matches!(
            parse_datagram(b"{}", 0.0),
            Err(NetError::Invalid(_))
        ));
        assert!(matches!(
            parse_datagram(br#"{"bends":[0,0,0,0,2]}"#, 0.0),
            Err(NetError::Invalid(_))
        ));
        assert!(matches!(
            parse_datagram(br#"{"bends":[0,0,0,0]}"#, 0.0),
            Err(NetError::Malformed(_))
        ));
        assert!(matches!(
            parse_datagram(br#"{"bends":[0,0,0,0,0],"glove":99}"#, 0.0),
            Err(NetError::Invalid(_))
        ));
        assert!(matches!(
            parse_datagram(br#"{"bends":[0,0,0,0,0],"hand":"foot"}"#, 0.0),
            Err(NetError::Invalid(_))
        ));
        assert!(matches!(
            parse_datagram(br#"{"bends":[0,0,0,0,0],"extra":1}"#, 0.0),
            Err(NetError::Malformed(_))
        ));
        // The ranges a recording holds (glove_data::validity), not looser ones: what the receiver accepts, a
        // recording of it reads back.
        for bad in [
            br#"{"bends":[0,0,0,0,0],"position":[0,101,0]}"#.as_slice(),
            br#"{"bends":[0,0,0,0,0],"position":[0,1e300,0]}"#,
            br#"{"bends":[0,0,0,0,0],"position":[0,0,0],"orientation":[3601,0,0]}"#,
            br#"{"bends":[0,0,0,0,0],"position":[0,0,0],"orientation":[0,-1e39,0]}"#,
        ] {
            assert!(
                matches!(parse_datagram(bad, 0.0), Err(NetError::Invalid(_))),
                "{}",
                String::from_utf8_lossy(bad)
            );
        }
    }
}
