//! Where this user's co-simulations over iceoryx2 live: one namespace per user, so that another
//! local user can neither stop, hang nor join them, and the one iceoryx2 [`Config`] every
//! process of the project (and a peer written in another language) uses.
//!
//! iceoryx2 0.10 keeps two kinds of files (read from its sources: `config.rs`, the
//! `posix_shared_memory` and `file` storages, `node/global_management_segment.rs`):
//!
//! * files under its **root path** (default `/tmp/iceoryx2/`: node directories and monitors,
//!   static service configs, event sockets). Our root path is `/tmp/nncontrol-<uid>/iceoryx2/`,
//!   inside a directory this module creates with mode 0700 and checks (owned by this user, no
//!   access for anyone else, not a symbolic link) before iceoryx2 touches it;
//! * shared memory in the flat `/dev/shm`, named `<prefix><type hash>_<name><suffix>` (the root
//!   path plays no part). Our prefix is `nnc<uid>_`. Segments are created owner-only (0600, the
//!   dynamic configs write-only until initialised), except the node counter (`…_node.0_10_0
//!   .global_mgmt`), which iceoryx2 makes world-writable (0666): it is narrowed to 0600 here
//!   right after it is created.
//!
//! `/dev/shm` is shared by every user, and names are predictable, so before a node is created
//! every object there with this namespace's prefix must be this user's: another user's object
//! (one made to be opened instead of ours) refuses the start with [`NamespaceError::Foreign`],
//! naming the file and its owner. A node counter left empty or unreadable by a process killed
//! while creating it (iceoryx2's open then waits without a bound) is removed, through
//! iceoryx2's own POSIX layer, once it is [`ABANDONED_AFTER`] old; a younger one is waited for
//! that long at most.
//!
//! iceoryx2 0.10 creates every segment except the node counter owner-only, so two users cannot
//! share a run over iceoryx2 even within a group (only its `dev_permissions` build makes them
//! world-readable and writable); a run between users goes over zenoh.
//!
//! `NNCONTROL_IPC_NAMESPACE=<name>` (letters, digits, `-`, `_`; at most 16) gives a separate
//! namespace of the same user: prefix `nnc<uid>_<name>_`, root path
//! `/tmp/nncontrol-<uid>/iceoryx2-<name>/`. Both sides of a run must use the same one.
//! iceoryx2's own config files (`config/iceoryx2.toml`, `~/.config/iceoryx2/`, `/etc/iceoryx2/`)
//! are not read: a file someone left in a shared working directory cannot move the namespace.

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path as IoxPath, SemanticString};
use iceoryx2_bb_posix::shared_memory::SharedMemory;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The environment variable that picks a namespace of the same user.
pub const NAMESPACE_ENV: &str = "NNCONTROL_IPC_NAMESPACE";

/// A node counter still empty or unreadable this long after its last change was abandoned by a
/// process killed while creating it (a live creator finishes within microseconds).
pub const ABANDONED_AFTER: Duration = Duration::from_secs(5);

/// Where shared-memory objects show in the file system (Linux).
const SHM_DIR: &str = "/dev/shm";

/// Why this user's namespace cannot be used.
#[derive(Debug, Clone, thiserror::Error)]
pub enum NamespaceError {
    #[error(
        "permission: {} belongs to {owner}, not to you ({me}); another local user may have made it \
         to stop or join your co-simulations. It is not used: ask that user or root to remove it \
         (or use another namespace: {NAMESPACE_ENV}=<name>)",
        path.display()
    )]
    Foreign {
        path: PathBuf,
        owner: String,
        me: String,
    },
    #[error("permission: {} {why}", path.display())]
    Unsafe { path: PathBuf, why: String },
    #[error("invalid {NAMESPACE_ENV}={0:?}: use ASCII letters, digits, '-' or '_' (at most 16)")]
    InvalidName(String),
    #[error("cannot prepare the iceoryx2 namespace in {}: {why}", path.display())]
    Io { path: PathBuf, why: String },
}

/// This process's namespace.
#[derive(Debug, Clone)]
pub struct Namespace {
    /// The directory only this user can enter (`/tmp/nncontrol-<uid>`).
    pub private_dir: PathBuf,
    /// iceoryx2's root path (`<private_dir>/iceoryx2[-<name>]/`).
    pub root: PathBuf,
    /// iceoryx2's prefix (`nnc<uid>_[<name>_]`).
    pub prefix: String,
    uid: u32,
}

/// The directory only this user can enter, for iceoryx2's files and the zenoh socket:
/// `/tmp/nncontrol-<uid>`, created 0700 and checked.
pub fn private_dir() -> Result<PathBuf, NamespaceError> {
    // SAFETY: geteuid has no preconditions.
    let uid = unsafe { libc::geteuid() };
    let dir = PathBuf::from(format!("/tmp/nncontrol-{uid}"));
    match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(NamespaceError::Io {
                path: dir,
                why: e.to_string(),
            })
        }
    }
    check_private(&dir, uid)?;
    Ok(dir)
}

/// `dir` is a directory (not a link) of `uid` that nobody else can enter; group or other access
/// bits on our own directory are removed.
fn check_private(dir: &Path, uid: u32) -> Result<(), NamespaceError> {
    let meta = std::fs::symlink_metadata(dir).map_err(|e| NamespaceError::Io {
        path: dir.to_owned(),
        why: e.to_string(),
    })?;
    if meta.uid() != uid {
        return Err(NamespaceError::Foreign {
            path: dir.to_owned(),
            owner: user_name(meta.uid()),
            me: user_name(uid),
        });
    }
    if !meta.is_dir() {
        return Err(NamespaceError::Unsafe {
            path: dir.to_owned(),
            why: "is not a directory (a symbolic link or a file): refused".to_owned(),
        });
    }
    if meta.mode() & 0o077 != 0 {
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700)).map_err(|e| {
            NamespaceError::Unsafe {
                path: dir.to_owned(),
                why: format!("is open to other users and cannot be closed ({e})"),
            }
        })?;
        tracing::warn!(dir = %dir.display(), "closed the namespace directory to other users (mode 0700)");
    }
    Ok(())
}

/// `name (uid N)`, or `uid N` for a user without a name.
fn user_name(uid: u32) -> String {
    let mut buf = vec![0 as libc::c_char; 1024];
    let mut pwd = std::mem::MaybeUninit::<libc::passwd>::zeroed();
    let mut found: *mut libc::passwd = std::ptr::null_mut();
    // SAFETY: valid buffers of the given sizes; `found` is set to `pwd` or null.
    let rc = unsafe {
        libc::getpwuid_r(
            uid,
            pwd.as_mut_ptr(),
            buf.as_mut_ptr(),
            buf.len(),
            &mut found,
        )
    };
    if rc == 0 && !found.is_null() {
        // SAFETY: getpwuid_r filled `pwd`, whose pw_name points into `buf`.
        let name = unsafe { std::ffi::CStr::from_ptr((*found).pw_name) };
        return format!("user {} (uid {uid})", name.to_string_lossy());
    }
    format!("uid {uid}")
}

impl Namespace {
    /// The namespace `name` of this user (`None`: the default one), its directory prepared.
    pub fn of(name: Option<&str>) -> Result<Self, NamespaceError> {
        // SAFETY: geteuid has no preconditions.
        let uid = unsafe { libc::geteuid() };
        if let Some(n) = name {
            let ok = !n.is_empty()
                && n.len() <= 16
                && n.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
            if !ok {
                return Err(NamespaceError::InvalidName(n.to_owned()));
            }
        }
        let private_dir = private_dir()?;
        let (root, prefix) = match &name {
            None => (private_dir.join("iceoryx2"), format!("nnc{uid}_")),
            Some(n) => (
                private_dir.join(format!("iceoryx2-{n}")),
                format!("nnc{uid}_{n}_"),
            ),
        };
        Ok(Self {
            private_dir,
            root,
            prefix,
            uid,
        })
    }

    /// The iceoryx2 config of this namespace (see [`iceoryx2_config`]).
    pub fn config(&self) -> Result<Config, NamespaceError> {
        let bad = |why: String| NamespaceError::Io {
            path: self.root.clone(),
            why,
        };
        let mut config = Config::default();
        // iceoryx2 joins file names to the root path as they are: it must end with '/'
        let root = format!("{}/", self.root.display());
        config
            .global
            .set_root_path(&IoxPath::new(root.as_bytes()).map_err(|e| bad(format!("{e:?}")))?);
        config.global.prefix =
            FileName::new(self.prefix.as_bytes()).map_err(|e| bad(format!("{e:?}")))?;
        // Not on destruction: a dead peer's resources are removed by the next start (and the
        // repair of `Endpoint::open`), so a run that lost its peer exits right after writing its
        // outputs instead of spending tens of ms of file removals with fsyncs on it.
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        // Nor on creation, nor when a service is opened: iceoryx2 0.10's cleanup of a dead node
        // waits without a bound on a service whose dynamic config that node left half-created
        // (seen after kills in the middle of start-up). The cleanups run on helper threads
        // instead (`ipc::bounded_cleanup`).
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
        Ok(config)
    }

    /// Every shared-memory object of this namespace must be this user's; the node counter is
    /// made owner-only; an abandoned node counter is removed (see the module docs).
    fn defend_shared_memory(&self) -> Result<(), NamespaceError> {
        let started = Instant::now();
        loop {
            let mut waiting = None;
            for name in SharedMemory::list() {
                let text = name.to_string();
                if !text.starts_with(&self.prefix) {
                    continue;
                }
                let path = Path::new(SHM_DIR).join(&text);
                let Ok(meta) = std::fs::symlink_metadata(&path) else {
                    continue; // removed meanwhile
                };
                if meta.uid() != self.uid {
                    return Err(NamespaceError::Foreign {
                        path,
                        owner: user_name(meta.uid()),
                        me: user_name(self.uid),
                    });
                }
                if !text.ends_with(".global_mgmt") {
                    continue;
                }
                let mode = meta.mode() & 0o777;
                let unfinished = meta.len() == 0 || mode & 0o400 == 0;
                if unfinished {
                    let age = meta
                        .modified()
                        .ok()
                        .and_then(|m| m.elapsed().ok())
                        .unwrap_or(Duration::ZERO);
                    if age >= ABANDONED_AFTER || started.elapsed() >= ABANDONED_AFTER {
                        // Our own, never finished: nobody can have it open as a counter (every
                        // open waits for a readable, sized segment).
                        match SharedMemory::remove(&name) {
                            Ok(_) => tracing::info!(
                                file = %path.display(),
                                "removed a node counter that a process killed while creating it left unfinished"
                            ),
                            Err(e) => {
                                return Err(NamespaceError::Io {
                                    path,
                                    why: format!(
                                        "an unfinished node counter cannot be removed: {e:?}"
                                    ),
                                })
                            }
                        }
                    } else {
                        waiting = Some(path);
                    }
                } else if mode & 0o077 != 0 {
                    narrow(&path)?;
                }
            }
            match waiting {
                None => return Ok(()),
                Some(path) => {
                    tracing::debug!(file = %path.display(), "a node counter is being created; waiting");
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
    }
}

/// Makes the shared-memory object at `path` (ours) owner-only.
fn narrow(path: &Path) -> Result<(), NamespaceError> {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600)).map_err(|e| {
        NamespaceError::Unsafe {
            path: path.to_owned(),
            why: format!("is writable by other users and cannot be made owner-only ({e})"),
        }
    })
}

static NAMESPACE: OnceLock<Result<(Namespace, Config), NamespaceError>> = OnceLock::new();

fn prepared() -> Result<&'static (Namespace, Config), NamespaceError> {
    NAMESPACE
        .get_or_init(|| {
            let name = std::env::var(NAMESPACE_ENV).ok();
            let ns = Namespace::of(name.as_deref().filter(|n| !n.is_empty()))?;
            let config = ns.config()?;
            Ok((ns, config))
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// The iceoryx2 config of every node, service lookup and cleanup of this process: iceoryx2's
/// defaults with this user's root path and prefix (see the module docs) and no dead-node
/// cleanup inside iceoryx2's own calls. The namespace's private directory is prepared and
/// checked on the first call.
pub fn iceoryx2_config() -> Result<&'static Config, NamespaceError> {
    prepared().map(|(_, config)| config)
}

/// This process's namespace (its directory prepared as by [`iceoryx2_config`]).
pub fn namespace() -> Result<&'static Namespace, NamespaceError> {
    prepared().map(|(ns, _)| ns)
}

/// Checks the namespace's shared memory before a node is created and after (see the module
/// docs): another user's object refuses it, the node counter is made owner-only, an abandoned
/// one removed.
pub fn defend_shared_memory() -> Result<(), NamespaceError> {
    namespace()?.defend_shared_memory()
}
