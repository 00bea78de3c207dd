//! `hil services`: the live services and nodes of a namespace.

use anyhow::Result;
use bridge::Namespace;
use bridge_runtime::cli::namespace;

/// `hil services`.
#[derive(Debug, Clone, clap::Args)]
pub struct ServicesArgs {
    /// Namespace to list.
    #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Lists them, as a table or JSON.
pub fn main(a: &ServicesArgs) -> Result<()> {
    let (ns, json) = (&a.namespace, a.json);
    let services = bridge_runtime::registry::list_services(ns)?;
    let nodes = bridge_runtime::registry::list_nodes(ns)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "domain": bridge::service::domain().as_str(), "services": services, "nodes": nodes })
            )?
        );
        return Ok(());
    }
    println!(
        "namespace {ns}, domain {} (file prefix {}): {} services, {} nodes",
        bridge::service::domain(),
        bridge::service::domain().prefix(),
        services.len(),
        nodes.len()
    );
    for s in &services {
        println!(
            "  service {:<40} {:<18} {:<32} {} nodes",
            s.name,
            s.pattern,
            s.payload.as_deref().unwrap_or("-"),
            s.nodes
        );
    }
    for n in &nodes {
        println!("  node    {:<40} pid {:<8} {}", n.name, n.pid, n.state);
    }
    Ok(())
}
