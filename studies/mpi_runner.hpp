#pragma once
// Distributed sweep: `mpirun -np N vdvp sweep STUDY.json --db FILE`. Rank 0 owns the database
// (the same store, writer and resume logic as run_sweep) and hands out cases one at a time on
// request; ranks 1..N-1 evaluate them (each on a TBB arena of `threads`, keeping that many
// cases in flight) and send back the outcomes (CBOR-encoded CaseOutcome). The database
// content equals a local run's except wall times, timestamps and run bookkeeping.
//
// The sweep is run_batch_mpi (below) into a StoreSink on rank 0, as run_sweep is run_batch.
// Every rank must load the same study. Setup errors on rank 0 (bad database, conflicting
// study) are broadcast, so every rank throws the same InputError and exits 2.
#include <cstdlib>
#include <string>
#include <vector>

#include "studies/batch.hpp"
#include "studies/runner.hpp"

namespace vdvp::studies {

// True when this process was started by an MPI launcher (Open MPI's mpirun, or srun/PMIx):
// a plain `vdvp sweep` must never initialise MPI.
inline bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

#ifdef VDVP_HAVE_MPI
// MPI for the object's lifetime: initialises it unless already initialised (then finalises
// it on destruction). Only the main thread talks MPI.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  bool owner_ = false;
  int rank_ = 0, size_ = 1;
};

// run_batch across ranks, same signature: rank 0 drives `sink` (is_done, started, finished,
// close) and hands out jobs; ranks 1..N-1 evaluate (options.threads each) and ignore `sink`.
// Every rank must pass the same jobs (the inputs at least; workers need no keys). A sink error
// on rank 0 is broadcast: every rank throws. Whatever the caller sets up before (a store on
// rank 0, store_batch) is the caller's to report to the other ranks (run_sweep_mpi does). Every
// rank returns the master's summary. With one rank it is run_batch. Initialises MPI if needed and
// finalises it again in that case: a program that runs several batches (an optimiser, one per
// generation) holds an MpiSession for its lifetime, since MPI cannot be initialised twice.
BatchSummary run_batch_mpi(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                           BatchSink& sink, const BatchOptions& options);
// Initialises MPI if needed (and finalises it again before returning in that case). With one
// rank it is run_sweep. Every rank returns the same summary (the master's).
SweepSummary run_sweep_mpi(const Study& study, const Evaluator& evaluate,
                           const SweepOptions& options);
#endif

}  // namespace vdvp::studies
