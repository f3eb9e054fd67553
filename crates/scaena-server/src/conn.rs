//! The server's connections: accepting them, their timeouts, and the cap on
//! how many stay open.
//!
//! `axum::serve` keeps every connection for as long as the client likes,
//! with no timeout on the request head. Here each connection is served by
//! hyper's HTTP/1 connection on a task of its own that the server can close:
//!
//! - the request head must arrive within [`Limits::header_timeout_ms`] of the
//!   moment the server starts waiting for it (hyper's header read timeout);
//! - a connection with no request in flight and no byte received for
//!   [`Limits::idle_timeout_ms`] is closed;
//! - a request must be answered (its whole answer sent) within
//!   [`Limits::request_timeout_ms`], or its connection is closed;
//! - at most [`Limits::max_connections`] are open: when a new one arrives
//!   at the cap, the longest-idle connection is closed to make room (then one
//!   still sending its request head, then one sending its body, then the
//!   oldest of the rest), so the newest, the user's page, always gets in.
//!
//! - when the server ends a connection itself after an answer (a 413 sent
//!   before the body was read, say), it closes its sending side and then
//!   reads and discards what the client still sends, for at most
//!   [`LINGER`] and [`LINGER_BYTES`], before closing the socket: closing a
//!   socket with unread bytes makes the kernel send a reset, and a reset
//!   arriving at the client before it reads the answer destroys the
//!   answer (the "lingering close" of HTTP servers).
//!
//! The body's own absolute deadline is in `guard.rs` (it reads the body).

use crate::limits::Limits;
use axum::Router;
use axum::body::Body;
use bytes::Bytes;
use http_body::{Body as HttpBody, Frame, SizeHint};
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::HashMap;
use std::convert::Infallible;
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncReadExt as _, AsyncWrite, AsyncWriteExt as _, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, watch};
use tower::ServiceExt as _;

/// What one connection is doing, for the timeouts and the choice of which
/// to close at the cap.
#[derive(Debug)]
pub struct ConnInfo {
    id: u64,
    /// The server's clock (see [`Clock`]).
    clock: Clock,
    /// Requests whose answer is not yet fully sent (0 or 1 over HTTP/1).
    requests: AtomicUsize,
    /// When `requests` last became 0 (or the connection opened), ms.
    idle_since_ms: AtomicU64,
    /// When the request in flight started, ms.
    busy_since_ms: AtomicU64,
    /// Bytes received so far, and the count when it last became idle.
    bytes_read: AtomicU64,
    bytes_at_idle: AtomicU64,
    /// The request in flight is still sending its body.
    reading_body: AtomicBool,
    /// Close at once (the cap needs the room).
    kill: Notify,
}

/// Milliseconds since the server started.
#[derive(Debug, Clone, Copy)]
struct Clock(Instant);

impl Clock {
    fn now_ms(self) -> u64 {
        u64::try_from(self.0.elapsed().as_millis()).unwrap_or(u64::MAX)
    }
}

/// How close a connection is to doing useful work: the lowest is closed
/// first at the cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Phase {
    /// Nothing in flight, nothing received since the last answer.
    Idle,
    /// Bytes of a request head received, no request yet.
    Head,
    /// A request whose body is still arriving.
    Body,
    /// A request being worked on or answered.
    Work,
}

impl ConnInfo {
    fn new(id: u64, clock: Clock) -> Self {
        let now = clock.now_ms();
        ConnInfo {
            id,
            clock,
            requests: AtomicUsize::new(0),
            idle_since_ms: AtomicU64::new(now),
            busy_since_ms: AtomicU64::new(now),
            bytes_read: AtomicU64::new(0),
            bytes_at_idle: AtomicU64::new(0),
            reading_body: AtomicBool::new(false),
            kill: Notify::new(),
        }
    }

    fn phase(&self) -> Phase {
        if self.requests.load(Ordering::SeqCst) == 0 {
            if self.bytes_read.load(Ordering::SeqCst) == self.bytes_at_idle.load(Ordering::SeqCst) {
                Phase::Idle
            } else {
                Phase::Head
            }
        } else if self.reading_body.load(Ordering::SeqCst) {
            Phase::Body
        } else {
            Phase::Work
        }
    }

    /// When the connection entered its phase (older is closed first).
    fn since_ms(&self) -> u64 {
        if self.requests.load(Ordering::SeqCst) == 0 {
            self.idle_since_ms.load(Ordering::SeqCst)
        } else {
            self.busy_since_ms.load(Ordering::SeqCst)
        }
    }

    /// The request in flight is reading its body (`true`) or done with it.
    pub fn set_reading_body(&self, reading: bool) {
        self.reading_body.store(reading, Ordering::SeqCst);
    }

    fn start_request(self: &Arc<Self>) -> InFlight {
        self.busy_since_ms
            .store(self.clock.now_ms(), Ordering::SeqCst);
        self.requests.fetch_add(1, Ordering::SeqCst);
        InFlight(self.clone())
    }
}

/// A request in flight, from the moment hyper hands it over until its
/// answer's body is sent (or dropped).
#[derive(Debug)]
struct InFlight(Arc<ConnInfo>);

impl Drop for InFlight {
    fn drop(&mut self) {
        let c = &self.0;
        c.reading_body.store(false, Ordering::SeqCst);
        c.bytes_at_idle
            .store(c.bytes_read.load(Ordering::SeqCst), Ordering::SeqCst);
        c.idle_since_ms.store(c.clock.now_ms(), Ordering::SeqCst);
        c.requests.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The answer's body, holding its request's [`InFlight`] until it is sent.
struct TrackedBody {
    inner: Body,
    _in_flight: InFlight,
}

impl HttpBody for TrackedBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        Pin::new(&mut self.inner).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

/// The socket, counting the bytes it receives (so that a connection sending
/// a request head slowly is told apart from an idle one).
struct CountingIo {
    inner: TcpStream,
    info: Arc<ConnInfo>,
}

impl AsyncRead for CountingIo {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        let n = buf.filled().len() - before;
        if n > 0 {
            self.info.bytes_read.fetch_add(n as u64, Ordering::SeqCst);
        }
        r
    }
}

impl AsyncWrite for CountingIo {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write(cx, buf)
    }
    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }
    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write_vectored(cx, bufs)
    }
    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }
}

/// The router as hyper's service for one connection: each request carries
/// its connection's [`ConnInfo`] (as an extension) and is tracked until
/// its answer is sent.
#[derive(Clone)]
struct ConnService {
    router: Router,
    info: Arc<ConnInfo>,
}

impl hyper::service::Service<hyper::Request<Incoming>> for ConnService {
    type Response = hyper::Response<TrackedBody>;
    type Error = Infallible;
    type Future = Pin<Box<dyn Future<Output = Result<Self::Response, Infallible>> + Send>>;

    fn call(&self, req: hyper::Request<Incoming>) -> Self::Future {
        let in_flight = self.info.start_request();
        let mut req = req.map(Body::new);
        req.extensions_mut().insert(self.info.clone());
        let router = self.router.clone();
        Box::pin(async move {
            let resp = match router.oneshot(req).await {
                Ok(r) => r,
                Err(e) => match e {},
            };
            Ok(resp.map(|inner| TrackedBody {
                inner,
                _in_flight: in_flight,
            }))
        })
    }
}

/// The open connections.
#[derive(Default)]
struct Registry {
    open: Mutex<HashMap<u64, Arc<ConnInfo>>>,
}

impl Registry {
    fn len(&self) -> usize {
        self.open.lock().map_or(0, |m| m.len())
    }

    /// Close the connection least worth keeping (see the module's doc).
    fn evict_one(&self) {
        let victim = self.open.lock().ok().and_then(|m| {
            m.values()
                .min_by_key(|c| (c.phase(), c.since_ms(), c.id))
                .cloned()
        });
        if let Some(v) = victim {
            self.remove(v.id);
            v.kill.notify_one();
        }
    }

    fn insert(&self, c: Arc<ConnInfo>) {
        if let Ok(mut m) = self.open.lock() {
            m.insert(c.id, c);
        }
    }

    fn remove(&self, id: u64) {
        if let Ok(mut m) = self.open.lock() {
            m.remove(&id);
        }
    }
}

/// Removes a connection from the registry when its task ends.
struct Registered<'a>(&'a Registry, u64);

impl Drop for Registered<'_> {
    fn drop(&mut self) {
        self.0.remove(self.1);
    }
}

/// How long a connection the server ends goes on reading (and discarding)
/// what the client still sends, so that its answer is not destroyed by a
/// reset (see the module's doc).
pub const LINGER: Duration = Duration::from_secs(2);
/// How many bytes a lingering connection reads at most before closing.
pub const LINGER_BYTES: u64 = 16 << 20;

/// Close `stream` after an answer: send FIN, then read and discard what the
/// client still sends until it closes, [`LINGER`] passes or
/// [`LINGER_BYTES`] have come.
async fn linger_close(mut stream: TcpStream) {
    if stream.shutdown().await.is_err() {
        return;
    }
    let drain = async {
        let mut buf = vec![0u8; 64 << 10];
        let mut total = 0u64;
        while total < LINGER_BYTES {
            match stream.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => total += n as u64,
            }
        }
    };
    let _ = tokio::time::timeout(LINGER, drain).await;
}

/// Timeouts of one connection.
#[derive(Debug, Clone, Copy)]
struct Timeouts {
    header: Duration,
    idle: Duration,
    request: Duration,
    /// How long a connection asked to close gracefully may take.
    grace: Duration,
}

impl Timeouts {
    fn of(limits: &Limits) -> Self {
        Timeouts {
            header: Duration::from_millis(limits.header_timeout_ms.max(1)),
            idle: Duration::from_millis(limits.idle_timeout_ms.max(1)),
            request: Duration::from_millis(limits.request_timeout_ms.max(1)),
            grace: Duration::from_secs(5),
        }
    }
}

async fn serve_connection(
    stream: TcpStream,
    router: Router,
    info: Arc<ConnInfo>,
    registry: Arc<Registry>,
    t: Timeouts,
    mut shutdown: watch::Receiver<bool>,
) {
    let _registered = Registered(&registry, info.id);
    let io = TokioIo::new(CountingIo {
        inner: stream,
        info: info.clone(),
    });
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(t.header)
        .keep_alive(true);
    let service = ConnService {
        router,
        info: info.clone(),
    };
    let mut conn = builder.serve_connection(io, service);
    let tick_every =
        (t.idle.min(t.request) / 4).clamp(Duration::from_millis(20), Duration::from_millis(500));
    let mut tick = tokio::time::interval(tick_every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut closing: Option<Instant> = None;
    let ms = |d: Duration| u64::try_from(d.as_millis()).unwrap_or(u64::MAX);
    // Whether hyper ended the connection itself after its last answer (then
    // the socket is closed with a linger), rather than being cut off.
    let mut ended = false;
    loop {
        tokio::select! {
            r = std::future::poll_fn(|cx| conn.poll_without_shutdown(cx)) => {
                ended = r.is_ok() && closing.is_none();
                break;
            }
            () = info.kill.notified() => break,
            r = shutdown.changed(), if closing.is_none() => {
                if r.is_err() || *shutdown.borrow() {
                    Pin::new(&mut conn).graceful_shutdown();
                    closing = Some(Instant::now());
                }
            }
            _ = tick.tick() => {
                let now = info.clock.now_ms();
                let expired = match info.phase() {
                    Phase::Idle => now.saturating_sub(info.idle_since_ms.load(Ordering::SeqCst)) >= ms(t.idle),
                    // The head timeout is hyper's.
                    Phase::Head => false,
                    Phase::Body | Phase::Work => now.saturating_sub(info.busy_since_ms.load(Ordering::SeqCst)) >= ms(t.request),
                };
                if expired || closing.is_some_and(|c| c.elapsed() >= t.grace) {
                    break;
                }
            }
        }
    }
    if ended {
        linger_close(conn.into_parts().io.into_inner().inner).await;
    }
}

/// Serve `router` on `listener` until `shutdown` completes; then stop
/// accepting, let the requests in flight finish (up to a few seconds) and
/// return.
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: &Limits,
    shutdown: impl Future<Output = ()>,
) {
    let registry = Arc::new(Registry::default());
    let clock = Clock(Instant::now());
    let t = Timeouts::of(limits);
    let cap = limits.max_connections.max(1);
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut tasks = tokio::task::JoinSet::new();
    let mut next_id = 0u64;
    tokio::pin!(shutdown);
    loop {
        while tasks.try_join_next().is_some() {}
        tokio::select! {
            () = &mut shutdown => break,
            r = listener.accept() => match r {
                Ok((stream, _)) => {
                    let _ = stream.set_nodelay(true);
                    while registry.len() >= cap {
                        registry.evict_one();
                    }
                    next_id += 1;
                    let info = Arc::new(ConnInfo::new(next_id, clock));
                    registry.insert(info.clone());
                    tasks.spawn(serve_connection(
                        stream,
                        router.clone(),
                        info,
                        registry.clone(),
                        t,
                        stop_rx.clone(),
                    ));
                }
                Err(_) => {
                    // Out of file descriptors (or a connection reset before
                    // it was accepted): make room and try again shortly.
                    registry.evict_one();
                    tokio::time::sleep(Duration::from_millis(20)).await;
                }
            }
        }
    }
    drop(listener);
    let _ = stop_tx.send(true);
    let _ = tokio::time::timeout(t.grace + Duration::from_secs(1), async {
        while tasks.join_next().await.is_some() {}
    })
    .await;
    tasks.abort_all();
}
