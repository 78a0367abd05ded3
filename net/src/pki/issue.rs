//! `agent --issue-run DIR --name WHO`: one more run certificate signed by the authority
//! `--init` left in DIR, for another operator's laptop or a CI runner, without a new
//! authority (which would un-trust every run).
//!
//! rcgen loads an existing CA certificate only with its `x509-parser` feature; instead the
//! issuer is re-made from what rcgen signs with (the authority's name, key identifier
//! method and key usages, re-created from `agent.json` as `init` made them, and `ca.key`),
//! and the new certificate is verified against the folder's `ca.pem` (with webpki, as the
//! agent's TLS does) before anything is written.

use std::fmt;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rcgen::{Issuer, KeyPair};
use rustls_pki_types::{CertificateDer, UnixTime};
use time::OffsetDateTime;

use super::{
    authority_params, check_name, day, endpoint_of, generate, now, run_params, valid_host_name,
    validity_of, write_new, AgentRecord, Holder, PkiError, Validity, Written, AGENT_RECORD,
    CA_CERTIFICATE, CA_KEY, CLOCK_SKEW, DEFAULT_VALIDITY,
};

/// What a run certificate's holder may be called (it is in file names and the CN).
pub const RUN_NAME_RULE: &str = "1 to 64 letters, digits, '-', '_' or '.', beginning with a letter or digit (e.g. laptop-anna, ci-runner-3)";

/// How long the new certificate is valid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lifetime {
    /// A year ([`DEFAULT_VALIDITY`]), or until the authority's end if that is sooner.
    Default,
    /// From now for this long (at least a day), within the authority's validity.
    For(Duration),
    /// Exactly these dates (UTC), within the authority's end: a certificate that starts
    /// later, or (in tests) one already expired.
    Between {
        not_before: OffsetDateTime,
        not_after: OffsetDateTime,
    },
}

/// One more run certificate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IssueRun {
    /// Who holds it: its common name and file names say so (`run-NAME.pem`).
    pub name: String,
    pub lifetime: Lifetime,
    /// Where to write it (made if missing); `None`: the authority's folder. Elsewhere, a
    /// copy of `ca.pem` goes beside it, so that the folder is all a run needs.
    pub out: Option<PathBuf>,
}

/// What [`issue_run`] wrote; its `Display` is the instructions printed to the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issued {
    /// Where the files are (absolute).
    pub dir: PathBuf,
    pub name: String,
    pub host: String,
    pub endpoint: String,
    /// The agent's names (`agent.json`), which the endpoint must use one of.
    pub names: Vec<String>,
    /// The new files; `ca.pem`'s copy only if it was written now.
    pub files: Vec<Written>,
    pub validity: Validity,
    /// The authority's end, after which nothing it signed is trusted.
    pub authority_until: OffsetDateTime,
}

impl Issued {
    pub fn certificate_file(&self) -> String {
        format!("run-{}.pem", self.name)
    }

    pub fn key_file(&self) -> String {
        format!("run-{}.key", self.name)
    }

    /// The run's TLS files, as the orchestrator is to use them.
    pub fn run_tls(&self) -> crate::LinkTls {
        crate::LinkTls {
            certificate: self.dir.join(self.certificate_file()),
            key: self.dir.join(self.key_file()),
            ca: self.dir.join(CA_CERTIFICATE),
        }
    }

    /// The table to paste into a scenario, with the files beside it.
    pub fn hosts_table(&self) -> String {
        format!(
            "[hosts.{}]\nendpoint = \"{}\"\ncertificate = \"{}\"\nkey = \"{}\"\nca = \"{CA_CERTIFICATE}\"\n",
            self.host,
            self.endpoint,
            self.certificate_file(),
            self.key_file()
        )
    }
}

impl fmt::Display for Issued {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "A run certificate for '{}', agent '{}', in {}:",
            self.name,
            self.host,
            self.dir.display()
        )?;
        let file_name = |w: &Written| {
            w.path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        };
        let width = self
            .files
            .iter()
            .map(|w| file_name(w).len())
            .max()
            .unwrap_or(0);
        for w in &self.files {
            let file = file_name(w);
            let role = match (w.holder, w.private) {
                (_, true) => "its key, PRIVATE: copy to that machine over a trusted channel (scp), nowhere else",
                (Holder::Both, false) => "the authority's certificate (a copy): copy beside it",
                _ => "its certificate: copy to the machine that runs the orchestrator",
            };
            writeln!(f, "  {file:<width$} {role}")?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "In the scenario, with {}, {} and {CA_CERTIFICATE} beside it (paths are relative to the scenario file):",
            self.certificate_file(),
            self.key_file()
        )?;
        write!(f, "{}", self.hosts_table())?;
        writeln!(f)?;
        writeln!(
            f,
            "The agent admits it as it runs now (same authority, nothing to restart); it is valid until {} (UTC), the authority until {}.",
            day(self.validity.not_after),
            day(self.authority_until)
        )?;
        writeln!(
            f,
            "There is no revocation: to stop trusting one run certificate, let it expire (a short --days), or make new keys with --init and issue the others again."
        )
    }
}

/// Signs a run certificate for `request.name` with the authority in `dir` (its `ca.pem`,
/// `ca.key` and `agent.json`), never replacing a file: if one of them exists, nothing is
/// written.
pub fn issue_run(dir: &Path, request: &IssueRun) -> Result<Issued, PkiError> {
    if !valid_run_name(&request.name) {
        return Err(PkiError::BadRunName(request.name.clone()));
    }
    let ca_path = dir.join(CA_CERTIFICATE);
    let key_path = dir.join(CA_KEY);
    let record_path = dir.join(AGENT_RECORD);
    let ca_pem = read(
        &ca_path,
        "the authority's certificate is needed, beside its key: give the folder --init wrote",
    )?;
    let ca_key_pem = read(
        &key_path,
        "--issue-run signs with the authority's key: bring it back from where it is kept offline (if it was deleted, new run certificates mean a new --init)",
    )?;
    let record_text = read(
        &record_path,
        "--init writes it beside ca.key (host, names and port): give the folder --init wrote",
    )?;
    let record: AgentRecord =
        serde_json::from_str(&record_text).map_err(|e| PkiError::Unreadable {
            path: record_path.clone(),
            what: "the record of --init",
            why: e.to_string(),
        })?;
    if !valid_host_name(&record.host) {
        return Err(PkiError::BadHost(record.host));
    }
    if record.names.is_empty() {
        return Err(PkiError::NoNames);
    }
    for name in &record.names {
        check_name(name)?;
    }

    let authority = validity_of(&ca_path)?;
    let now = now()?;
    if now > authority.not_after {
        return Err(PkiError::AuthorityExpired {
            path: ca_path,
            on: day(authority.not_after),
        });
    }
    let (not_before, not_after) = dates(request.lifetime, now, authority.not_after, &ca_path)?;

    // Everything that would be written, checked before anything is.
    let out = request.out.clone().unwrap_or_else(|| dir.to_path_buf());
    let certificate_path = out.join(format!("run-{}.pem", request.name));
    let run_key_path = out.join(format!("run-{}.key", request.name));
    for path in [&certificate_path, &run_key_path] {
        if exists(path)? {
            return Err(PkiError::Exists { path: path.clone() });
        }
    }
    // Elsewhere, ca.pem goes beside the run's files; one already there must be this one.
    let ca_copy = out.join(CA_CERTIFICATE);
    let copy_ca = if same_folder(&out, dir) {
        false
    } else if exists(&ca_copy)? {
        let there = std::fs::read_to_string(&ca_copy).map_err(|source| PkiError::Io {
            path: ca_copy.clone(),
            source,
        })?;
        if there != ca_pem {
            return Err(PkiError::Exists { path: ca_copy });
        }
        false
    } else {
        true
    };

    let ca_key = KeyPair::from_pem(&ca_key_pem).map_err(|e| PkiError::Unreadable {
        path: key_path.clone(),
        what: "a PEM private key",
        why: e.to_string(),
    })?;
    let issuer = Issuer::new(
        authority_params(&record.host, authority.not_before, authority.not_after),
        &ca_key,
    );
    let run_key = generate("the run's key")?;
    let run_cert = run_params(
        format!("simbench run {} for agent {}", request.name, record.host),
        not_before,
        not_after,
    )
    .signed_by(&run_key, &issuer)
    .map_err(|e| PkiError::Generate {
        what: "the run's certificate",
        why: e.to_string(),
    })?;
    verify(&ca_path, &ca_pem, run_cert.der(), not_before, not_after).map_err(|why| {
        PkiError::NotThisAuthority {
            ca: ca_path.clone(),
            key: key_path.clone(),
            why,
        }
    })?;

    if !out.exists() {
        std::fs::create_dir_all(&out).map_err(|source| PkiError::Io {
            path: out.clone(),
            source,
        })?;
        // A folder of keys is its owner's only.
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o700)).map_err(
            |source| PkiError::Io {
                path: out.clone(),
                source,
            },
        )?;
    }
    let mut writes = vec![
        (certificate_path, run_cert.pem(), Holder::Run, false),
        (run_key_path, run_key.serialize_pem(), Holder::Run, true),
    ];
    if copy_ca {
        writes.push((ca_copy, ca_pem.clone(), Holder::Both, false));
    }
    let mut written: Vec<Written> = Vec::new();
    for (path, text, holder, private) in writes {
        if let Err(e) = write_new(&path, &text, private) {
            // All or nothing: only the files made just now are removed.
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
    let dir = out.canonicalize().unwrap_or(out);
    let files = written
        .into_iter()
        .map(|w| Written {
            path: dir.join(w.path.file_name().unwrap_or_default()),
            ..w
        })
        .collect();
    Ok(Issued {
        dir,
        name: request.name.clone(),
        endpoint: endpoint_of(&record.names, record.port),
        host: record.host,
        names: record.names,
        files,
        validity: Validity {
            not_before,
            not_after,
        },
        authority_until: authority.not_after,
    })
}

/// The new certificate's dates for `lifetime`, never past the authority's end.
fn dates(
    lifetime: Lifetime,
    now: OffsetDateTime,
    authority_until: OffsetDateTime,
    ca: &Path,
) -> Result<(OffsetDateTime, OffsetDateTime), PkiError> {
    let from = now - CLOCK_SKEW;
    let (not_before, not_after) = match lifetime {
        Lifetime::Default => (from, (now + DEFAULT_VALIDITY).min(authority_until)),
        Lifetime::For(d) => {
            if d < Duration::from_secs(24 * 3600) || d > Duration::from_secs(100 * 366 * 24 * 3600)
            {
                return Err(PkiError::BadValidity(d));
            }
            (from, now + d)
        }
        Lifetime::Between {
            not_before,
            not_after,
        } => {
            if not_after <= not_before {
                return Err(PkiError::BadValidity(Duration::ZERO));
            }
            (not_before, not_after)
        }
    };
    if not_after > authority_until {
        return Err(PkiError::OutlivesAuthority {
            ca: ca.to_path_buf(),
            until: day(not_after),
            authority_until: day(authority_until),
        });
    }
    Ok((not_before, not_after))
}

/// Whether `der` is a client certificate that chains to the authority in `ca_pem`, as the
/// agent's TLS checks it (at a moment of the certificate's own validity, which may be
/// past): the proof that the re-made issuer is the authority's.
fn verify(
    ca_path: &Path,
    ca_pem: &str,
    der: &CertificateDer<'_>,
    not_before: OffsetDateTime,
    not_after: OffsetDateTime,
) -> Result<(), String> {
    let (_, pem) = x509_parser::pem::parse_x509_pem(ca_pem.as_bytes())
        .map_err(|e| format!("{}: {e}", ca_path.display()))?;
    let ca_der = CertificateDer::from(pem.contents);
    let anchor = webpki::anchor_from_trusted_cert(&ca_der).map_err(|e| format!("{e:?}"))?;
    let certificate = webpki::EndEntityCert::try_from(der).map_err(|e| format!("{e:?}"))?;
    let middle: OffsetDateTime = not_before + (not_after - not_before) / 2;
    let at = UnixTime::since_unix_epoch(Duration::from_secs(middle.unix_timestamp().max(0) as u64));
    let algorithms: &[&dyn rustls_pki_types::SignatureVerificationAlgorithm] = &[
        webpki::ring::ECDSA_P256_SHA256,
        webpki::ring::ECDSA_P256_SHA384,
        webpki::ring::ECDSA_P384_SHA256,
        webpki::ring::ECDSA_P384_SHA384,
        webpki::ring::ED25519,
        webpki::ring::RSA_PKCS1_2048_8192_SHA256,
    ];
    certificate
        .verify_for_usage(
            algorithms,
            &[anchor],
            &[],
            at,
            webpki::KeyUsage::client_auth(),
            None,
            None,
        )
        .map(|_| ())
        .map_err(|e| format!("{e:?}"))
}

fn read(path: &Path, why: &'static str) -> Result<String, PkiError> {
    std::fs::read_to_string(path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            PkiError::Missing {
                path: path.to_path_buf(),
                why,
            }
        } else {
            PkiError::Io {
                path: path.to_path_buf(),
                source,
            }
        }
    })
}

fn exists(path: &Path) -> Result<bool, PkiError> {
    match std::fs::symlink_metadata(path) {
        Ok(_) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(source) => Err(PkiError::Io {
            path: path.to_path_buf(),
            source,
        }),
    }
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// As [`RUN_NAME_RULE`] says.
fn valid_run_name(name: &str) -> bool {
    let mut chars = name.chars();
    name.len() <= 64
        && chars.next().is_some_and(|c| c.is_ascii_alphanumeric())
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}
