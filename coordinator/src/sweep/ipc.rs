//! The IPC thread: the one thread that owns every iceoryx2 port of the coordinator
//! (they are `!Send`). It discovers workers, hands out jobs through the scheduler,
//! collects samples, and talks to the tokio side only through channels: commands in
//! (`ToIpc`, polled every loop), events out (`FromIpc`, an unbounded tokio channel that
//! a plain thread can send on).

use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::ipc::Service as Ipc;
use tokio::sync::mpsc::UnboundedSender;
use wheelwear::protocol::ipc::{self as wire, IpcError, JobsService, Open, WakeService};
use wheelwear::protocol::{self, Request, Response, SampleRecord};
use wheelwear::sweep::schedule::{Scheduler, Verdict, WorkerId};

type JobClient = Client<Ipc, [u8], (), [u8], ()>;
type Pending = PendingResponse<Ipc, [u8], (), [u8], ()>;

/// Commands from the tokio side.
#[derive(Debug)]
pub enum ToIpc {
    /// Stop handing out work; finish when the running jobs have answered.
    StopDispatch,
    /// Give up the running jobs too (second signal): shut down now.
    Abandon,
}

/// Events to the tokio side.
#[derive(Debug)]
pub enum FromIpc {
    /// The coordinator node and its wake service exist: workers may be started.
    Ready,
    WorkerJoined {
        tag: String,
        alive: usize,
    },
    WorkerLost {
        tag: String,
        requeued: usize,
        alive: usize,
    },
    /// A record to journal (`final_`: it settles its job); `dispatched` is when its job
    /// was sent, for the per-job overhead figure.
    Record {
        record: SampleRecord,
        final_: bool,
        dispatched: Instant,
    },
    /// The thread ends: all jobs settled (`complete`), or dispatch was stopped.
    Finished {
        complete: bool,
        abandoned: usize,
    },
    /// An iceoryx2 failure the thread cannot continue after.
    Fatal(String),
}

struct Worker {
    id: WorkerId,
    tag: String,
    _jobs: JobsService,
    _wake: WakeService,
    client: JobClient,
    notifier: Notifier<Ipc>,
    pending: Vec<(u64, Instant, Pending)>,
}

struct State {
    key: String,
    node: iceoryx2::node::Node<Ipc>,
    workers: Vec<Worker>,
    next_worker: WorkerId,
    sched: Scheduler,
    events: UnboundedSender<FromIpc>,
}

/// Runs the IPC loop until the sweep is finished or stopped.
pub fn run(
    key: String,
    sched: Scheduler,
    commands: Receiver<ToIpc>,
    events: UnboundedSender<FromIpc>,
) {
    if let Err(e) = run_inner(key, sched, commands, events.clone()) {
        let _ = events.send(FromIpc::Fatal(e.to_string()));
    }
}

fn run_inner(
    key: String,
    sched: Scheduler,
    commands: Receiver<ToIpc>,
    events: UnboundedSender<FromIpc>,
) -> Result<(), IpcError> {
    let node = wire::node(&protocol::coordinator_node_name(&key))?;
    // Stale resources of a crashed earlier run (its workers, its own node) go first.
    node.try_cleanup_dead_nodes();
    let wake = wire::coordinator_wake(&node, &key, Open::OpenOrCreate)?;
    let listener = wake
        .listener_builder()
        .create()
        .map_err(wire::err("create listener", "coordinator wake"))?;
    let _ = events.send(FromIpc::Ready);
    let mut st = State {
        key,
        node,
        workers: Vec::new(),
        next_worker: 1,
        sched,
        events,
    };
    let scan_every = Duration::from_millis(protocol::NODE_SCAN_INTERVAL_MS);
    let mut next_scan = Instant::now();
    let mut abandon = false;
    loop {
        loop {
            match commands.try_recv() {
                Ok(ToIpc::StopDispatch) => st.sched.stop_dispatch(),
                Ok(ToIpc::Abandon) | Err(TryRecvError::Disconnected) => {
                    st.sched.stop_dispatch();
                    abandon = true;
                    break;
                }
                Err(TryRecvError::Empty) => break,
            }
        }
        let now = Instant::now();
        if now >= next_scan {
            st.scan()?;
            for t in st.sched.expire(now) {
                tracing::warn!(ticket = t, "lease expired, job re-issued");
            }
            next_scan = now + scan_every;
        }
        st.collect();
        if abandon || st.sched.is_finished() {
            break;
        }
        st.dispatch(now);
        listener
            .timed_wait(|_| {}, next_scan.saturating_duration_since(Instant::now()))
            .map_err(wire::err("wait", "coordinator wake"))?;
    }
    let complete = !st.sched.is_stopping() && st.sched.is_finished();
    let abandoned = st.sched.in_flight();
    st.shutdown_workers();
    let _ = st.events.send(FromIpc::Finished {
        complete,
        abandoned,
    });
    Ok(())
}

impl State {
    /// Lists the nodes: opens the services of new alive workers, drops workers whose node
    /// is dead or gone (their leases go back to the queue) and cleans dead nodes up.
    fn scan(&mut self) -> Result<(), IpcError> {
        let key = self.key.clone();
        let (alive, any_dead) = wire::scan_nodes(|n| protocol::worker_tag_of(&key, n).is_some())?;
        if any_dead {
            let c = self.node.try_cleanup_dead_nodes();
            tracing::info!(cleanups = c.cleanups, "cleaned up dead worker nodes");
        }
        let alive_tags: Vec<String> = alive
            .iter()
            .filter_map(|n| protocol::worker_tag_of(&key, n).map(str::to_string))
            .collect();
        let gone: Vec<WorkerId> = self
            .workers
            .iter()
            .filter(|w| !alive_tags.contains(&w.tag))
            .map(|w| w.id)
            .collect();
        for id in gone {
            self.drop_worker(id, "node gone");
        }
        for tag in alive_tags {
            if self.workers.iter().any(|w| w.tag == tag)
                || self.workers.len() >= protocol::MAX_WORKERS
            {
                continue;
            }
            match self.attach(&tag) {
                Ok(w) => {
                    self.workers.push(w);
                    let _ = self.events.send(FromIpc::WorkerJoined {
                        tag,
                        alive: self.workers.len(),
                    });
                }
                // Its node exists before its services: try again at the next scan.
                Err(e) => tracing::debug!("worker {tag} not ready: {e}"),
            }
        }
        Ok(())
    }

    fn attach(&mut self, tag: &str) -> Result<Worker, IpcError> {
        let wake = wire::worker_wake(&self.node, &self.key, tag, Open::Open)?;
        let jobs = wire::jobs_service(&self.node, &self.key, tag, Open::Open)?;
        let notifier = wake
            .notifier_builder()
            .create()
            .map_err(wire::err("create notifier", tag))?;
        let client = jobs
            .client_builder()
            .initial_max_slice_len(protocol::REQUEST_INITIAL_BYTES)
            .allocation_strategy(iceoryx2::prelude::AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(wire::err("create client", tag))?;
        let id = self.next_worker;
        self.next_worker += 1;
        Ok(Worker {
            id,
            tag: tag.to_string(),
            _jobs: jobs,
            _wake: wake,
            client,
            notifier,
            pending: Vec::new(),
        })
    }

    fn drop_worker(&mut self, id: WorkerId, why: &str) {
        if let Some(pos) = self.workers.iter().position(|w| w.id == id) {
            let w = self.workers.remove(pos);
            let requeued = self.sched.worker_lost(id);
            tracing::warn!(tag = w.tag, requeued, "worker lost ({why})");
            let _ = self.events.send(FromIpc::WorkerLost {
                tag: w.tag,
                requeued,
                alive: self.workers.len(),
            });
        }
    }

    /// Takes every response that has arrived.
    fn collect(&mut self) {
        let mut broken = Vec::new();
        for w in &mut self.workers {
            let mut i = 0;
            while i < w.pending.len() {
                let (ticket, dispatched, pending) = &w.pending[i];
                match pending.receive() {
                    Ok(Some(resp)) => {
                        let decoded: Result<Response, _> =
                            protocol::decode("response", resp.payload());
                        let (ticket, dispatched) = (*ticket, *dispatched);
                        drop(resp);
                        w.pending.swap_remove(i);
                        match decoded {
                            Ok(Response::Done { ticket: t, record }) if t == ticket => {
                                match self.sched.complete(ticket, record) {
                                    Verdict::Record { record, final_ } => {
                                        let _ = self.events.send(FromIpc::Record {
                                            record,
                                            final_,
                                            dispatched,
                                        });
                                    }
                                    Verdict::Ignored => {
                                        tracing::debug!(ticket, "duplicate or late result ignored")
                                    }
                                }
                            }
                            Ok(other) => {
                                tracing::warn!("unexpected response {other:?} from {}", w.tag)
                            }
                            Err(e) => {
                                tracing::error!("{e} from worker {}", w.tag);
                                // Its job goes back to the queue with the worker.
                                broken.push(w.id);
                            }
                        }
                    }
                    Ok(None) => i += 1,
                    Err(e) => {
                        tracing::warn!("receive from {} failed: {e:?}", w.tag);
                        broken.push(w.id);
                        break;
                    }
                }
            }
        }
        for id in broken {
            self.drop_worker(id, "broken connection");
        }
    }

    /// Tops every worker up to its in-flight quota.
    fn dispatch(&mut self, now: Instant) {
        let mut broken = Vec::new();
        for w in &mut self.workers {
            let mut sent = false;
            while w.pending.len() < protocol::IN_FLIGHT_PER_WORKER {
                let Some(job) = self.sched.next_for(w.id, now) else {
                    break;
                };
                let ticket = job.ticket;
                match send(&w.client, &Request::Job(job)) {
                    Ok(p) => {
                        tracing::debug!(ticket, tag = w.tag, "job dispatched");
                        w.pending.push((ticket, Instant::now(), p));
                        sent = true;
                    }
                    Err(e) => {
                        tracing::warn!("send to {} failed: {e}", w.tag);
                        self.sched.unsend(ticket);
                        broken.push(w.id);
                        break;
                    }
                }
            }
            if sent {
                let _ = w.notifier.notify();
            }
        }
        for id in broken {
            self.drop_worker(id, "send failed");
        }
    }

    /// Tells every worker the sweep is over and waits briefly for their goodbyes.
    fn shutdown_workers(&mut self) {
        let mut byes = Vec::new();
        for w in &mut self.workers {
            w.pending.clear();
            if let Ok(p) = send(&w.client, &Request::Shutdown) {
                let _ = w.notifier.notify();
                byes.push(p);
            }
        }
        let deadline = Instant::now() + Duration::from_secs(2);
        while !byes.is_empty() && Instant::now() < deadline {
            byes.retain(|p| !matches!(p.receive(), Ok(Some(_)) | Err(_)));
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn send(client: &JobClient, req: &Request) -> Result<Pending, String> {
    let bytes = protocol::encode(req);
    let loan = client
        .loan_slice_uninit(bytes.len())
        .map_err(|e| format!("{e:?}"))?;
    loan.write_from_slice(&bytes)
        .send()
        .map_err(|e| format!("{e:?}"))
}
