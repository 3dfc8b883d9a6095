//! Repair of a run id whose services were left half-created by a process killed during start-up.
//!
//! iceoryx2 creates a service in steps: a *service tag* in the creating node's directory, then
//! the static config (a file that stays in its "being created" state — readable by nobody else —
//! until it is complete), then the service's resources and the dynamic config. A process killed
//! between those steps leaves
//!
//! * a static config in creation: every later open waits for it and fails with
//!   `HangsInCreation`, forever (iceoryx2 0.10's dead-node cleanup never lists files in creation);
//! * or a complete static config without its dynamic config (same symptom);
//! * and, if it died while writing its own service tag, a tag in creation that keeps the dead
//!   node's directory from being removed, so every start counts one more failed cleanup.
//!
//! [`repair`] removes exactly those leftovers for the services of one run, with iceoryx2's own
//! layers (its static-storage concept and `Node::force_remove_service`), and only when no live
//! node holds a tag for the service: a live creator writes its tag before the static config,
//! so a half-created service without a live tag holder belongs to a dead process. Nothing else is
//! touched, and nothing under /dev/shm is removed by hand.

use crate::ipc::Svc;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use iceoryx2::service::service_hash::ServiceHash;
use iceoryx2_cal::named_concept::{
    NamedConceptConfiguration, NamedConceptDoesExistError, NamedConceptMgmt,
};

type Storage = <Svc as iceoryx2::service::Service>::StaticStorage;
type StorageConfig = <Storage as NamedConceptMgmt>::Configuration;

/// One service of a run, as iceoryx2 names it.
#[derive(Debug, Clone)]
pub struct RunService {
    pub name: String,
    pub pattern: MessagingPattern,
}

/// What [`repair`] removed.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Repaired {
    /// Services removed because they were left half-created by a dead process.
    pub services: Vec<String>,
    /// Service tags in creation removed from dead nodes (they blocked the nodes' cleanup).
    pub dead_node_tags: usize,
}

impl Repaired {
    pub fn is_empty(&self) -> bool {
        self.services.is_empty() && self.dead_node_tags == 0
    }
}

fn service_hash(s: &RunService) -> Option<(ServiceName, ServiceHash)> {
    let name = ServiceName::new(&s.name).ok()?;
    let hash = ServiceHash::new::<<Svc as iceoryx2::service::Service>::ServiceNameHasher>(
        &name, s.pattern,
    );
    Some((name, hash))
}

fn file_name(hash: &ServiceHash) -> Option<FileName> {
    FileName::new(hash.as_str().as_bytes()).ok()
}

/// Where iceoryx2 keeps static service configs (`<root>/services/iox2_<hash>.service`).
fn static_config_storage(config: &Config) -> Option<StorageConfig> {
    let mut path: Path = *config.global.root_path();
    path.add_path_entry(&config.global.service.directory).ok()?;
    Some(
        StorageConfig::default()
            .prefix(&config.global.prefix)
            .suffix(&config.global.service.static_config_storage_suffix)
            .path_hint(&path),
    )
}

/// Where iceoryx2 keeps a node's service tags (`<root>/nodes/<id>/iox2_<hash>.service_tag`).
fn service_tag_storage(config: &Config, node_id: u128) -> Option<StorageConfig> {
    let mut path = config.global.node_dir();
    let dir = FileName::new(node_id.to_string().as_bytes()).ok()?;
    path.add_path_entry(&dir.into()).ok()?;
    Some(
        StorageConfig::default()
            .prefix(&config.global.prefix)
            .suffix(&config.global.node.service_tag_suffix)
            .path_hint(&path),
    )
}

/// Present = complete or in creation.
fn present(name: &FileName, cfg: &StorageConfig) -> bool {
    matches!(
        Storage::does_exist_cfg(name, cfg),
        Ok(true) | Err(NamedConceptDoesExistError::UnderlyingResourcesBeingSetUp)
    )
}

fn in_creation(name: &FileName, cfg: &StorageConfig) -> bool {
    matches!(
        Storage::does_exist_cfg(name, cfg),
        Err(NamedConceptDoesExistError::UnderlyingResourcesBeingSetUp)
    )
}

/// The ids of the nodes that are dead and of those that may be alive (alive, inaccessible or
/// undefined: treated as alive, so nothing they might be creating is removed).
fn node_ids(node: &Node<Svc>) -> (Vec<u128>, Vec<u128>) {
    let own = node.id().value();
    let (mut dead, mut others) = (Vec::new(), Vec::new());
    let _ = Node::<Svc>::list(node.config(), |state| {
        match state {
            NodeState::Dead(v) => dead.push(v.id().value()),
            NodeState::Alive(v) => others.push(v.id().value()),
            NodeState::Inaccessible(id) | NodeState::Undefined(id) => others.push(id.value()),
        }
        CallbackProgression::Continue
    });
    others.retain(|id| *id != own);
    (dead, others)
}

/// Removes what dead processes left half-created of `services` (see the module docs).
pub fn repair(node: &Node<Svc>, services: &[RunService]) -> Repaired {
    let config = node.config();
    let mut out = Repaired::default();
    let Some(statics) = static_config_storage(config) else {
        return out;
    };
    for s in services {
        let Some((name, hash)) = service_hash(s) else {
            continue;
        };
        let Some(file) = file_name(&hash) else {
            continue;
        };
        // Observe the service first, then the nodes: a live creator's tag exists before its
        // static config does, so it is seen below.
        let static_in_creation = in_creation(&file, &statics);
        let incomplete = !static_in_creation
            && matches!(
                Svc::details(&name, config, s.pattern),
                Ok(Some(d)) if d.dynamic_details.is_none()
            );
        let (dead, others) = node_ids(node);
        for id in &dead {
            if let Some(tags) = service_tag_storage(config, *id) {
                // SAFETY: the tag belongs to a dead node; nobody else writes it.
                if in_creation(&file, &tags) && unsafe { Storage::remove_cfg(&file, &tags) }.is_ok()
                {
                    out.dead_node_tags += 1;
                }
            }
        }
        if !(static_in_creation || incomplete) {
            continue;
        }
        let held = others
            .iter()
            .any(|id| service_tag_storage(config, *id).is_some_and(|tags| present(&file, &tags)));
        if held {
            tracing::debug!(service = %s.name, "service in creation by a live process; waiting for it");
            continue;
        }
        let removed = if static_in_creation {
            // SAFETY: no live node holds a tag for the service, so its creator is dead and
            // nobody else can write it (it exists, so nobody else can create it).
            unsafe { Storage::remove_cfg(&file, &statics) }.unwrap_or(false)
        } else {
            // SAFETY: as above; the service has no dynamic config, so no port uses it.
            unsafe { node.force_remove_service(&name, s.pattern) }.unwrap_or(false)
        };
        if removed {
            out.services.push(s.name.clone());
        }
    }
    out
}

/// Cleans up dead nodes and says, once, which could not be cleaned and why: at warn level if a
/// dead node still holds one of `services` (ours), at debug level otherwise.
pub fn cleanup_dead_nodes(node: &Node<Svc>, services: &[RunService]) {
    let c = node.try_cleanup_dead_nodes();
    if c.cleanups > 0 {
        tracing::info!(
            cleaned = c.cleanups,
            "removed the resources of dead nodes left by crashed processes"
        );
    }
    if c.failed_cleanups == 0 {
        return;
    }
    let config = node.config();
    let files: Vec<FileName> = services
        .iter()
        .filter_map(service_hash)
        .filter_map(|(_, h)| file_name(&h))
        .collect();
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    let _ = Node::<Svc>::list(config, |state| {
        if let NodeState::Dead(v) = state {
            let id = v.id().value();
            let name = v
                .details()
                .as_ref()
                .map_or_else(|| "?".to_owned(), |d| d.name().as_str().to_owned());
            let had_details = v.details().is_some();
            let reason = match v.try_remove_stale_resources() {
                Ok(()) => return CallbackProgression::Continue,
                // Its details are gone but its directory is not: a file the process was
                // writing when it died (iceoryx2 does not list files in creation).
                Err(e) if !had_details => {
                    format!("{e:?}: a half-written file remains in its node directory")
                }
                Err(e) => format!("{e:?}"),
            };
            let holds_ours = service_tag_storage(config, id)
                .is_some_and(|tags| files.iter().any(|f| present(f, &tags)));
            let line = format!("node {id} ({name}): {reason}");
            if holds_ours {
                ours.push(line);
            } else {
                theirs.push(line);
            }
        }
        CallbackProgression::Continue
    });
    if !ours.is_empty() {
        tracing::warn!(
            "dead nodes of this run could not be cleaned up: {}",
            ours.join("; ")
        );
    }
    if !theirs.is_empty() {
        tracing::debug!(
            "dead nodes of other runs could not be cleaned up (not ours, left alone): {}",
            theirs.join("; ")
        );
    }
}
