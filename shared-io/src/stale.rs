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

use crate::service_flavour::Svc;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;
use iceoryx2::service::service_hash::ServiceHash;
use iceoryx2_cal::named_concept::{
    NamedConceptConfiguration, NamedConceptDoesExistError, NamedConceptMgmt,
};
use std::time::Duration;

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

/// iceoryx2's dynamic service configs (shared memory `<prefix>…<unique id>.dynamic`).
type DynamicConfigStorage = <Svc as iceoryx2::service::Service>::DynamicStorage<
    iceoryx2::service::dynamic_config::DynamicConfig<<Svc as iceoryx2::service::Service>::Bag>,
>;
type DynamicConfigStorageConfig = <DynamicConfigStorage as NamedConceptMgmt>::Configuration;

/// A dynamic config older than this that is still not readable is abandoned (see
/// [`remove_abandoned_dynamic_configs`]).
pub const ABANDONED_AFTER: Duration = Duration::from_secs(5);

fn dynamic_config_storage(config: &Config) -> DynamicConfigStorageConfig {
    DynamicConfigStorageConfig::default()
        .prefix(&config.global.prefix)
        .suffix(&config.global.service.dynamic_config_storage_suffix)
        .path_hint(config.global.root_path())
}

/// Where the shared-memory object of `name` shows in the file system (Linux: /dev/shm), to read
/// its mode and age; nothing is removed through this path.
fn shm_path(cfg: &DynamicConfigStorageConfig, name: &FileName) -> std::path::PathBuf {
    let file = cfg.path_for(name).file_name();
    std::path::Path::new("/dev/shm").join(String::from_utf8_lossy(file.as_bytes()).as_ref())
}

/// Removes the dynamic configs that a process killed while creating a service left behind.
///
/// iceoryx2 0.10 creates a dynamic config write-only, sizes and initialises it, and only then
/// makes it readable; a process killed in between leaves an empty write-only segment that no
/// one can ever open. Every dead-node cleanup that meets it (`remove_stale_resources` opens the
/// dead node's services' dynamic configs without a time limit) then waits forever, and it holds
/// the dead node's cleanup while it waits: seen after kills during start-up, it kept the ports
/// of later runs' dead peers from being removed ("run id already has a controller") and hung
/// the start of a restarted pair. A live creator makes the segment readable within
/// microseconds of creating it, so a segment still unreadable `older_than` after its last
/// change is abandoned. It is removed through iceoryx2's own storage layer (never by hand), and
/// a cleanup already waiting on it then finds it gone and goes on. Returns how many were
/// removed.
pub fn remove_abandoned_dynamic_configs(config: &Config, older_than: Duration) -> usize {
    use std::os::unix::fs::PermissionsExt;
    let cfg = dynamic_config_storage(config);
    let Ok(names) = DynamicConfigStorage::list_cfg(&cfg) else {
        return 0;
    };
    let mut removed = 0;
    for name in names {
        let Ok(meta) = std::fs::metadata(shm_path(&cfg, &name)) else {
            continue;
        };
        let unreadable = meta.permissions().mode() & 0o400 == 0;
        let age = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .unwrap_or(Duration::ZERO);
        if !(unreadable && age >= older_than) {
            continue;
        }
        // SAFETY: the segment was never made readable, so no process has opened it as a
        // dynamic config (every open waits for the read permission) and no port uses it; its
        // creator stopped before finishing it `older_than` ago.
        if let Ok(true) = unsafe { DynamicConfigStorage::remove_cfg(&name, &cfg) } {
            removed += 1;
        }
    }
    if removed > 0 {
        tracing::info!(
            removed,
            "removed the dynamic configs of services whose creators died while creating them"
        );
    }
    removed
}

/// How often an [`AbandonedSweeper`] sweeps.
const SWEEP_INTERVAL: Duration = Duration::from_millis(250);

/// Sweeps abandoned dynamic configs ([`remove_abandoned_dynamic_configs`]) on a thread of its
/// own until dropped. Opening a run can itself wait forever on a segment a creator killed
/// between `shm_open` and `ftruncate` left empty (iceoryx2 0.10's open retries a zero-sized
/// mapping without looking at its timeout), and a restart right after the kill meets such a
/// segment while it is younger than [`ABANDONED_AFTER`]: the sweeper removes it once it is old
/// enough, and the blocked open then finds it gone and goes on.
pub struct AbandonedSweeper {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl AbandonedSweeper {
    pub fn start() -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let flag = std::sync::Arc::clone(&stop);
        let spawned = std::thread::Builder::new()
            .name("iceoryx2-sweep".into())
            .spawn(move || {
                let Ok(config) = crate::ipc_namespace::iceoryx2_config() else {
                    return;
                };
                while !flag.load(Ordering::Acquire) {
                    remove_abandoned_dynamic_configs(config, ABANDONED_AFTER);
                    std::thread::sleep(SWEEP_INTERVAL);
                }
            });
        if let Err(e) = spawned {
            tracing::debug!("no sweeper thread for abandoned dynamic configs: {e}");
        }
        Self { stop }
    }
}

impl Drop for AbandonedSweeper {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;
    use std::sync::Arc;

    /// A shared-memory object named as iceoryx2 names a dynamic config, created with `mode`
    /// and last changed `age` ago (what a creator leaves when it dies right after `shm_open`).
    fn segment(cfg: &DynamicConfigStorageConfig, id: u128, mode: u32, age: Duration) -> FileName {
        let name = FileName::new(id.to_string().as_bytes()).unwrap();
        let file = cfg.path_for(&name).file_name();
        let shm = CString::new(format!("/{}", String::from_utf8_lossy(file.as_bytes()))).unwrap();
        // SAFETY: a NUL-terminated name; the descriptor is closed below.
        let fd = unsafe {
            libc::shm_open(
                shm.as_ptr(),
                libc::O_CREAT | libc::O_EXCL | libc::O_WRONLY,
                mode as libc::mode_t,
            )
        };
        assert!(fd >= 0, "shm_open {shm:?}");
        let then = std::time::SystemTime::now() - age;
        let since = then.duration_since(std::time::UNIX_EPOCH).unwrap();
        let t = libc::timespec {
            tv_sec: since.as_secs() as libc::time_t,
            tv_nsec: since.subsec_nanos() as libc::c_long,
        };
        // SAFETY: a valid descriptor and two timespecs.
        unsafe {
            assert_eq!(libc::futimens(fd, [t, t].as_ptr()), 0);
            libc::close(fd);
        }
        name
    }

    fn exists(cfg: &DynamicConfigStorageConfig, name: &FileName) -> bool {
        shm_path(cfg, name).exists()
    }

    #[test]
    fn only_old_unreadable_dynamic_configs_are_removed() {
        let config = crate::ipc_namespace::iceoryx2_config().unwrap();
        let cfg = dynamic_config_storage(config);
        let base = u128::from(std::process::id()) * 1_000_000_000 + 987_654_321;
        let abandoned = segment(&cfg, base, 0o200, Duration::from_secs(60));
        let young = segment(&cfg, base + 1, 0o200, Duration::ZERO);
        let readable = segment(&cfg, base + 2, 0o600, Duration::from_secs(60));
        assert!(DynamicConfigStorage::list_cfg(&cfg)
            .unwrap()
            .contains(&abandoned));

        remove_abandoned_dynamic_configs(config, ABANDONED_AFTER);

        let kept = (exists(&cfg, &young), exists(&cfg, &readable));
        for name in [&young, &readable] {
            // SAFETY: this test's own segments.
            let _ = unsafe { DynamicConfigStorage::remove_cfg(name, &cfg) };
        }
        assert!(
            !exists(&cfg, &abandoned),
            "the abandoned segment is removed"
        );
        assert_eq!(kept, (true, true), "a young or a readable segment is kept");
    }

    #[test]
    fn the_sweeper_removes_what_appears_while_it_runs_and_stops_when_dropped() {
        let config = crate::ipc_namespace::iceoryx2_config().unwrap();
        let cfg = dynamic_config_storage(config);
        let base = u128::from(std::process::id()) * 1_000_000_000 + 987_654_400;
        let sweeper = AbandonedSweeper::start();
        let abandoned = segment(&cfg, base, 0o200, Duration::from_secs(60));
        let start = std::time::Instant::now();
        while exists(&cfg, &abandoned) && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(!exists(&cfg, &abandoned), "removed while the sweeper runs");
        let stop = Arc::clone(&sweeper.stop);
        drop(sweeper);
        // the thread sees the flag within one interval and lets go of it
        let start = std::time::Instant::now();
        while Arc::strong_count(&stop) > 1 && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert_eq!(Arc::strong_count(&stop), 1, "the sweeper thread ended");
    }
}
