//! The policy file: one file made by libtorch's named-tensor serialisation
//! (`Tensor::save_multi`), holding every weight by name plus a `__metadata__`
//! tensor with the JSON `PolicyMeta` (architecture, feature layout,
//! normalisation, action box, training information) and the SHA-256 of the
//! weights, checked at load: a file whose weights changed after it was written
//! is refused. It is read with `Tensor::load_multi`, not `VarStore::load`
//! (which treats `.pt` as a Python pickle), so any extension works. Files are
//! written under a temporary name and renamed into place.
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use tch::{Kind, Tensor};

use super::{GaussianPolicy, PolicyError, PolicyMeta};
use crate::features::{FeatureLayout, FEATURE_NAMES};

/// v2 added the weights' checksum.
pub const FORMAT: &str = "sumo-gail policy v2";
const METADATA: &str = "__metadata__";

/// The metadata as stored: the policy's own, and the checksum of its weights.
#[derive(Serialize, Deserialize)]
struct StoredMeta {
    #[serde(flatten)]
    meta: PolicyMeta,
    #[serde(default)]
    weights_sha256: String,
}

/// SHA-256 over every weight in name order: its name, shape and f32 values.
pub fn weights_checksum(named: &[(String, Tensor)]) -> String {
    let mut sorted: Vec<&(String, Tensor)> = named.iter().filter(|(n, _)| n != METADATA).collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let mut hash = Sha256::new();
    for (name, t) in sorted {
        hash.update(name.as_bytes());
        hash.update([0u8]);
        for d in t.size() {
            hash.update(d.to_le_bytes());
        }
        let values = Vec::<f32>::from(&t.to_kind(Kind::Float).flatten(0, -1));
        for v in values {
            hash.update(v.to_le_bytes());
        }
    }
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

impl GaussianPolicy {
    pub fn save(&self, path: &Path) -> Result<(), PolicyError> {
        let mut named: Vec<(String, Tensor)> = self.vs.variables().into_iter().collect();
        named.sort_by(|a, b| a.0.cmp(&b.0));
        let stored = StoredMeta { meta: self.meta.clone(), weights_sha256: weights_checksum(&named) };
        let json = serde_json::to_vec(&stored).expect("policy metadata serialises");
        named.push((METADATA.to_string(), Tensor::of_slice(&json)));
        let refs: Vec<(&str, &Tensor)> = named.iter().map(|(n, t)| (n.as_str(), t)).collect();
        let cannot = |message: String| PolicyError::File { file: path.into(), message: format!("cannot write: {message}") };
        crate::output::write_with(path, |temp| Tensor::save_multi(&refs, temp).map_err(|e| WriteError::Policy(cannot(e.to_string()))))
            .map_err(|e| match e {
                WriteError::Io(e) => cannot(e.to_string()),
                WriteError::Policy(e) => e,
            })
    }

    pub fn load(path: &Path) -> Result<GaussianPolicy, PolicyError> {
        let bad = |message: String| PolicyError::File { file: path.into(), message };
        if !path.is_file() {
            return Err(bad("does not exist".into()));
        }
        let tensors = Tensor::load_multi(path).map_err(|e| bad(format!("not a sumo-gail policy file ({e})")))?;
        let meta_tensor = tensors.iter().find(|(n, _)| n == METADATA).map(|(_, t)| t).ok_or_else(|| bad("has no metadata: not a sumo-gail policy file".into()))?;
        let bytes: Vec<u8> = Vec::<u8>::from(&meta_tensor.to_kind(Kind::Uint8));
        let format = serde_json::from_slice::<serde_json::Value>(&bytes).ok().and_then(|v| v.get("format").and_then(|f| f.as_str()).map(String::from));
        match format.as_deref() {
            Some(FORMAT) => {}
            Some("sumo-gail policy v1") => return Err(bad(format!("format 'sumo-gail policy v1' carries no checksum of its weights, this build reads '{FORMAT}': retrain it, or load and save it with the sumo-gail version that made it"))),
            Some(other) => return Err(bad(format!("format '{other}', this build reads '{FORMAT}'"))),
            None => return Err(bad("unreadable metadata: not a sumo-gail policy file".into())),
        }
        let stored: StoredMeta = serde_json::from_slice(&bytes).map_err(|e| bad(format!("unreadable metadata: {e}")))?;
        if stored.weights_sha256 != weights_checksum(&tensors) {
            return Err(bad("its weights do not match the checksum written with them: the file was changed or damaged after it was saved".into()));
        }
        let meta = stored.meta;
        // every layout this build computes has the same 66 names in the same order
        if FeatureLayout::from_version(meta.feature_layout_version).is_none() || meta.feature_names.len() != FEATURE_NAMES.len() || meta.feature_names.iter().zip(FEATURE_NAMES).any(|(a, b)| a != b) {
            return Err(bad(format!(
                "made for feature layout {} ({} features), this build observes layouts 1 and 2 ({} features): retrain it, or use the sumo-gail version it was made with",
                meta.feature_layout_version,
                meta.feature_names.len(),
                FEATURE_NAMES.len()
            )));
        }
        meta.validate().map_err(|m| bad(format!("impossible metadata: {m}")))?;
        let policy = GaussianPolicy::build(meta);
        let mut vars = policy.vs.variables();
        tch::no_grad(|| -> Result<(), PolicyError> {
            for (name, t) in &tensors {
                if name == METADATA {
                    continue;
                }
                let v = vars.get_mut(name).ok_or_else(|| bad(format!("weight '{name}' does not belong to its architecture")))?;
                if v.size() != t.size() {
                    return Err(bad(format!("weight '{name}' has shape {:?}, the architecture needs {:?}", t.size(), v.size())));
                }
                v.copy_(t);
            }
            Ok(())
        })?;
        let stored: std::collections::HashSet<&str> = tensors.iter().map(|(n, _)| n.as_str()).collect();
        if let Some(missing) = vars.keys().find(|k| !stored.contains(k.as_str())) {
            return Err(bad(format!("weight '{missing}' is missing")));
        }
        Ok(policy)
    }
}

/// What `output::write_with` may meet while saving.
enum WriteError {
    Io(std::io::Error),
    Policy(PolicyError),
}

impl From<std::io::Error> for WriteError {
    fn from(e: std::io::Error) -> Self {
        WriteError::Io(e)
    }
}

