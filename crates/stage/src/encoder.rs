//! Encoder parameters of an axis (the running encoder is `resodrive_sim::encoder`).

use resodrive_core::{ParamError, Real, Validate};
use serde::{Deserialize, Serialize};

/// Encoder parameters (`encoder = { resolution_m = 1.0e-9 }` in a stage file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Interpolated resolution [m]: the PIOne encoder of the paper's U-781 has a 500 nm
    /// signal period interpolated to 1 nm (paper, Sec. IV). 0 means ideal (no quantization).
    #[serde(default = "default_resolution")]
    pub resolution_m: Real,
    /// Standard deviation of seeded white measurement noise [m] (default 0; 0.2e-9 is
    /// plausible for an interpolated optical encoder).
    #[serde(default)]
    pub noise_m: Real,
}

fn default_resolution() -> Real {
    1.0e-9 // paper Sec. IV: PIOne interpolated resolution 1 nm
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            resolution_m: default_resolution(),
            noise_m: 0.0,
        }
    }
}

impl Validate for EncoderConfig {
    fn validate(&self) -> Result<(), ParamError> {
        ParamError::non_negative("resolution_m", self.resolution_m)?;
        ParamError::non_negative("noise_m", self.noise_m)
    }
}
