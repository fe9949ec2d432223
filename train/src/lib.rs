//! perceive-train: the learned models of seed chapter 5 in burn. Per-joint-branch
//! inverse-dynamics experts (Figure 5.6, Table 5.2), the vision gating network over frozen
//! experts (Figure 5.7) and the baseline that takes visual features as inputs; a training loop
//! with validation by time blocks, early stopping and resuming; checkpoints as safetensors
//! with the manifest of `perceive::checkpoint`, which `perceive-eval` runs on candle. And the
//! differentiable EMI layer of chapter 2, fitted to human fixations.

pub mod checkpoint;
pub mod config;
pub mod data;
pub mod device;
pub mod emi;
pub mod error;
pub mod expert;
pub mod fit;
pub mod gating;
pub mod kernels;
pub mod network;
pub mod oculomotor;
pub mod report;
pub mod stream;

/// Sets the number of CPU threads for training (rayon's global pool); the first call wins.
pub fn set_threads(threads: usize) {
    // A pool already built (e.g. by an earlier run in the same process) is kept.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build_global();
}
