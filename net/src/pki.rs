//! The keys of `orchestrator agent --init`: a private certificate authority made for one
//! agent, the agent's certificate (for the addresses and names it is reached at) and a
//! run's certificate, all signed by that authority, so that the agent and a run
//! authenticate each other by mutual TLS ([`crate::LinkTls`]) and nobody else gets in.
//!
//! Existing files are never replaced: a user's keys are not lost by running `--init`
//! twice. Private keys are written readable by their owner only (0600).
//!
//! `agent --issue-run` ([`issue_run`]) signs more run certificates with the authority
//! kept in that folder (one per operator or CI runner, each naming its holder), and
//! [`validity_of`] / [`check_current`] read a certificate's dates so that an expired one
//! is named before a link is tried.

mod dates;
mod issue;

pub use dates::{check_current, now, validity_of, Validity};
pub use issue::{issue_run, IssueRun, Issued, Lifetime, RUN_NAME_RULE};

use std::fmt;
use std::io::Write;
use std::net::IpAddr;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose,
};
use time::OffsetDateTime;

/// zenoh's usual port, the agent's when none is given.
pub const DEFAULT_PORT: u16 = 7447;

/// How long the certificates are valid when not told: a year.
pub const DEFAULT_VALIDITY: Duration = Duration::from_secs(365 * 24 * 3600);

/// How far before now the certificates start, so that a machine whose clock is a little
/// behind accepts them at once.
const CLOCK_SKEW: Duration = Duration::from_secs(3600);

/// The file names `init` writes in its folder.
pub const CA_CERTIFICATE: &str = "ca.pem";
pub const CA_KEY: &str = "ca.key";
pub const AGENT_CERTIFICATE: &str = "agent.pem";
pub const AGENT_KEY: &str = "agent.key";
pub const RUN_CERTIFICATE: &str = "run.pem";
pub const RUN_KEY: &str = "run.key";
/// What `init` was asked (host, names, port): `issue_run` re-creates the authority's
/// name from it and prints the same `[hosts.NAME]` table.
pub const AGENT_RECORD: &str = "agent.json";

/// What went wrong making the keys.
#[derive(Debug, thiserror::Error)]
pub enum PkiError {
    /// No address or name to put in the agent's certificate.
    #[error("the agent needs at least one address or DNS name it is reached at (e.g. 192.0.2.7 or agent1.lab)")]
    NoNames,
    /// An address or name that cannot be in a certificate.
    #[error("'{name}' is neither an IP address nor a DNS name: {why}")]
    BadName { name: String, why: String },
    /// A host name that a scenario's `[hosts.NAME]` cannot have.
    #[error("'{0}' is not a host name: a letter or '_' followed by letters, digits, '_' or '-', at most 32 characters")]
    BadHost(String),
    /// A validity that is zero or beyond what a certificate can say.
    #[error("a validity of {0:?} is not one: give at least a day, at most 100 years")]
    BadValidity(Duration),
    /// One of the files exists already: nothing was written.
    #[error("{path} exists already: keys are never replaced (move it away, or give another folder); nothing was written")]
    Exists { path: PathBuf },
    /// Reading the folder or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// rcgen refused to make a key or a certificate.
    #[error("making {what}: {why}")]
    Generate { what: &'static str, why: String },
    /// A run certificate's holder name that cannot be one.
    #[error("'{0}' is not a name for a run certificate: {RUN_NAME_RULE}")]
    BadRunName(String),
    /// A file `issue_run` needs is not in the folder.
    #[error("{path} is missing: {why}")]
    Missing { path: PathBuf, why: &'static str },
    /// A certificate, key or record that cannot be read as one.
    #[error("{path}: not {what}: {why}")]
    Unreadable {
        path: PathBuf,
        what: &'static str,
        why: String,
    },
    /// The new certificate does not verify against the folder's `ca.pem`: its `ca.key`
    /// or `agent.json` is not the one `--init` made with it.
    #[error("{ca}: a certificate signed with {key} does not verify against it ({why}): the folder's ca.key or agent.json is not the one --init made with this ca.pem; nothing was written")]
    NotThisAuthority {
        ca: PathBuf,
        key: PathBuf,
        why: String,
    },
    /// The authority is past its end: nothing it signs is trusted any more.
    #[error("{path}: the authority expired on {on} (UTC): a certificate it signs would be refused; make new keys with --init in another folder")]
    AuthorityExpired { path: PathBuf, on: String },
    /// A certificate would be valid after its authority's end.
    #[error("a certificate valid until {until} would outlive its authority ({ca}, valid until {authority_until}, UTC): give fewer --days, or make new keys with --init")]
    OutlivesAuthority {
        ca: PathBuf,
        until: String,
        authority_until: String,
    },
    /// A certificate past its validity: the other side would refuse it.
    #[error("{what} {path} expired on {on} (UTC): the other side refuses it; {remedy}")]
    Expired {
        what: &'static str,
        path: PathBuf,
        on: String,
        remedy: &'static str,
    },
    /// A certificate whose validity has not begun (or a clock behind).
    #[error("{what} {path} is valid only from {from} (UTC), and this machine's clock says {now}: the other side refuses it until then (or its clock is wrong)")]
    NotYetValid {
        what: &'static str,
        path: PathBuf,
        from: String,
        now: String,
    },
}

/// What to make the keys for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentInit {
    /// The agent's name in scenarios (`[hosts.NAME]`).
    pub host: String,
    /// The IP addresses and DNS names the agent is reached at: its certificate's subject
    /// alternative names, which a run checks against the endpoint it connects to. The
    /// first is the endpoint's.
    pub names: Vec<String>,
    /// The port the agent listens on.
    pub port: u16,
    /// How long the three certificates are valid from now.
    pub valid_for: Duration,
}

/// Who must have a written file, and whether it must stay secret.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holder {
    /// Needed by no running process, only to sign new certificates (`issue_run`):
    /// whoever holds the authority's key can make certificates the agent trusts.
    Authority,
    /// The agent's machine, and the machines of every run.
    Both,
    /// The agent's machine only.
    Agent,
    /// The orchestrator's machine (each run that uses this agent).
    Run,
}

/// One file `init` wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    pub path: PathBuf,
    pub holder: Holder,
    /// A private key (written 0600): copied only over a trusted channel, never shown.
    pub private: bool,
}

/// What [`init`] wrote; its `Display` is the instructions printed to the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Initialized {
    pub dir: PathBuf,
    pub host: String,
    /// `tls/ADDRESS:PORT`, the first name's.
    pub endpoint: String,
    pub names: Vec<String>,
    pub files: Vec<Written>,
    /// The certificates are valid until then (UTC).
    pub not_after: OffsetDateTime,
}

impl Initialized {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The agent's TLS files, as the agent is to use them.
    pub fn agent_tls(&self) -> crate::LinkTls {
        crate::LinkTls {
            certificate: self.path(AGENT_CERTIFICATE),
            key: self.path(AGENT_KEY),
            ca: self.path(CA_CERTIFICATE),
        }
    }

    /// A run's TLS files, as the orchestrator is to use them.
    pub fn run_tls(&self) -> crate::LinkTls {
        crate::LinkTls {
            certificate: self.path(RUN_CERTIFICATE),
            key: self.path(RUN_KEY),
            ca: self.path(CA_CERTIFICATE),
        }
    }

    /// The agent's command line on its machine.
    pub fn agent_command(&self) -> String {
        let tls = self.agent_tls();
        format!(
            "orchestrator agent --listen {} --certificate {} --key {} --ca {} --allow KIND[,KIND…]",
            self.endpoint,
            tls.certificate.display(),
            tls.key.display(),
            tls.ca.display()
        )
    }

    /// The table to paste into a scenario, with the paths of the files beside it.
    pub fn hosts_table(&self) -> String {
        format!(
            "[hosts.{}]\nendpoint = \"{}\"\ncertificate = \"{RUN_CERTIFICATE}\"\nkey = \"{RUN_KEY}\"\nca = \"{CA_CERTIFICATE}\"\n",
            self.host, self.endpoint
        )
    }
}

impl fmt::Display for Initialized {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let date = day(self.not_after);
        writeln!(
            f,
            "Keys for agent '{}' ({}) in {}:",
            self.host,
            self.names.join(", "),
            self.dir.display()
        )?;
        for w in &self.files {
            let name = w.path.file_name().unwrap_or_default().to_string_lossy();
            let role = match (w.holder, w.private) {
                (Holder::Authority, true) => {
                    "the authority's key, PRIVATE: signs certificates the agent trusts (agent --issue-run); no running process needs it: move it to offline storage with agent.json and ca.pem (or delete it, then new keys mean a new --init)"
                }
                (Holder::Authority, false) => {
                    "what --init was asked (host, names, port): agent --issue-run reads it beside ca.key"
                }
                (Holder::Both, _) => "the authority's certificate: stays on the agent's machine, and is copied to the orchestrator's",
                (Holder::Agent, false) => "the agent's certificate: stays on the agent's machine",
                (Holder::Agent, true) => "the agent's key, PRIVATE: stays on the agent's machine",
                (Holder::Run, false) => "the run's certificate: copy to the orchestrator's machine",
                (Holder::Run, true) => {
                    "the run's key, PRIVATE: copy to the orchestrator's machine over a trusted channel (scp), nowhere else"
                }
            };
            writeln!(f, "  {name:<10} {role}")?;
        }
        writeln!(f)?;
        writeln!(f, "On the agent's machine, run:")?;
        writeln!(f, "  {}", self.agent_command())?;
        writeln!(f)?;
        writeln!(
            f,
            "In the scenario, with {RUN_CERTIFICATE}, {RUN_KEY} and {CA_CERTIFICATE} beside it (paths are relative to the scenario file):"
        )?;
        write!(f, "{}", self.hosts_table())?;
        writeln!(f)?;
        writeln!(
            f,
            "Only holders of a certificate signed by this authority can reach the agent, and a run accepts the agent only at {}.",
            self.names.join(", ")
        )?;
        writeln!(
            f,
            "The certificates are valid until {date} (UTC). More run certificates (one per operator or CI runner): orchestrator agent --issue-run {} --name WHO.",
            self.dir.display()
        )?;
        writeln!(
            f,
            "There is no revocation: if a key leaks, make new keys in another folder and replace all of them."
        )
    }
}

/// Makes the authority, the agent's and a run's keys in `dir` (made if missing), never
/// replacing a file: if any of the seven exists, nothing is written.
pub fn init(dir: &Path, request: &AgentInit) -> Result<Initialized, PkiError> {
    if !valid_host_name(&request.host) {
        return Err(PkiError::BadHost(request.host.clone()));
    }
    if request.names.is_empty() {
        return Err(PkiError::NoNames);
    }
    for name in &request.names {
        check_name(name)?;
    }
    if request.valid_for < Duration::from_secs(24 * 3600)
        || request.valid_for > Duration::from_secs(100 * 366 * 24 * 3600)
    {
        return Err(PkiError::BadValidity(request.valid_for));
    }
    let files = [
        (CA_CERTIFICATE, Holder::Both, false),
        (CA_KEY, Holder::Authority, true),
        (AGENT_CERTIFICATE, Holder::Agent, false),
        (AGENT_KEY, Holder::Agent, true),
        (RUN_CERTIFICATE, Holder::Run, false),
        (RUN_KEY, Holder::Run, true),
        (AGENT_RECORD, Holder::Authority, false),
    ];
    for (name, _, _) in files {
        let path = dir.join(name);
        match std::fs::symlink_metadata(&path) {
            Ok(_) => return Err(PkiError::Exists { path }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => return Err(PkiError::Io { path, source }),
        }
    }

    let (not_before, not_after) = validity(request.valid_for)?;
    let mut contents = make(request, not_before, not_after)?;
    let record = AgentRecord {
        host: request.host.clone(),
        names: request.names.clone(),
        port: request.port,
    };
    contents.push(
        serde_json::to_string_pretty(&record).map_err(|e| PkiError::Generate {
            what: AGENT_RECORD,
            why: e.to_string(),
        })? + "\n",
    );

    if !dir.exists() {
        std::fs::create_dir_all(dir).map_err(|source| PkiError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        // A folder of keys is its owner's only.
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700)).map_err(
            |source| PkiError::Io {
                path: dir.to_path_buf(),
                source,
            },
        )?;
    }
    let mut written: Vec<Written> = Vec::new();
    for ((name, holder, private), text) in files.into_iter().zip(contents) {
        let path = dir.join(name);
        if let Err(e) = write_new(&path, &text, private) {
            // All or nothing: a half-made set is removed (only the files made just now).
            for w in &written {
                let _ = std::fs::remove_file(&w.path);
            }
            return Err(e);
        }
        written.push(Written {
            path,
            holder,
            private,
        });
    }
    // Absolute, so that the printed command line and paths hold from any folder.
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    let files = written
        .into_iter()
        .map(|w| Written {
            path: dir.join(w.path.file_name().unwrap_or_default()),
            ..w
        })
        .collect();
    Ok(Initialized {
        dir,
        host: request.host.clone(),
        endpoint: endpoint_of(&request.names, request.port),
        names: request.names.clone(),
        files,
        not_after,
    })
}

/// The PEM texts of the first six files, in the order of `init`'s list.
fn make(
    request: &AgentInit,
    not_before: OffsetDateTime,
    not_after: OffsetDateTime,
) -> Result<Vec<String>, PkiError> {
    let failed = |what: &'static str| {
        move |e: rcgen::Error| PkiError::Generate {
            what,
            why: e.to_string(),
        }
    };

    let ca_key = generate("the authority's key")?;
    let ca = authority_params(&request.host, not_before, not_after);
    let ca_cert = ca
        .self_signed(&ca_key)
        .map_err(failed("the authority's certificate"))?;
    let issuer = Issuer::new(ca, &ca_key);

    // The agent's certificate serves (it is the TLS server) and the run's is a client's
    // only: a stolen agent key cannot pose as a run to another agent of this authority.
    let agent_key = generate("the agent's key")?;
    let mut agent = dated(
        CertificateParams::new(request.names.clone()).map_err(failed("the agent's names"))?,
        format!("simbench agent {}", request.host),
        not_before,
        not_after,
    );
    agent.is_ca = IsCa::ExplicitNoCa;
    agent.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    agent.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth];
    let agent_cert = agent
        .signed_by(&agent_key, &issuer)
        .map_err(failed("the agent's certificate"))?;

    let run_key = generate("the run's key")?;
    let run_cert = run_params(
        format!("simbench run for agent {}", request.host),
        not_before,
        not_after,
    )
    .signed_by(&run_key, &issuer)
    .map_err(failed("the run's certificate"))?;

    Ok(vec![
        ca_cert.pem(),
        ca_key.serialize_pem(),
        agent_cert.pem(),
        agent_key.serialize_pem(),
        run_cert.pem(),
        run_key.serialize_pem(),
    ])
}

fn generate(what: &'static str) -> Result<KeyPair, PkiError> {
    KeyPair::generate().map_err(|e| PkiError::Generate {
        what,
        why: e.to_string(),
    })
}

/// A certificate's dates and subject (organisation and common name).
fn dated(
    mut p: CertificateParams,
    cn: String,
    not_before: OffsetDateTime,
    not_after: OffsetDateTime,
) -> CertificateParams {
    p.not_before = not_before;
    p.not_after = not_after;
    let mut dn = DistinguishedName::new();
    dn.push(DnType::OrganizationName, "simbench");
    dn.push(DnType::CommonName, cn);
    p.distinguished_name = dn;
    p.use_authority_key_identifier_extension = true;
    p
}

/// The authority of agent `host`. `issue_run` signs with these parameters re-made from
/// `agent.json` (an issuer is its name, key identifier method, key usages and key), so
/// they must stay what `init` used.
fn authority_params(
    host: &str,
    not_before: OffsetDateTime,
    not_after: OffsetDateTime,
) -> CertificateParams {
    let mut ca = dated(
        CertificateParams::default(),
        format!("simbench agent '{host}' authority"),
        not_before,
        not_after,
    );
    // It signs end certificates only, no intermediate authority.
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    ca
}

/// A run's certificate: a TLS client's only.
fn run_params(
    cn: String,
    not_before: OffsetDateTime,
    not_after: OffsetDateTime,
) -> CertificateParams {
    let mut run = dated(CertificateParams::default(), cn, not_before, not_after);
    run.is_ca = IsCa::ExplicitNoCa;
    run.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    run.extended_key_usages = vec![ExtendedKeyUsagePurpose::ClientAuth];
    run
}

/// What `init` was asked, kept beside the keys as [`AGENT_RECORD`].
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct AgentRecord {
    host: String,
    names: Vec<String>,
    port: u16,
}

/// `tls/ADDRESS:PORT` for the first name (an IPv6 address bracketed).
fn endpoint_of(names: &[String], port: u16) -> String {
    let first = names.first().map(String::as_str).unwrap_or_default();
    let address = match first.parse::<IpAddr>() {
        Ok(IpAddr::V6(v6)) => format!("[{v6}]"),
        _ => first.to_string(),
    };
    format!("tls/{address}:{port}")
}

/// A UTC date as the user reads it.
pub fn day(t: OffsetDateTime) -> String {
    format!("{:04}-{:02}-{:02}", t.year(), t.month() as u8, t.day())
}

/// A UTC instant to the second.
pub fn instant(t: OffsetDateTime) -> String {
    format!(
        "{} {:02}:{:02}:{:02}",
        day(t),
        t.hour(),
        t.minute(),
        t.second()
    )
}

/// From a little before now to `valid_for` after now.
fn validity(valid_for: Duration) -> Result<(OffsetDateTime, OffsetDateTime), PkiError> {
    let bad_clock = |why: String| PkiError::Generate {
        what: "the validity dates",
        why,
    };
    let now = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_err(|e| bad_clock(format!("the clock is before 1970: {e}")))?;
    let at = |secs: u64| {
        OffsetDateTime::from_unix_timestamp(secs as i64)
            .map_err(|e| bad_clock(format!("{secs} s after 1970: {e}")))
    };
    let from = now.saturating_sub(CLOCK_SKEW).as_secs();
    let until = (now + valid_for).as_secs();
    Ok((at(from)?, at(until)?))
}

/// Writes a new file (refused if one exists), a private key readable by its owner only.
fn write_new(path: &Path, text: &str, private: bool) -> Result<(), PkiError> {
    let io = |source| PkiError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut options = std::fs::OpenOptions::new();
    options
        .write(true)
        .create_new(true)
        .mode(if private { 0o600 } else { 0o644 });
    let mut file = options.open(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AlreadyExists {
            PkiError::Exists {
                path: path.to_path_buf(),
            }
        } else {
            io(e)
        }
    })?;
    file.write_all(text.as_bytes()).map_err(io)?;
    file.sync_all().map_err(io)
}

/// An IP address, or a DNS name: labels of letters, digits and '-', dot-separated.
fn check_name(name: &str) -> Result<(), PkiError> {
    if name.parse::<IpAddr>().is_ok() {
        return Ok(());
    }
    let bad = |why: &str| PkiError::BadName {
        name: name.to_string(),
        why: why.to_string(),
    };
    if name.is_empty() || name.len() > 253 {
        return Err(bad("a DNS name has 1 to 253 characters"));
    }
    for label in name.trim_end_matches('.').split('.') {
        if label.is_empty() || label.len() > 63 {
            return Err(bad("each dot-separated part has 1 to 63 characters"));
        }
        if !label.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
            return Err(bad("a DNS name has letters, digits, '-' and dots only"));
        }
        if label.starts_with('-') || label.ends_with('-') {
            return Err(bad("a part of a DNS name does not begin or end with '-'"));
        }
    }
    Ok(())
}

/// As a scenario's `[hosts.NAME]` accepts (scenario/src/hosts.rs).
fn valid_host_name(name: &str) -> bool {
    let mut chars = name.chars();
    name.len() <= 32
        && chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> AgentInit {
        AgentInit {
            host: "agent1".into(),
            names: vec!["192.0.2.7".into(), "agent1.lab".into()],
            port: DEFAULT_PORT,
            valid_for: DEFAULT_VALIDITY,
        }
    }

    #[test]
    fn writes_seven_files_keys_private_and_says_what_goes_where() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("keys");
        let done = init(&dir, &request()).expect("init");
        assert_eq!(done.endpoint, "tls/192.0.2.7:7447");
        assert_eq!(done.files.len(), 7);
        for w in &done.files {
            let meta = std::fs::metadata(&w.path).unwrap();
            let mode = meta.permissions().mode() & 0o777;
            let text = std::fs::read_to_string(&w.path).unwrap();
            if w.path.ends_with(AGENT_RECORD) {
                let record: AgentRecord = serde_json::from_str(&text).expect(AGENT_RECORD);
                assert_eq!(
                    record,
                    AgentRecord {
                        host: "agent1".into(),
                        names: vec!["192.0.2.7".into(), "agent1.lab".into()],
                        port: DEFAULT_PORT,
                    }
                );
            } else if w.private {
                assert_eq!(mode, 0o600, "{}", w.path.display());
                assert!(text.starts_with("-----BEGIN PRIVATE KEY-----"), "{text}");
            } else {
                assert!(text.starts_with("-----BEGIN CERTIFICATE-----"), "{text}");
            }
        }
        let dir_mode = std::fs::metadata(&dir).unwrap().permissions().mode() & 0o777;
        assert_eq!(dir_mode, 0o700);
        let text = done.to_string();
        for needle in [
            "[hosts.agent1]",
            "endpoint = \"tls/192.0.2.7:7447\"",
            "certificate = \"run.pem\"",
            "orchestrator agent --listen tls/192.0.2.7:7447",
            "ca.key",
            "PRIVATE",
            "no revocation",
            "--issue-run",
        ] {
            assert!(text.contains(needle), "'{needle}' not in:\n{text}");
        }
    }

    #[test]
    fn never_replaces_a_file_and_writes_nothing_then() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join(RUN_KEY), "mine").unwrap();
        let e = init(tmp.path(), &request()).unwrap_err();
        assert!(
            matches!(&e, PkiError::Exists { path } if path.ends_with(RUN_KEY)),
            "{e}"
        );
        assert!(e.to_string().contains("never replaced"), "{e}");
        assert_eq!(
            std::fs::read_to_string(tmp.path().join(RUN_KEY)).unwrap(),
            "mine"
        );
        assert!(!tmp.path().join(CA_KEY).exists(), "nothing else written");
        // A second init over a complete set is refused too.
        let other = tempfile::tempdir().unwrap();
        init(other.path(), &request()).unwrap();
        let before = std::fs::read(other.path().join(CA_KEY)).unwrap();
        assert!(matches!(
            init(other.path(), &request()),
            Err(PkiError::Exists { .. })
        ));
        assert_eq!(std::fs::read(other.path().join(CA_KEY)).unwrap(), before);
    }

    #[test]
    fn bad_requests_are_named() {
        let tmp = tempfile::tempdir().unwrap();
        let mut r = request();
        r.names.clear();
        assert!(matches!(init(tmp.path(), &r), Err(PkiError::NoNames)));
        let mut r = request();
        r.names.push("bad name!".into());
        let e = init(tmp.path(), &r).unwrap_err();
        assert!(e.to_string().contains("'bad name!'"), "{e}");
        let mut r = request();
        r.host = "1st".into();
        assert!(matches!(init(tmp.path(), &r), Err(PkiError::BadHost(_))));
        let mut r = request();
        r.valid_for = Duration::ZERO;
        assert!(matches!(
            init(tmp.path(), &r),
            Err(PkiError::BadValidity(_))
        ));
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn an_ipv6_endpoint_is_bracketed() {
        let tmp = tempfile::tempdir().unwrap();
        let mut r = request();
        r.names = vec!["2001:db8::7".into()];
        r.port = 7000;
        let done = init(tmp.path(), &r).unwrap();
        assert_eq!(done.endpoint, "tls/[2001:db8::7]:7000");
    }
}
