//! Where the recording goes, with the conventions of Rerun's own SDKs: spawn a viewer, connect
//! to one over gRPC, serve the web viewer on localhost, or save an `.rrd` file.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rerun::{RecordingStream, RecordingStreamBuilder};

pub use bridge_runtime::cli::viz::DEFAULT_URL;
use bridge_runtime::cli::viz::SinkArgs;

/// A sink.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// Start a local `rerun` viewer (from `pip install rerun-sdk==0.36.3`) and stream to it.
    Spawn,
    /// Stream to a running viewer over gRPC.
    Connect(String),
    /// Serve the data over gRPC and the web viewer over HTTP, on localhost.
    ServeWeb {
        /// gRPC port.
        grpc_port: u16,
        /// HTTP port of the web viewer.
        web_port: u16,
    },
    /// Write an `.rrd` file.
    Save(PathBuf),
}

impl Sink {
    /// The sink viz's flags name (`--spawn` where none is given).
    pub fn of(a: &SinkArgs) -> Self {
        if let Some(path) = &a.save {
            Self::Save(path.clone())
        } else if let Some(url) = &a.connect {
            Self::Connect(url.clone())
        } else if a.serve_web {
            Self::ServeWeb { grpc_port: a.grpc_port, web_port: a.web_port }
        } else {
            Self::Spawn
        }
    }
}

/// An open recording and what must live as long as it.
pub struct Recording {
    /// The stream to log to.
    pub stream: RecordingStream,
    _web_server: Option<Box<dyn std::any::Any>>,
    /// Where a person can look, for the log.
    pub where_to_look: String,
}

/// Opens `sink` for application `app` with `blueprint` active.
pub fn open(app: &'static str, sink: &Sink, blueprint: rerun::blueprint::Blueprint) -> Result<Recording> {
    // Columns go out in batches already: the row batcher needs to wake only rarely.
    let batching = rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::from_millis(500),
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    };
    let builder = RecordingStreamBuilder::new(app).with_blueprint(blueprint).batcher_config(batching);
    let (stream, web_server, where_to_look): (RecordingStream, Option<Box<dyn std::any::Any>>, String) = match sink {
        Sink::Spawn => {
            let stream = builder.spawn().map_err(|e| {
                // Rerun's own message is a paragraph of install hints: its first line is the cause.
                let text = e.to_string();
                let cause = text.lines().next().unwrap_or_default().trim().trim_end_matches('.');
                anyhow::anyhow!("cannot start a Rerun viewer ({cause}): install it with `pip install rerun-sdk==0.36.3` (it puts `rerun` on the PATH), or use --save FILE.rrd")
            })?;
            (stream, None, "the spawned Rerun viewer".into())
        }
        Sink::Connect(url) => {
            let stream = builder.connect_grpc_opts(url.clone()).with_context(|| format!("connecting to {url}"))?;
            (stream, None, format!("the viewer at {url}"))
        }
        Sink::ServeWeb { grpc_port, web_port } => {
            let stream = builder
                .serve_grpc_opts("127.0.0.1", *grpc_port, rerun::ServerOptions::default())
                .with_context(|| format!("serving gRPC on 127.0.0.1:{grpc_port}"))?;
            let url = format!("rerun+http://127.0.0.1:{grpc_port}/proxy");
            let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
                bind_ip: "127.0.0.1".into(),
                web_port: (*web_port).into(),
                connect_to: vec![url.clone()],
                open_browser: false,
                ..Default::default()
            })
            .with_context(|| format!("serving the web viewer on 127.0.0.1:{web_port}"))?;
            let look = format!("http://127.0.0.1:{web_port}/?url={}", url.replace(':', "%3A").replace('/', "%2F"));
            (stream, Some(Box::new(server) as Box<dyn std::any::Any>), look)
        }
        Sink::Save(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            }
            let stream = builder.save(path).with_context(|| format!("creating {}", path.display()))?;
            (stream, None, path.display().to_string())
        }
    };
    Ok(Recording { stream, _web_server: web_server, where_to_look })
}
