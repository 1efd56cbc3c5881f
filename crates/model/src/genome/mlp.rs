//! Multi-layer perceptrons with tanh activations (paper §2): the controllers' genes and
//! their evaluation. Weights are stored row-major per layer so the forward pass is a plain
//! loop over contiguous memory and allocates nothing.

use serde::{Deserialize, Serialize};

/// One fully connected layer: `outputs × inputs` weights (row-major) and `outputs` biases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    pub inputs: usize,
    pub outputs: usize,
    pub weights: Vec<f64>,
    pub biases: Vec<f64>,
}

/// A tanh MLP. Every layer, the output layer included, applies tanh, so outputs lie in
/// (-1, 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mlp {
    pub layers: Vec<Layer>,
}

impl Layer {
    /// A layer of zeros.
    pub fn zeros(inputs: usize, outputs: usize) -> Self {
        Layer {
            inputs,
            outputs,
            weights: vec![0.0; inputs * outputs],
            biases: vec![0.0; outputs],
        }
    }
}

impl Mlp {
    /// An MLP of zero weights with the given layer widths (`widths[0]` inputs, last = outputs).
    pub fn zeros(widths: &[usize]) -> Self {
        Mlp {
            layers: widths
                .windows(2)
                .map(|w| Layer::zeros(w[0], w[1]))
                .collect(),
        }
    }

    pub fn inputs(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    pub fn outputs(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    /// Width of the widest layer: the scratch size `forward` needs per buffer.
    pub fn max_width(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.inputs.max(l.outputs))
            .max()
            .unwrap_or(0)
    }

    /// Forward pass without allocation. `scratch` holds two buffers of at least
    /// `max_width()` each; the result is written to `out[..outputs()]`.
    pub fn forward(&self, input: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        let w = self.max_width();
        let (a, b) = scratch.split_at_mut(w);
        let n_in = self.inputs();
        a[..n_in].copy_from_slice(&input[..n_in]);
        let (mut cur, mut next) = (a, &mut b[..w]);
        for layer in &self.layers {
            let x = &cur[..layer.inputs];
            let rows = layer.weights.chunks_exact(layer.inputs.max(1));
            for ((n, row), b) in next[..layer.outputs]
                .iter_mut()
                .zip(rows)
                .zip(&layer.biases)
            {
                let s: f64 = row.iter().zip(x).fold(*b, |acc, (wi, xi)| acc + wi * xi);
                *n = s.tanh();
            }
            std::mem::swap(&mut cur, &mut next);
        }
        let n_out = self.outputs();
        out[..n_out].copy_from_slice(&cur[..n_out]);
    }
}

/// Shape queries used by validation and variation.
impl Mlp {
    /// Widths of the hidden layers (the outputs of every layer but the last).
    pub fn hidden_widths(&self) -> Vec<usize> {
        let n = self.layers.len().saturating_sub(1);
        self.layers[..n].iter().map(|l| l.outputs).collect()
    }

    /// Number of weights and biases.
    pub fn num_params(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.weights.len() + l.biases.len())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_matches_hand_computation() {
        let mut m = Mlp::zeros(&[2, 2, 1]);
        m.layers[0].weights = vec![1.0, 0.0, 0.0, -1.0];
        m.layers[0].biases = vec![0.0, 0.5];
        m.layers[1].weights = vec![2.0, 1.0];
        m.layers[1].biases = vec![-0.1];
        let x = [0.3, 0.2];
        let h = [(0.3f64).tanh(), (0.5f64 - 0.2).tanh()];
        let expect = (2.0 * h[0] + h[1] - 0.1).tanh();
        let mut scratch = vec![0.0; 2 * m.max_width()];
        let mut out = [0.0];
        m.forward(&x, &mut scratch, &mut out);
        assert!((out[0] - expect).abs() < 1e-15);
    }
}
