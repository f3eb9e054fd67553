//! # SCAENA Lab server
//!
//! A small local HTTP server for the interactive SCAENA Lab page. The page
//! (HTML, CSS and JavaScript in `web/`) is embedded in the binary and works
//! offline; the physics runs here, through the `scaena` library, behind a
//! JSON API documented in `API.md`:
//!
//! - `POST /api/render` — a scene (JSON) → images, float layers, results;
//! - `POST /api/png`, `POST /api/export/toml`, `POST /api/import`;
//! - `GET /api/presets`, `GET /api/presets/{name}`, `GET /api/initial`,
//!   `GET /api/info`, `GET /api/gels`, `GET /api/colours`.
//!
//! The server writes no files. Renders run on the blocking pool, a bounded
//! number at a time, with caps on size and work, so one client cannot stop
//! the others from being served.

mod api;
mod assets;
mod conn;
pub mod error;
mod guard;
pub mod limits;

pub use api::scene_toml;
pub use assets::offline_page;
pub use guard::HostPolicy;
pub use limits::Limits;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use scaena::scene::SceneFile;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

/// How the command line starts the Lab.
pub struct ServerConfig {
    pub addr: IpAddr,
    pub port: u16,
    /// The scene the page opens with (and returns to on "reset").
    pub initial_scene: SceneFile,
}

/// The Lab's router with the default limits and a loopback-only host policy.
pub fn router(initial_scene: SceneFile) -> Router {
    router_with(initial_scene, Limits::default(), HostPolicy::LoopbackOnly)
}

/// The Lab's router with the given limits and host policy. It does not
/// enforce the connection limits (timeouts, the cap on connections): those
/// are the server's, see [`start_with`].
pub fn router_with(initial_scene: SceneFile, limits: Limits, hosts: HostPolicy) -> Router {
    let body_limit = limits.max_body_bytes;
    let guard = guard::Guard::new(&limits, hosts);
    let state = Arc::new(api::AppState::new(initial_scene, limits));
    Router::new()
        .route("/", get(assets::index))
        .route("/index.html", get(assets::index))
        .route("/{file}", get(assets::file))
        .route("/api/info", get(api::info))
        .route("/api/initial", get(api::initial))
        .route("/api/presets", get(api::presets))
        .route("/api/presets/{name}", get(api::preset))
        .route("/api/gels", get(api::gels))
        .route("/api/colours", get(api::colours))
        .route("/api/render", post(api::render))
        .route("/api/png", post(api::png))
        .route("/api/figure", post(api::figure))
        .route("/api/export/toml", post(api::export_toml))
        .route("/api/import", post(api::import))
        .route(
            "/api/{*rest}",
            get(api::not_found_api).post(api::not_found_api),
        )
        .with_state(state)
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(axum::middleware::from_fn_with_state(guard, guard::guard))
}

/// The warning `run_blocking` prints when the Lab is reachable from other
/// computers (bound to a non-loopback address with `--allow-remote`).
#[must_use]
pub fn remote_warning(addr: SocketAddr) -> Option<String> {
    (!addr.ip().is_loopback()).then(|| {
        format!(
            "warning: the Lab listens on {addr}, beyond this computer (--allow-remote). Anyone who can \
             reach this address can open the Lab page, read its scenes and presets, and make this \
             computer render (its CPU and memory), without any password; the Host check that \
             protects the loopback Lab from DNS rebinding is off. Use it only on a network you trust."
        )
    })
}

/// A Lab server running on a thread of its own (for tests and embedding).
/// Dropping it stops the server.
pub struct RunningServer {
    pub addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl RunningServer {
    /// `http://ADDR:PORT/`.
    #[must_use]
    pub fn url(&self) -> String {
        url_of(self.addr)
    }

    /// Stop the server and wait for it.
    pub fn stop(mut self) {
        self.stop_inner();
    }

    fn stop_inner(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunningServer {
    fn drop(&mut self) {
        self.stop_inner();
    }
}

fn url_of(addr: SocketAddr) -> String {
    match addr.ip() {
        IpAddr::V6(ip) => format!("http://[{ip}]:{}/", addr.port()),
        IpAddr::V4(ip) => format!("http://{ip}:{}/", addr.port()),
    }
}

fn bind(config: &ServerConfig) -> Result<std::net::TcpListener, String> {
    let addr = SocketAddr::new(config.addr, config.port);
    let l =
        std::net::TcpListener::bind(addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    l.set_nonblocking(true)
        .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
    Ok(l)
}

fn policy_for(addr: IpAddr) -> HostPolicy {
    if addr.is_loopback() {
        HostPolicy::LoopbackOnly
    } else {
        HostPolicy::Any
    }
}

fn runtime() -> Result<tokio::runtime::Runtime, String> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the server runtime: {e}"))
}

/// Start the Lab on a background thread; port 0 picks a free port (see
/// [`RunningServer::addr`]).
///
/// # Errors
/// If the address cannot be bound or the runtime cannot start.
pub fn start(config: ServerConfig) -> Result<RunningServer, String> {
    start_with(config, Limits::default())
}

/// [`start`] with other limits.
///
/// # Errors
/// See [`start`].
pub fn start_with(config: ServerConfig, limits: Limits) -> Result<RunningServer, String> {
    let std_listener = bind(&config)?;
    let addr = std_listener.local_addr().map_err(|e| e.to_string())?;
    let rt = runtime()?;
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let app = router_with(
        config.initial_scene,
        limits.clone(),
        policy_for(config.addr),
    );
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), String>>();
    let thread = std::thread::Builder::new()
        .name("scaena-lab".into())
        .spawn(move || {
            rt.block_on(async move {
                let listener = match tokio::net::TcpListener::from_std(std_listener) {
                    Ok(l) => l,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return;
                    }
                };
                let _ = ready_tx.send(Ok(()));
                conn::serve(listener, app, &limits, async {
                    let _ = rx.await;
                })
                .await;
            });
        })
        .map_err(|e| format!("cannot start the server thread: {e}"))?;
    ready_rx.recv().map_err(|e| e.to_string())??;
    Ok(RunningServer {
        addr,
        shutdown: Some(tx),
        thread: Some(thread),
    })
}

/// Run the Lab until Ctrl-C. Prints `SCAENA Lab: http://ADDR:PORT/` on
/// stdout once it is listening.
///
/// # Errors
/// If the address cannot be bound or the runtime cannot start.
pub fn run_blocking(config: ServerConfig) -> Result<(), String> {
    let std_listener = bind(&config)?;
    let addr = std_listener.local_addr().map_err(|e| e.to_string())?;
    let limits = Limits::default();
    let app = router_with(
        config.initial_scene,
        limits.clone(),
        policy_for(config.addr),
    );
    let rt = runtime()?;
    rt.block_on(async move {
        let listener =
            tokio::net::TcpListener::from_std(std_listener).map_err(|e| e.to_string())?;
        println!("SCAENA Lab: {}", url_of(addr));
        println!("(Ctrl-C stops the server)");
        if let Some(w) = remote_warning(addr) {
            eprintln!("{w}");
        }
        conn::serve(listener, app, &limits, async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls() {
        assert_eq!(
            url_of(
                "127.0.0.1:8135"
                    .parse()
                    .unwrap_or(SocketAddr::from(([0, 0, 0, 0], 0)))
            ),
            "http://127.0.0.1:8135/"
        );
        assert_eq!(
            url_of(SocketAddr::new(
                IpAddr::V6(std::net::Ipv6Addr::LOCALHOST),
                80
            )),
            "http://[::1]:80/"
        );
    }

    #[test]
    fn every_colour_name_is_known_to_the_library() {
        for n in scaena::colour::named::COLOUR_NAMES {
            assert!(scaena::colour::named::parse_colour_name(n).is_some(), "{n}");
        }
    }

    #[test]
    fn presets_export_to_toml_and_back() {
        for p in scaena::presets::PRESETS {
            let file = scaena::scene::parse_toml(p.toml).unwrap_or_default();
            let text = scene_toml(&file)
                .map_err(|e| e.0.message)
                .unwrap_or_default();
            let back = scaena::scene::parse_toml(&text);
            assert_eq!(
                back.as_ref().ok(),
                Some(&file),
                "{}: {text}\n{back:?}",
                p.name
            );
        }
    }
}
