//! The "open loop" controller: outputs the nominal input (a constant), e.g. the CSTR's nominal
//! coolant temperature (Ex 6.3.3 open-loop runs) or u = 0 for the free Van der Pol oscillator
//! (Ex 2.1.2).

use crate::brunovsky::{ControlOutput, Controller};

/// Constant-input "controller" for open-loop runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OpenLoop {
    /// The held input.
    pub u: f64,
}

impl Controller for OpenLoop {
    type Diagnostics = ();
    fn control(&mut self, _t: f64, _x: &[f64], _yd: &[f64]) -> ControlOutput<()> {
        ControlOutput {
            u: self.u,
            diagnostics: (),
        }
    }
    fn advance(&mut self, _h: f64) {}
}
