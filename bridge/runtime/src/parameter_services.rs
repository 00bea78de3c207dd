//! The parameter services: `<ns>/parameters/<owner>` (request-response, [`ParamRequest`] to a
//! stream of [`ParamReply`]), served by each owner ([`ParamServer`]: the controller for its
//! law's parameters, the plant for the excitation's) and asked by `hil tune` ([`ParamClient`]).

use std::time::{Duration, Instant};

use iceoryx2::active_request::ActiveRequest;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::request_response::PortFactory;

use bridge::params::{ParamReply, ParamRequest};
use bridge::service::{
    BridgeError, ControllerEnd, Namespace, PARAM_CHANGES_BUFFER, PARAM_CHANGES_MAX_SUBSCRIBERS,
    PARAM_MAX_ACTIVE_REQUESTS, PARAM_MAX_CLIENTS, PARAM_MAX_REPLIES, PARAM_OWNERS, PlantEnd, node, service_name,
    transport,
};

type ParamService = PortFactory<ipc::Service, ParamRequest, (), ParamReply, ()>;
type Asker = Client<ipc::Service, ParamRequest, (), ParamReply, ()>;

fn param_service(
    node: &Node<ipc::Service>,
    ns: &Namespace,
    owner: &str,
    create: bool,
) -> Result<ParamService, BridgeError> {
    let leaf = format!("parameters/{owner}");
    let builder = node
        .service_builder(&service_name(ns, &leaf)?)
        .request_response::<ParamRequest, ParamReply>()
        .max_servers(1)
        .max_clients(PARAM_MAX_CLIENTS)
        .max_active_requests_per_client(PARAM_MAX_ACTIVE_REQUESTS)
        .max_response_buffer_size(PARAM_MAX_REPLIES);
    let what = format!("opening service {}", ns.name(&leaf));
    if create { builder.open_or_create().map_err(transport(what)) } else { builder.open().map_err(transport(what)) }
}

type ChangesService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, ParamReply, ()>;

/// `<ns>/parameter_changes`: each change an owner applied, announced as its [`ParamReply`].
fn changes_service(node: &Node<ipc::Service>, ns: &Namespace) -> Result<ChangesService, BridgeError> {
    node.service_builder(&service_name(ns, "parameter_changes")?)
        .publish_subscribe::<ParamReply>()
        .max_publishers(PARAM_OWNERS.len())
        .max_subscribers(PARAM_CHANGES_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(PARAM_CHANGES_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name("parameter_changes"))))
}

/// A request taken from a client, to be answered (now, or when its change applies).
pub struct ParamCall(ActiveRequest<ipc::Service, ParamRequest, (), ParamReply, ()>);

impl ParamCall {
    /// What it asks.
    pub fn request(&self) -> &ParamRequest {
        self.0.payload()
    }

    /// Sends one reply. A client gone or full is its own affair: the error is returned for the
    /// owner to count, never to stop on.
    pub fn reply(&self, r: ParamReply) -> Result<(), BridgeError> {
        self.0.send_copy(r).map_err(transport("replying to a parameter request"))
    }
}

/// An owner's end of its parameter service.
pub struct ParamServer {
    _service: ParamService,
    server: Server<ipc::Service, ParamRequest, (), ParamReply, ()>,
    _changes_service: ChangesService,
    changes: Publisher<ipc::Service, ParamReply, ()>,
    /// The owner, as its announcements name it ([`ParamReply::owner`]).
    owner_code: u32,
}

impl ParamServer {
    /// Serves the plant's parameters on `<ns>/parameters/plant` (live tuning).
    pub fn plant(end: &PlantEnd, ns: &Namespace) -> Result<Self, BridgeError> {
        Self::open(end.node(), ns, "plant")
    }

    /// Serves the law's parameters on `<ns>/parameters/controller` (live tuning).
    pub fn controller(end: &ControllerEnd, ns: &Namespace) -> Result<Self, BridgeError> {
        Self::open(end.node(), ns, "controller")
    }

    /// Serves `<ns>/parameters/<owner>` on `node` (one server per service: a second owner of the
    /// same name is refused).
    pub fn open(node: &Node<ipc::Service>, ns: &Namespace, owner: &str) -> Result<Self, BridgeError> {
        let service = param_service(node, ns, owner, true)?;
        let server = service.server_builder().create().map_err(transport(format!(
            "serving {} (is another {owner} running in namespace {ns}?)",
            ns.name(&format!("parameters/{owner}"))
        )))?;
        let changes_service = changes_service(node, ns)?;
        let changes =
            changes_service.publisher_builder().create().map_err(transport("announcing parameter changes"))?;
        let owner_code = PARAM_OWNERS.iter().position(|o| *o == owner).map_or(0, |i| i as u32 + 1);
        Ok(Self { _service: service, server, _changes_service: changes_service, changes, owner_code })
    }

    /// Announces a change applied (its APPLIED reply) to the recorders and viewers, naming its
    /// owner.
    #[inline]
    pub fn announce(&self, r: &ParamReply) -> Result<(), BridgeError> {
        let announced = ParamReply { reserved: self.owner_code, ..*r };
        self.changes.send_copy(announced).map(|_| ()).map_err(transport("announcing a parameter change"))
    }

    /// The next request waiting, if any (shared memory only: no system call, no allocation).
    #[inline]
    pub fn receive(&self) -> Result<Option<ParamCall>, BridgeError> {
        Ok(self.server.receive().map_err(transport("receiving a parameter request"))?.map(ParamCall))
    }
}

/// A tuner's end: asks every owner of a namespace that serves parameters.
pub struct ParamClient {
    _node: Node<ipc::Service>,
    clients: Vec<(&'static str, ParamService, Asker)>,
}

impl ParamClient {
    /// Opens the namespace's parameter services that exist, as the node `<ns>/tune-<pid>`.
    pub fn open(ns: &Namespace) -> Result<Self, BridgeError> {
        let node = node(ns, &format!("tune-{}", std::process::id()))?;
        let mut clients = Vec::new();
        for owner in PARAM_OWNERS {
            let Ok(service) = param_service(&node, ns, owner, false) else { continue };
            if service.dynamic_config().number_of_servers() == 0 {
                continue;
            }
            let client = service.client_builder().create().map_err(transport("creating a parameter client"))?;
            clients.push((owner, service, client));
        }
        Ok(Self { _node: node, clients })
    }

    /// The owners found.
    pub fn owners(&self) -> Vec<&'static str> {
        self.clients.iter().map(|(o, _, _)| *o).collect()
    }

    /// Sends `request` to every owner: the replies to come, each owner's.
    pub fn send(&self, request: ParamRequest) -> Result<Vec<ParamPending>, BridgeError> {
        let mut pending = Vec::with_capacity(self.clients.len());
        for (owner, _, client) in &self.clients {
            let p = client.send_copy(request).map_err(transport(format!("asking the {owner}")))?;
            pending.push(ParamPending { owner, pending: p, got: Vec::new() });
        }
        Ok(pending)
    }

    /// Sends `request` to `owner` alone (none of that name found: no request sent, none pending).
    pub fn send_to(&self, owner: &str, request: ParamRequest) -> Result<Vec<ParamPending>, BridgeError> {
        let mut pending = Vec::with_capacity(1);
        for (o, _, client) in self.clients.iter().filter(|(o, _, _)| *o == owner) {
            let p = client.send_copy(request).map_err(transport(format!("asking the {o}")))?;
            pending.push(ParamPending { owner: o, pending: p, got: Vec::new() });
        }
        Ok(pending)
    }

    /// Sends `request` to every owner and gathers their replies ([`collect_replies`]).
    pub fn ask(
        &self,
        request: ParamRequest,
        timeout: Duration,
    ) -> Result<Vec<(&'static str, Vec<ParamReply>)>, BridgeError> {
        collect_replies(self.send(request)?, timeout)
    }
}

/// A request sent to one owner, its replies to come.
pub struct ParamPending {
    owner: &'static str,
    pending: PendingResponse<ipc::Service, ParamRequest, (), ParamReply, ()>,
    got: Vec<ParamReply>,
}

/// Each owner's replies to the requests `pending`: until it sent `count` of them, or `timeout`
/// passed (an owner that gave fewer is returned with those).
pub fn collect_replies(
    mut pending: Vec<ParamPending>,
    timeout: Duration,
) -> Result<Vec<(&'static str, Vec<ParamReply>)>, BridgeError> {
    let start = Instant::now();
    loop {
        for p in &mut pending {
            while p.got.len() < PARAM_MAX_REPLIES {
                let Some(r) = p.pending.receive().map_err(transport("receiving a parameter reply"))? else { break };
                p.got.push(*r.payload());
            }
        }
        let done =
            pending.iter().all(|p| p.got.first().is_some_and(|first| p.got.len() >= first.count.max(1) as usize));
        if done || start.elapsed() >= timeout {
            return Ok(pending.into_iter().map(|p| (p.owner, p.got)).collect());
        }
        // Looked at every millisecond: the asker is a process beside a loop that may keep
        // every CPU busy, and wakes it no more than it must.
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// A listener to `<ns>/parameter_changes` (the plant's recorder, viz), with a node of its own.
pub struct ParamChanges {
    _node: Node<ipc::Service>,
    _service: ChangesService,
    subscriber: Subscriber<ipc::Service, ParamReply, ()>,
}

impl ParamChanges {
    /// Listens as the node `<ns>/<role>`.
    pub fn open(ns: &Namespace, role: &str) -> Result<Self, BridgeError> {
        let node = node(ns, role)?;
        let service = changes_service(&node, ns)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(PARAM_CHANGES_BUFFER)
            .create()
            .map_err(transport("listening to parameter changes"))?;
        Ok(Self { _node: node, _service: service, subscriber })
    }

    /// The next change announced, if one is waiting.
    pub fn receive(&self) -> Result<Option<ParamReply>, BridgeError> {
        Ok(self.subscriber.receive().map_err(transport("receiving a parameter change"))?.map(|s| *s.payload()))
    }
}
