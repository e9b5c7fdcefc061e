//! The TLS side of a zenoh session, for the bridge and the remote tools alike: the three PEM
//! files (`--tls-ca`, `--tls-cert`, `--tls-key`), checked before zenoh sees them, written into
//! a zenoh configuration with mutual TLS on (each side proves its certificate), and the
//! certificate's common name, which names a requester in the bridge's access control.

use super::error::FleetError;
use std::path::{Path, PathBuf};
use x509_parser::prelude::FromDer;

/// The PEM files of one side of a mutually authenticated TLS link.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The certificate authority both sides' certificates are signed by.
    pub ca: PathBuf,
    /// This side's certificate (its common name is who it is).
    pub cert: PathBuf,
    /// This side's private key.
    pub key: PathBuf,
}

impl TlsFiles {
    /// The files of `--tls-ca`, `--tls-cert` and `--tls-key`: all three or none.
    pub fn from_flags(
        ca: Option<PathBuf>,
        cert: Option<PathBuf>,
        key: Option<PathBuf>,
    ) -> Result<Option<Self>, FleetError> {
        match (ca, cert, key) {
            (None, None, None) => Ok(None),
            (Some(ca), Some(cert), Some(key)) => Ok(Some(Self { ca, cert, key })),
            _ => Err(FleetError::Tls {
                file: String::new(),
                reason: "--tls-ca, --tls-cert and --tls-key go together: give all three"
                    .to_string(),
            }),
        }
    }

    /// Every file readable and PEM, the certificate's common name returned.
    pub fn check(&self) -> Result<String, FleetError> {
        for f in [&self.ca, &self.key] {
            let text = read(f)?;
            if !text.contains("-----BEGIN ") {
                return Err(tls_error(f, "not a PEM file".to_string()));
            }
        }
        common_name(&self.cert)
    }

    /// Writes the files into `config`'s TLS link settings with mutual TLS on: this side
    /// presents its certificate both when it listens and when it connects, and accepts only
    /// a peer whose certificate the CA signed.
    pub fn apply(&self, config: &mut zenoh::Config) -> Result<(), FleetError> {
        let path = |p: &Path| -> Result<String, FleetError> {
            let abs = std::fs::canonicalize(p).map_err(|e| tls_error(p, e.to_string()))?;
            serde_json::to_string(&abs.display().to_string())
                .map_err(|e| tls_error(p, e.to_string()))
        };
        let settings = [
            ("root_ca_certificate", path(&self.ca)?),
            ("listen_certificate", path(&self.cert)?),
            ("listen_private_key", path(&self.key)?),
            ("connect_certificate", path(&self.cert)?),
            ("connect_private_key", path(&self.key)?),
            ("enable_mtls", "true".to_string()),
        ];
        for (key, value) in settings {
            let key = format!("transport/link/tls/{key}");
            config
                .insert_json5(&key, &value)
                .map_err(|e| FleetError::Tls {
                    file: key.clone(),
                    reason: e.to_string(),
                })?;
        }
        Ok(())
    }
}

fn read(path: &Path) -> Result<String, FleetError> {
    std::fs::read_to_string(path).map_err(|e| tls_error(path, e.to_string()))
}

fn tls_error(path: &Path, reason: String) -> FleetError {
    FleetError::Tls {
        file: path.display().to_string(),
        reason,
    }
}

/// The subject common name of the first certificate in the PEM file `path`.
pub fn common_name(path: &Path) -> Result<String, FleetError> {
    let bytes = std::fs::read(path).map_err(|e| tls_error(path, e.to_string()))?;
    let (_, pem) = x509_parser::pem::parse_x509_pem(&bytes)
        .map_err(|e| tls_error(path, format!("not a PEM certificate: {e}")))?;
    let (_, cert) = x509_parser::certificate::X509Certificate::from_der(&pem.contents)
        .map_err(|e| tls_error(path, format!("not an X.509 certificate: {e}")))?;
    let cn = cert
        .subject()
        .iter_common_name()
        .next()
        .and_then(|cn| cn.as_str().ok())
        .ok_or_else(|| tls_error(path, "the certificate names no common name (CN)".into()))?;
    Ok(cn.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_flags_go_together() {
        assert_eq!(TlsFiles::from_flags(None, None, None).unwrap(), None);
        let e = TlsFiles::from_flags(Some("a".into()), None, Some("c".into())).unwrap_err();
        assert!(e.to_string().contains("go together"), "{e}");
    }

    #[test]
    fn a_missing_or_non_pem_file_is_named() {
        let dir = std::env::temp_dir().join(format!("armloop-tls-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let junk = dir.join("junk.pem");
        std::fs::write(&junk, "hello").unwrap();
        let e = common_name(&junk).unwrap_err();
        assert!(e.to_string().contains("junk.pem"), "{e}");
        let e = common_name(&dir.join("absent.pem")).unwrap_err();
        assert!(e.to_string().contains("absent.pem"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
