//! The GUID: a fingerprint of the model description.
//!
//! The GUID is derived from the SHA-256 of the XML rendered with [`PLACEHOLDER_GUID`], so it
//! changes whenever anything in the XML changes (a name, a unit, a start value, a capability
//! flag, the crate version in `generationTool`), and the XML shipped in the `.fmu` and the
//! GUID the binary checks in `fmi2Instantiate` are computed by the same code from the same
//! table: they agree by construction.
//!
//! Two table facts the runtime enforces are not visible in the XML: exclusive lower bounds
//! (FMI `min` is inclusive, so they are not written) and whether a `local` has a setter. They
//! are appended to the hashed text ([`runtime_only_facts`]), so changing them changes the GUID
//! too.

use std::sync::OnceLock;

use sha2::{Digest, Sha256};

use crate::error::DescriptionError;
use crate::variables::{Causality, ModelInfo, Variable, value_reference};
use crate::xml::render_xml;

/// The GUID written while computing the fingerprint.
pub const PLACEHOLDER_GUID: &str = "{00000000-0000-0000-0000-000000000000}";

/// Formats 16 bytes as `{8-4-4-4-12}` lowercase hex, marked as an RFC 9562 version-8
/// (custom, here: SHA-256 name-based) UUID.
pub(crate) fn format_uuid(digest: &[u8]) -> String {
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 9562 variant
    let hex = |range: std::ops::Range<usize>| {
        b[range]
            .iter()
            .map(|x| format!("{x:02x}"))
            .collect::<String>()
    };
    format!(
        "{{{}-{}-{}-{}-{}}}",
        hex(0..4),
        hex(4..6),
        hex(6..8),
        hex(8..10),
        hex(10..16)
    )
}

/// The table facts that change run-time behaviour but not the XML, one line each:
/// `exclusive-min <vr> <bound>` and `settable-local <vr>`.
pub fn runtime_only_facts<M>(vars: &[Variable<M>]) -> String {
    let mut facts = String::new();
    for (i, var) in vars.iter().enumerate() {
        if let (true, Some(min)) = (var.range.min_exclusive, var.range.min) {
            facts.push_str(&format!("exclusive-min {} {:e}\n", value_reference(i), min));
        }
        if var.causality == Causality::Local && var.settable() {
            facts.push_str(&format!("settable-local {}\n", value_reference(i)));
        }
    }
    facts
}

/// The deterministic GUID of the table: `"{xxxxxxxx-xxxx-8xxx-yxxx-xxxxxxxxxxxx}"`, from the
/// SHA-256 of the XML rendered with [`PLACEHOLDER_GUID`] followed by [`runtime_only_facts`].
pub fn guid<M>(info: &ModelInfo, vars: &[Variable<M>]) -> Result<String, DescriptionError> {
    let xml = render_xml(info, vars, PLACEHOLDER_GUID)?;
    let mut hasher = Sha256::new();
    hasher.update(xml.as_bytes());
    hasher.update(runtime_only_facts(vars).as_bytes());
    Ok(format_uuid(&hasher.finalize()))
}

/// The `modelDescription.xml` that goes into the `.fmu`: [`render_xml`] with the real GUID.
pub fn model_description_xml<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
) -> Result<String, DescriptionError> {
    render_xml(info, vars, &guid(info, vars)?)
}

/// A lazily computed, cached [`guid`] for the FMU runtime, usable in a `static`:
///
/// ```ignore
/// static GUID: GuidCache = GuidCache::new();
/// let expected = GUID.get(&INFO, VARIABLES)?; // rendered once per process
/// ```
pub struct GuidCache(OnceLock<Result<String, DescriptionError>>);

impl GuidCache {
    pub const fn new() -> Self {
        GuidCache(OnceLock::new())
    }

    /// The GUID (or the table's error), computed on the first call. Always pass the same
    /// table to one cache.
    pub fn get<M>(&self, info: &ModelInfo, vars: &[Variable<M>]) -> Result<&str, DescriptionError> {
        match self.0.get_or_init(|| guid(info, vars)) {
            Ok(g) => Ok(g.as_str()),
            Err(e) => Err(e.clone()),
        }
    }
}

impl Default for GuidCache {
    fn default() -> Self {
        Self::new()
    }
}
