//! The one place that speaks Zenoh: a session (the world as the router, every other process a
//! client of it), publishers and subscribers of [`super::schema`] messages.

use super::schema::{self, SchemaError};
use serde::{Deserialize, Serialize};
use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::Wait;

/// Why the bus failed (Zenoh's own errors as text, with what we were doing).
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The endpoint is no `tcp/HOST:PORT` (the only transport built in).
    #[error("endpoint `{0}`: expected tcp/HOST:PORT, e.g. tcp/127.0.0.1:7447")]
    Endpoint(String),
    /// A Zenoh call failed.
    #[error("zenoh: {what}: {msg}")]
    Zenoh {
        /// What we were doing.
        what: &'static str,
        /// Zenoh's message.
        msg: String,
    },
    /// A peer did not answer in time (who, and how long we waited).
    #[error("{0}")]
    Silent(String),
    /// A peer sent something that is no message of our schema.
    #[error("{key}: {err}")]
    Schema {
        /// The key it came on.
        key: String,
        /// Why.
        err: SchemaError,
    },
}

fn zerr(what: &'static str) -> impl FnOnce(zenoh::Error) -> BusError {
    move |e| BusError::Zenoh {
        what,
        msg: e.to_string(),
    }
}

/// Check that `e` is a TCP endpoint `tcp/HOST:PORT`.
pub fn check_endpoint(e: &str) -> Result<(), BusError> {
    let ok = e
        .strip_prefix("tcp/")
        .and_then(|a| a.rsplit_once(':'))
        .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok());
    if ok {
        Ok(())
    } else {
        Err(BusError::Endpoint(e.into()))
    }
}

/// How a process joins the bus.
#[derive(Debug, Clone)]
pub enum Role {
    /// Listen on the endpoint and route between the clients (the world).
    Router(String),
    /// Connect to the router at the endpoint (a vehicle, the launcher).
    Client(String),
}

/// An open Zenoh session.
pub struct Bus {
    session: zenoh::Session,
}

impl Bus {
    /// Open a session: no multicast scouting, only the given TCP endpoint.
    pub fn open(role: &Role) -> Result<Bus, BusError> {
        let (mode, key, ep) = match role {
            Role::Router(e) => ("router", "listen/endpoints", e),
            Role::Client(e) => ("client", "connect/endpoints", e),
        };
        check_endpoint(ep)?;
        let mut c = zenoh::Config::default();
        let set = |c: &mut zenoh::Config, k: &str, v: String| {
            c.insert_json5(k, &v).map_err(zerr("configuration"))
        };
        set(&mut c, "mode", format!("\"{mode}\""))?;
        set(&mut c, key, format!("[\"{ep}\"]"))?;
        set(&mut c, "scouting/multicast/enabled", "false".into())?;
        if matches!(role, Role::Client(_)) {
            // the router may still be starting (it compiles nothing, but it is a process too)
            set(&mut c, "connect/timeout_ms", "20000".into())?;
            set(&mut c, "connect/exit_on_failure", "true".into())?;
            let retry = "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}";
            set(&mut c, "connect/retry", retry.into())?;
        }
        let session = zenoh::open(c).wait().map_err(zerr("open"))?;
        Ok(Bus { session })
    }

    /// A publisher on `key`.
    pub fn publisher(&self, key: String) -> Result<Pub, BusError> {
        let p = self
            .session
            .declare_publisher(key)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(zerr("declare publisher"))?;
        Ok(Pub(p))
    }

    /// A subscriber on `key` (a key expression, `*` for one chunk).
    pub fn subscriber(&self, key: String) -> Result<Sub, BusError> {
        let s = self
            .session
            .declare_subscriber(key)
            .wait()
            .map_err(zerr("declare subscriber"))?;
        Ok(Sub {
            sub: s,
            malformed: Cell::new(0),
            last_error: RefCell::new(None),
        })
    }
}

/// Publishes messages on one key.
pub struct Pub(Publisher<'static>);

impl Pub {
    /// Send one message.
    pub fn send<T: Serialize>(&self, m: &T) -> Result<(), BusError> {
        self.0
            .put(schema::encode(m))
            .wait()
            .map_err(zerr("publish"))
    }
}

/// Receives messages on a key expression, in arrival order; a payload that is no message of
/// the schema (another version, malformed) is skipped and counted, never fatal.
pub struct Sub {
    sub: Subscriber<FifoChannelHandler<Sample>>,
    malformed: Cell<usize>,
    last_error: RefCell<Option<BusError>>,
}

impl Sub {
    /// The next message, waiting at most `timeout` (`None`: nothing came).
    pub fn recv<T: for<'de> Deserialize<'de>>(
        &self,
        timeout: Duration,
    ) -> Result<Option<T>, BusError> {
        let end = Instant::now() + timeout;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.sub.recv_timeout(left).map_err(zerr("receive"))? {
                None => return Ok(None),
                Some(s) => match decode(&s) {
                    Ok(m) => return Ok(Some(m)),
                    Err(e) => self.skip(e),
                },
            }
        }
    }

    /// The next message already here, without waiting.
    pub fn try_recv<T: for<'de> Deserialize<'de>>(&self) -> Result<Option<T>, BusError> {
        loop {
            match self.sub.try_recv().map_err(zerr("receive"))? {
                None => return Ok(None),
                Some(s) => match decode(&s) {
                    Ok(m) => return Ok(Some(m)),
                    Err(e) => self.skip(e),
                },
            }
        }
    }

    fn skip(&self, e: BusError) {
        self.malformed.set(self.malformed.get() + 1);
        *self.last_error.borrow_mut() = Some(e);
    }

    /// Payloads skipped so far, and the last one's error.
    pub fn malformed(&self) -> (usize, Option<String>) {
        (
            self.malformed.get(),
            self.last_error.borrow().as_ref().map(|e| e.to_string()),
        )
    }
}

fn decode<T: for<'de> Deserialize<'de>>(s: &Sample) -> Result<T, BusError> {
    schema::decode(&s.payload().to_bytes()).map_err(|err| BusError::Schema {
        key: s.key_expr().to_string(),
        err,
    })
}

/// A free TCP port on 127.0.0.1 (bound and released, so another process may take it first;
/// good enough for tests and the launcher on one machine).
pub fn free_port() -> Result<u16, BusError> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| BusError::Zenoh {
            what: "find a free port",
            msg: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::schema::{Control, Keys, VERSION};

    fn raw_put(p: &Pub, text: &str) {
        p.0.put(text.to_string()).wait().unwrap();
    }

    #[test]
    fn endpoints_are_checked() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        for bad in [
            "udp/127.0.0.1:1",
            "tcp/127.0.0.1",
            "tcp/:80",
            "127.0.0.1:80",
            "tcp/h:x",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn loopback_router_and_client_exchange_messages() {
        let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
        let router = Bus::open(&Role::Router(ep.clone())).unwrap();
        let client = Bus::open(&Role::Client(ep)).unwrap();
        let keys = Keys::new("hysc-test");
        let sub = router.subscriber(keys.control()).unwrap();
        let publ = client.publisher(keys.control()).unwrap();
        let msg = Control {
            v: VERSION,
            event: "start".into(),
        };
        // the subscription reaches the client shortly after it connects: repeat until heard
        let t0 = Instant::now();
        let mut got = None;
        while got.is_none() && t0.elapsed() < Duration::from_secs(20) {
            publ.send(&msg).unwrap();
            got = sub.recv::<Control>(Duration::from_millis(100)).unwrap();
        }
        assert_eq!(got.as_ref(), Some(&msg));
        // a payload of another shape is skipped and counted; the next message still arrives
        raw_put(&publ, "{\"v\":1}");
        raw_put(&publ, "{\"v\":9,\"event\":\"end\"}");
        publ.send(&msg).unwrap();
        let next = sub.recv::<Control>(Duration::from_secs(10)).unwrap();
        assert_eq!(next, Some(msg));
        let (n, last) = sub.malformed();
        assert_eq!(n, 2);
        assert!(last.unwrap().contains("schema version 9"));
    }
}
