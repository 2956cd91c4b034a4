#pragma once
// What one step of the incremental solver (incremental_solver.hpp) did: the work a frame of the batch preset
// costs, reported per frame by the engine (FrameResult::incremental, summed over the frame's steps).

namespace slamlens::solve {

struct IncrementalStepStats {
  int linearized = 0;            // residuals linearized by this step (new, changed, relinearized)
  int relinearized_states = 0;   // reduced variables (NavState, Bias) past the threshold
  int relinearized_landmarks = 0;
  int landmarks_updated = 0;     // landmarks whose Schur complement was taken out and put back
  int refactored_columns = 0;    // scalar columns of the factor recomputed
  double refactored_flops = 0.0;  // multiply-adds of that refactorization
  int solved_rows = 0;           // rows of the solution the back substitution changed
  int columns = 0;               // of the reduced system
  IncrementalStepStats& operator+=(const IncrementalStepStats& o) {
    linearized += o.linearized;
    relinearized_states += o.relinearized_states;
    relinearized_landmarks += o.relinearized_landmarks;
    landmarks_updated += o.landmarks_updated;
    refactored_columns += o.refactored_columns;
    refactored_flops += o.refactored_flops;
    solved_rows += o.solved_rows;
    columns = o.columns;  // the last step's
    return *this;
  }
};

}  // namespace slamlens::solve
