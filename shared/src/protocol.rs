//! The sweep protocol: what the coordinator and its workers say to each other over
//! iceoryx2, and under which names. Service names, payload types and queue limits are
//! declared here and nowhere else, so both binaries always agree on the contract.
//!
//! # Why one request–response service per worker
//! iceoryx2 0.10 has no work-queue pattern: publish–subscribe and request–response both
//! deliver every message to *every* reader (two servers on one request–response service
//! each receive every request; `../shared/reference/iceoryx2-notes.md`). To give each job
//! to exactly one worker, every worker creates its own request–response service
//! (`max_servers = 1`, `max_clients = 1`) and the coordinator, as the only client, picks
//! the worker and keeps [`IN_FLIGHT_PER_WORKER`] jobs queued at each. The sample rides
//! back on the response of its own request. Overflow is disabled for requests and
//! responses, so nothing is ever silently overwritten.
//!
//! # Why workers are discovered through `Node::list`
//! A worker may join at any time. It names its iceoryx2 node
//! [`worker_node_name`]`(key, tag)` and the coordinator, which lists the nodes of the
//! system periodically anyway to see dead ones ([`NODE_SCAN_INTERVAL_MS`]), picks up
//! every alive node carrying its sweep key. One mechanism thus yields both joins and
//! deaths (`NodeState::Alive` / `NodeState::Dead`) without a registration service that
//! would need its own limits and a race-free ordering; the worker's notification on the
//! coordinator's wake event only makes the coordinator look at once instead of at the
//! next scan.
//!
//! # Blocking instead of spinning
//! Two event services: each worker's own wake event (the coordinator notifies it after
//! sending a request; the worker creates its listener *before* its server so the first
//! notification cannot be missed), and one shared coordinator wake event that every
//! worker notifies after sending a response or joining.
//!
//! Messages are serde types encoded with bincode 2 (standard configuration) into `[u8]`
//! payloads: a sample carries variable-length profile snapshots, which a fixed-size
//! `#[repr(C)]` type could not hold.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// Jobs the coordinator keeps queued at one worker: one computing, one waiting, so the
/// worker never idles for a round trip between jobs.
pub const IN_FLIGHT_PER_WORKER: usize = 2;
/// Active requests a client may hold on one worker service (≥ [`IN_FLIGHT_PER_WORKER`]
/// plus the final shutdown request).
pub const MAX_ACTIVE_REQUESTS: usize = IN_FLIGHT_PER_WORKER + 2;
/// Most workers one sweep accepts at a time; sizes the shared coordinator wake event
/// (iceoryx2's default of 16 notifiers would refuse the 17th worker).
pub const MAX_WORKERS: usize = 256;
/// Nodes that may open the shared coordinator wake event: every worker and the
/// coordinator, plus slack for a worker still being cleaned up after a crash.
pub const MAX_WAKE_NODES: usize = MAX_WORKERS + 8;
/// Initial byte size of a request payload; requests are a job description (~60 bytes).
pub const REQUEST_INITIAL_BYTES: usize = 256;
/// Initial byte size of a response payload; grows by powers of two for samples with
/// profile snapshots (8 wheels × ~150 points × 8 bytes per snapshot).
pub const RESPONSE_INITIAL_BYTES: usize = 4096;
/// How often the coordinator lists the iceoryx2 nodes to find new and dead workers, ms.
pub const NODE_SCAN_INTERVAL_MS: u64 = 200;
/// How often a worker checks that its coordinator is still alive, ms.
pub const COORDINATOR_CHECK_INTERVAL_MS: u64 = 500;

/// Names of the four permitted profile dimensions, index = governing condition code.
pub const CONDITIONS: [&str; 4] = ["flange_height", "flange_thickness", "qr", "hollow"];

/// The sweep key: 16 hex digits of the FNV-1a hash of the canonical sweep directory, so
/// two sweeps on one host never share a service.
pub fn sweep_key(dir: &Path) -> String {
    let canonical = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    format!("{:016x}", fnv1a64(canonical.as_os_str().as_encoded_bytes()))
}

/// FNV-1a, 64 bit: a stable, dependency-free hash for names and scenario hashes.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Node name of the coordinator of sweep `key`.
pub fn coordinator_node_name(key: &str) -> String {
    format!("wheelwear-coordinator/{key}")
}

/// Node name of worker `tag` of sweep `key`.
pub fn worker_node_name(key: &str, tag: &str) -> String {
    format!("wheelwear-worker/{key}/{tag}")
}

/// The worker tag encoded in a node name, if the node is a worker of sweep `key`.
pub fn worker_tag_of<'a>(key: &str, node_name: &'a str) -> Option<&'a str> {
    node_name
        .strip_prefix("wheelwear-worker/")?
        .strip_prefix(key)?
        .strip_prefix('/')
}

/// The shared event service every worker notifies after a response or on joining.
pub fn coordinator_wake_service(key: &str) -> String {
    format!("wheelwear/{key}/coordinator/wake")
}

/// The request–response service of worker `tag` (jobs in, samples out).
pub fn worker_jobs_service(key: &str, tag: &str) -> String {
    format!("wheelwear/{key}/worker/{tag}/jobs")
}

/// The event service the coordinator notifies after sending worker `tag` a request.
pub fn worker_wake_service(key: &str, tag: &str) -> String {
    format!("wheelwear/{key}/worker/{tag}/wake")
}

/// Axle-box guidance stiffnesses of one grid point, N/m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stiffness {
    /// Longitudinal guidance stiffness s_x, N/m.
    pub s_x_n_per_m: f64,
    /// Lateral guidance stiffness s_y, N/m.
    pub s_y_n_per_m: f64,
}

/// Identity of a job independent of grid indexing: exact stiffness bits and seed, so
/// that samples survive a refinement of the grid (which renumbers the grid points).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JobKey {
    pub s_x_bits: u64,
    pub s_y_bits: u64,
    pub seed: u64,
}

impl JobKey {
    pub fn new(stiffness: Stiffness, seed: u64) -> Self {
        Self {
            s_x_bits: stiffness.s_x_n_per_m.to_bits(),
            s_y_bits: stiffness.s_y_n_per_m.to_bits(),
            seed,
        }
    }
}

/// One job as sent to a worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Dispatch ticket, unique within one coordinator run; a response is matched to its
    /// lease by it, so a late answer to an expired lease is recognised.
    pub ticket: u64,
    /// Index of the grid point in the plan as run (row-major, s_y fastest).
    pub grid_index: u32,
    pub stiffness: Stiffness,
    /// Realization seed, common across grid points (DESIGN.md, determinism).
    pub seed: u64,
    /// 0 for the first try, 1 for the single retry after a failure.
    pub attempt: u8,
    /// Whether the sample should carry profile snapshots (snapshot grid points only).
    pub snapshots: bool,
}

impl Job {
    pub fn key(&self) -> JobKey {
        JobKey::new(self.stiffness, self.seed)
    }
}

/// A request on a worker's service.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Run this realization.
    Job(Job),
    /// The sweep is over: answer with [`Response::Bye`] and exit.
    Shutdown,
}

/// Profiles of all eight wheels at one snapshot distance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileSnapshot {
    /// Distance run when the snapshot was taken, km.
    pub distance_km: f64,
    /// Lateral profile coordinate of every point, mm (one grid shared by all wheels).
    pub y_mm: Vec<f64>,
    /// Rolling radius at every `y_mm`, per wheel (index 2·wheelset + 0 left / 1 right), mm.
    pub radius_mm: Vec<Vec<f64>>,
}

/// Outcome of one successful realization (wear to exhaustion or to the distance cap).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Distance at which each condition (see [`CONDITIONS`]) was exhausted, km;
    /// `None` when it was not reached before the distance cap.
    pub mu_k_km: [Option<f64>; 4],
    /// Mileage μ = inf μ_k, km; the distance cap when no condition was reached.
    pub mu_km: f64,
    /// Index into [`CONDITIONS`] of the condition that governs μ; `None` if censored.
    pub governing: Option<u8>,
    /// Whether any condition was exhausted (false: the run hit the distance cap and μ is
    /// a lower bound).
    pub exhausted: bool,
    /// Wear steps taken.
    pub steps: u32,
    /// Profile snapshots (only for snapshot grid points): the snapshot distances, then,
    /// for the physics realizer's first seed, every wear step's profiles (`sweep::physics`).
    pub snapshots: Vec<ProfileSnapshot>,
}

/// A sample as journaled and as returned over IPC: the job's identity, what it cost and
/// what came out (a failed realization keeps its message).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleRecord {
    pub grid_index: u32,
    pub stiffness: Stiffness,
    pub seed: u64,
    pub attempt: u8,
    /// Wall-clock compute time of the realization in the worker, s.
    pub compute_s: f64,
    /// The sample, or the error / panic message of a failed realization.
    pub outcome: Result<Sample, String>,
}

impl SampleRecord {
    pub fn key(&self) -> JobKey {
        JobKey::new(self.stiffness, self.seed)
    }
}

/// A response on a worker's service.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// The result of the job with this ticket.
    Done { ticket: u64, record: SampleRecord },
    /// Acknowledges [`Request::Shutdown`]; the worker exits after sending it.
    Bye,
}

/// A payload that could not be decoded.
#[derive(Debug, thiserror::Error)]
#[error("undecodable {what} message ({len} bytes): {source}")]
pub struct DecodeError {
    what: &'static str,
    len: usize,
    source: bincode::error::DecodeError,
}

/// Encodes a message for an iceoryx2 `[u8]` payload.
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    // Encoding plain serde data into a Vec cannot fail (no I/O, no size limit).
    bincode::serde::encode_to_vec(msg, bincode::config::standard()).unwrap_or_default()
}

/// Decodes a message from an iceoryx2 payload.
pub fn decode<T: serde::de::DeserializeOwned>(
    what: &'static str,
    bytes: &[u8],
) -> Result<T, DecodeError> {
    bincode::serde::decode_from_slice(bytes, bincode::config::standard())
        .map(|(v, _)| v)
        .map_err(|source| DecodeError {
            what,
            len: bytes.len(),
            source,
        })
}

/// The iceoryx2 services of the protocol, built with identical settings on both sides
/// (the creator of a service fixes its limits and an opener asking for other values is
/// refused, so neither binary states a limit of its own).
pub mod ipc {
    use iceoryx2::node::Node;
    use iceoryx2::prelude::ipc::Service as Ipc;
    use iceoryx2::service::port_factory::{event, request_response};

    use super::*;

    /// A worker's job service: `[u8]` requests (bincode [`Request`]) and responses
    /// (bincode [`Response`]), no user headers.
    pub type JobsService = request_response::PortFactory<Ipc, [u8], (), [u8], ()>;
    /// An event service.
    pub type WakeService = event::PortFactory<Ipc>;

    /// An iceoryx2 call failed.
    #[derive(Debug, thiserror::Error)]
    #[error("iceoryx2: {what} `{name}`: {detail}")]
    pub struct IpcError {
        pub what: &'static str,
        pub name: String,
        pub detail: String,
    }

    pub fn err<'a, E: core::fmt::Debug>(
        what: &'static str,
        name: &'a str,
    ) -> impl FnOnce(E) -> IpcError + 'a {
        move |e| IpcError {
            what,
            name: name.to_string(),
            detail: format!("{e:?}"),
        }
    }

    fn service_name(name: &str) -> Result<iceoryx2::prelude::ServiceName, IpcError> {
        name.try_into().map_err(err("invalid service name", name))
    }

    /// How a port opens a service.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Open {
        Create,
        Open,
        OpenOrCreate,
    }

    /// A failed open or create, and whether the service looked orphaned: its static
    /// config left behind without the dynamic one (a process killed while it removed
    /// or created the service), which iceoryx2 reports as hanging in creation forever.
    struct Failure {
        err: IpcError,
        orphaned: bool,
    }

    /// `attempt` once, and again after removing the service by force when it failed on
    /// an orphaned service (never for `Open::Open`: an opener does not own the name).
    /// Why this is safe: a service whose dynamic config has been missing for iceoryx2's
    /// whole creation timeout (500 ms) has no process attached to it, and the names we
    /// create are owned by one live process (the coordinator holds the sweep
    /// directory's lock; worker tags are unique among live workers). Without it a sweep
    /// killed at the wrong moment could never start again on its directory.
    fn with_orphan_recovery<T>(
        node: &Node<Ipc>,
        name: &iceoryx2::prelude::ServiceName,
        pattern: iceoryx2::prelude::MessagingPattern,
        how: Open,
        mut attempt: impl FnMut() -> Result<T, Failure>,
    ) -> Result<T, IpcError> {
        match attempt() {
            Err(f) if f.orphaned && how != Open::Open => {
                tracing::warn!(
                    service = %name,
                    "removing an orphaned iceoryx2 service left by a killed process"
                );
                // SAFETY: no process uses an orphaned service (see above).
                unsafe { node.force_remove_service(name, pattern) }
                    .map_err(err("remove orphaned service", name.as_str()))?;
                attempt().map_err(|f| f.err)
            }
            r => r.map_err(|f| f.err),
        }
    }

    /// Worker `tag`'s job service: one server (the worker), one client (the coordinator),
    /// no overflow for requests or responses (the notes' data-losing default).
    pub fn jobs_service(
        node: &Node<Ipc>,
        key: &str,
        tag: &str,
        how: Open,
    ) -> Result<JobsService, IpcError> {
        use iceoryx2::service::builder::request_response::{
            RequestResponseCreateError as C, RequestResponseOpenError as O,
            RequestResponseOpenOrCreateError as OC,
        };
        let name = worker_jobs_service(key, tag);
        let sname = service_name(&name)?;
        let builder = || {
            node.service_builder(&sname)
                .request_response::<[u8], [u8]>()
                .max_servers(1)
                .max_clients(1)
                .max_nodes(4)
                .enable_safe_overflow_for_requests(false)
                .enable_safe_overflow_for_responses(false)
                .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
                .max_response_buffer_size(2)
        };
        let hangs = || matches!(builder().open(), Err(O::HangsInCreation));
        let fail = |what, orphaned, e: &dyn core::fmt::Debug| Failure {
            err: err(what, &name)(e),
            orphaned,
        };
        with_orphan_recovery(
            node,
            &sname,
            iceoryx2::prelude::MessagingPattern::RequestResponse,
            how,
            || match how {
                Open::Create => builder().create().map_err(|e| {
                    let orphaned = matches!(e, C::AlreadyExists | C::HangsInCreation) && hangs();
                    fail("create request-response service", orphaned, &e)
                }),
                Open::Open => builder()
                    .open()
                    .map_err(|e| fail("open request-response service", false, &e)),
                Open::OpenOrCreate => builder().open_or_create().map_err(|e| {
                    let orphaned = matches!(e, OC::RequestResponseOpenError(O::HangsInCreation));
                    fail("open or create request-response service", orphaned, &e)
                }),
            },
        )
    }

    fn event_service(
        node: &Node<Ipc>,
        name: &str,
        notifiers: usize,
        listeners: usize,
        nodes: usize,
        how: Open,
    ) -> Result<WakeService, IpcError> {
        use iceoryx2::service::builder::event::{
            EventCreateError as C, EventOpenError as O, EventOpenOrCreateError as OC,
        };
        let sname = service_name(name)?;
        let builder = || {
            node.service_builder(&sname)
                .event()
                .max_notifiers(notifiers)
                .max_listeners(listeners)
                .max_nodes(nodes)
        };
        let hangs = || matches!(builder().open(), Err(O::HangsInCreation));
        let fail = |what, orphaned, e: &dyn core::fmt::Debug| Failure {
            err: err(what, name)(e),
            orphaned,
        };
        with_orphan_recovery(
            node,
            &sname,
            iceoryx2::prelude::MessagingPattern::Event,
            how,
            || match how {
                Open::Create => builder().create().map_err(|e| {
                    let orphaned = matches!(e, C::AlreadyExists) && hangs();
                    fail("create event service", orphaned, &e)
                }),
                Open::Open => builder()
                    .open()
                    .map_err(|e| fail("open event service", false, &e)),
                Open::OpenOrCreate => builder().open_or_create().map_err(|e| {
                    let orphaned = matches!(e, OC::EventOpenError(O::HangsInCreation));
                    fail("open or create event service", orphaned, &e)
                }),
            },
        )
    }

    /// The shared coordinator wake event (every worker notifies, the coordinator listens).
    pub fn coordinator_wake(
        node: &Node<Ipc>,
        key: &str,
        how: Open,
    ) -> Result<WakeService, IpcError> {
        // Two listeners: the running coordinator and one restarted after a crash while
        // the old one's port is not yet cleaned up.
        event_service(
            node,
            &coordinator_wake_service(key),
            MAX_WORKERS,
            2,
            MAX_WAKE_NODES,
            how,
        )
    }

    /// Worker `tag`'s wake event (the coordinator notifies, the worker listens).
    pub fn worker_wake(
        node: &Node<Ipc>,
        key: &str,
        tag: &str,
        how: Open,
    ) -> Result<WakeService, IpcError> {
        event_service(node, &worker_wake_service(key, tag), 2, 1, 4, how)
    }

    /// Creates a node with the given name; signal handling is left to the process.
    pub fn node(name: &str) -> Result<Node<Ipc>, IpcError> {
        let node_name =
            iceoryx2::prelude::NodeName::new(name).map_err(err("invalid node name", name))?;
        iceoryx2::prelude::NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(err("create node", name))
    }

    /// Sets iceoryx2's log level from `IOX2_LOG_LEVEL`, default errors only (its
    /// missing-config-file notice would otherwise print on every start).
    pub fn quiet_logging() {
        iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    }

    /// Liveness of the nodes whose names `matches` accepts: (alive names, any dead).
    pub fn scan_nodes(
        mut matches: impl FnMut(&str) -> bool,
    ) -> Result<(Vec<String>, bool), IpcError> {
        use iceoryx2::node::{NodeState, NodeView};
        let mut alive = Vec::new();
        let mut dead = false;
        Node::<Ipc>::list(iceoryx2::config::Config::global_config(), |state| {
            match &state {
                NodeState::Alive(v) => {
                    if let Some(d) = v.details()
                        && matches(d.name().as_str())
                    {
                        alive.push(d.name().as_str().to_string());
                    }
                }
                NodeState::Dead(v) => {
                    if v.details()
                        .as_ref()
                        .is_some_and(|d| matches(d.name().as_str()))
                    {
                        dead = true;
                    }
                }
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
            }
            iceoryx2::prelude::CallbackProgression::Continue
        })
        .map_err(err("list nodes", "*"))?;
        Ok((alive, dead))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record() -> SampleRecord {
        SampleRecord {
            grid_index: 4,
            stiffness: Stiffness {
                s_x_n_per_m: 1.2e6,
                s_y_n_per_m: 3.4e5,
            },
            seed: 7,
            attempt: 1,
            compute_s: 0.25,
            outcome: Ok(Sample {
                mu_k_km: [Some(1.5e5), None, Some(2.5e5), None],
                mu_km: 1.5e5,
                governing: Some(0),
                exhausted: true,
                steps: 100,
                snapshots: vec![ProfileSnapshot {
                    distance_km: 0.0,
                    y_mm: vec![-1.0, 0.0, 1.0],
                    radius_mm: vec![vec![460.0, 460.1, 460.2]; 8],
                }],
            }),
        }
    }

    #[test]
    fn response_round_trips_bit_exactly_through_bincode() {
        let msg = Response::Done {
            ticket: 99,
            record: record(),
        };
        let back: Response = decode("response", &encode(&msg)).unwrap();
        assert_eq!(back, msg);
    }

    #[test]
    fn truncated_payload_is_a_decode_error_not_a_wrong_message() {
        let bytes = encode(&Response::Done {
            ticket: 1,
            record: record(),
        });
        let err = decode::<Response>("response", &bytes[..bytes.len() / 2]).unwrap_err();
        assert!(err.to_string().contains("undecodable response"), "{err}");
    }

    #[test]
    fn worker_tag_is_recovered_only_from_nodes_of_the_same_sweep() {
        let name = worker_node_name("00ab", "123-9");
        assert_eq!(worker_tag_of("00ab", &name), Some("123-9"));
        assert_eq!(worker_tag_of("00ac", &name), None);
        assert_eq!(worker_tag_of("00ab", &coordinator_node_name("00ab")), None);
    }

    #[test]
    fn different_directories_give_different_sweep_keys() {
        let a = sweep_key(Path::new("/nonexistent/sweep-a"));
        let b = sweep_key(Path::new("/nonexistent/sweep-b"));
        assert_ne!(a, b);
        assert_eq!(a.len(), 16);
        // Names must stay under iceoryx2's 255-byte service and 128-byte node limits.
        assert!(worker_jobs_service(&a, "4294967295-4294967295").len() < 255);
        assert!(worker_node_name(&a, "4294967295-4294967295").len() < 128);
    }

    /// The iceoryx2 static-config files (`*.service`) present now.
    fn static_configs() -> std::collections::BTreeSet<std::path::PathBuf> {
        let dir = iceoryx2::config::Config::global_config()
            .global
            .service_dir()
            .to_string();
        std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "service"))
                    .collect()
            })
            .unwrap_or_default()
    }

    #[test]
    fn a_service_orphaned_by_a_killed_process_is_removed_and_created_again() {
        // The state a coordinator SIGKILLed while removing its wake service leaves (seen
        // 2026-12-18 in the optimize kill test): the static config without the dynamic
        // one. iceoryx2 then reports the service as hanging in creation on every open,
        // so a sweep on that directory could never start again.
        use iceoryx2::service::builder::event::EventOpenError;
        ipc::quiet_logging();
        let key = format!("orphan-test-{}", std::process::id());
        let node = ipc::node(&coordinator_node_name(&key)).unwrap();
        let before = static_configs();
        let wake = ipc::coordinator_wake(&node, &key, ipc::Open::OpenOrCreate).unwrap();
        let created: Vec<_> = static_configs().difference(&before).cloned().collect();
        assert_eq!(created.len(), 1, "{created:?}");
        let text = std::fs::read(&created[0]).unwrap();
        drop(wake);
        assert!(
            !created[0].exists(),
            "dropping the last port removes the service"
        );
        // Put the static config back alone, read-only as iceoryx2 leaves it.
        std::fs::write(&created[0], &text).unwrap();
        let mut perm = std::fs::metadata(&created[0]).unwrap().permissions();
        perm.set_readonly(true);
        std::fs::set_permissions(&created[0], perm).unwrap();
        let name: iceoryx2::prelude::ServiceName =
            coordinator_wake_service(&key).as_str().try_into().unwrap();
        let open = node.service_builder(&name).event().open();
        assert!(
            matches!(open, Err(EventOpenError::HangsInCreation)),
            "not orphaned: {open:?}"
        );
        // An opener does not touch it; the owner's open-or-create recovers.
        let e = ipc::coordinator_wake(&node, &key, ipc::Open::Open).unwrap_err();
        assert!(e.detail.contains("HangsInCreation"), "{e}");
        let wake = ipc::coordinator_wake(&node, &key, ipc::Open::OpenOrCreate).unwrap();
        let listener = wake.listener_builder().create().unwrap();
        let notifier = wake.notifier_builder().create().unwrap();
        notifier.notify().unwrap();
        let mut got = 0;
        listener.try_wait(|_| got += 1).unwrap();
        assert_eq!(got, 1, "the recreated service carries events");
    }

    #[test]
    fn fnv1a_matches_published_test_vector() {
        // FNV-1a 64 of "a" from the reference test vectors (isthe.com/chongo/tech/comp/fnv).
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    }
}
