//! Exports of an sfc-tune controller definition to other tools: the fuzzylite language
//! ([`fll`]), the MATLAB Fuzzy Logic Toolbox FIS format ([`fis`]) and C99 source for embedded
//! targets ([`c`]). Every export is a pure function of the definition: same input, same bytes.
//!
//! The SFC of docs/sfc.md §4 is a zero-order Takagi-Sugeno system: piecewise-linear input
//! sets (triangles, trapezoids, shoulders), product (19) or minimum (20) conjunction, constant
//! consequents (the singletons) and the centre-average (weighted-average) defuzzifier (23).
//! The exports state it in those terms so that each tool reproduces `phi` exactly.

#![warn(missing_docs)]

pub mod c;
mod error;
pub mod fis;
pub mod fll;
mod shapes;

pub use c::{c_source, CFiles, COptions, ChainFeedforward, Feedforward, TwoLinkFeedforward};
pub use error::ExportError;
pub use fis::fis;
pub use fll::fll;
pub use shapes::{input_sets, set_labels, Shape};

use sfc::{Sfc, SfcSpec};
use sfc_docs::{ControllerBody, ControllerDoc};

/// Numbers of every export: the shortest round-trip form with a decimal point or an exponent
/// (`15.0`, `6.518`, `1e-7`), accepted by C, fuzzylite and MATLAB alike.
pub(crate) use sfc::numfmt::shortest as num;

/// The validated SFC of joint `joint` (1-based) of an `sfc_ff` definition.
pub(crate) fn joint_spec(doc: &ControllerDoc, joint: usize) -> Result<&SfcSpec, ExportError> {
    let specs = match &doc.body {
        ControllerBody::SfcFf(s) => s,
        ControllerBody::PdFf { .. } => return Err(ExportError::NotSfc),
    };
    if joint == 0 || joint > specs.len() {
        return Err(ExportError::NoSuchJoint {
            joint,
            joints: specs.len(),
        });
    }
    let spec = &specs[joint - 1];
    Sfc::new(spec.clone()).map_err(|e| ExportError::InvalidSfc {
        joint,
        field: e.field(),
        message: e.to_string(),
    })?;
    Ok(spec)
}

/// Text safe inside a one-line comment or a quoted name: printable ASCII only, no quotes.
pub(crate) fn plain(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            ' '..='~' if c != '\'' && c != '"' && c != '\\' && c != '*' && c != '#' => c,
            _ => '_',
        })
        .collect()
}

#[cfg(test)]
mod tests;
