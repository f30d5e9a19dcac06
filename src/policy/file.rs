//! The policy file: one file made by libtorch's named-tensor serialisation
//! (`Tensor::save_multi`), holding every weight by name plus a `__metadata__`
//! tensor with the JSON `PolicyMeta` (architecture, feature layout,
//! normalisation, action box, training information). It is read with
//! `Tensor::load_multi`, not `VarStore::load` (which treats `.pt` as a Python
//! pickle), so any extension works.
use std::path::Path;

use tch::{Kind, Tensor};

use super::{GaussianPolicy, PolicyError, PolicyMeta};
use crate::features::{FEATURE_LAYOUT_VERSION, FEATURE_NAMES};

pub const FORMAT: &str = "sumo-gail policy v1";
const METADATA: &str = "__metadata__";

impl GaussianPolicy {
    pub fn save(&self, path: &Path) -> Result<(), PolicyError> {
        let json = serde_json::to_vec(&self.meta).expect("policy metadata serialises");
        let meta = Tensor::of_slice(&json);
        let vars = self.vs.variables();
        let mut named: Vec<(String, Tensor)> = vars.into_iter().collect();
        named.sort_by(|a, b| a.0.cmp(&b.0));
        named.push((METADATA.to_string(), meta));
        Tensor::save_multi(&named.iter().map(|(n, t)| (n.as_str(), t)).collect::<Vec<_>>(), path)
            .map_err(|e| PolicyError::File { file: path.into(), message: format!("cannot write: {e}") })
    }

    pub fn load(path: &Path) -> Result<GaussianPolicy, PolicyError> {
        let bad = |message: String| PolicyError::File { file: path.into(), message };
        if !path.is_file() {
            return Err(bad("does not exist".into()));
        }
        let tensors = Tensor::load_multi(path).map_err(|e| bad(format!("not a sumo-gail policy file ({e})")))?;
        let meta_tensor = tensors.iter().find(|(n, _)| n == METADATA).map(|(_, t)| t).ok_or_else(|| bad("has no metadata: not a sumo-gail policy file".into()))?;
        let bytes: Vec<u8> = Vec::<u8>::from(&meta_tensor.to_kind(Kind::Uint8));
        let meta: PolicyMeta = serde_json::from_slice(&bytes).map_err(|e| bad(format!("unreadable metadata: {e}")))?;
        if meta.format != FORMAT {
            return Err(bad(format!("format '{}', this build reads '{FORMAT}'", meta.format)));
        }
        if meta.feature_layout_version != FEATURE_LAYOUT_VERSION || meta.feature_names.len() != FEATURE_NAMES.len() || meta.feature_names.iter().zip(FEATURE_NAMES).any(|(a, b)| a != b) {
            return Err(bad(format!(
                "made for feature layout {} ({} features), this build observes layout {FEATURE_LAYOUT_VERSION} ({} features): retrain it, or use the sumo-gail version it was made with",
                meta.feature_layout_version,
                meta.feature_names.len(),
                FEATURE_NAMES.len()
            )));
        }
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
