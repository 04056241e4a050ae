// Optional per-phase trace of the estimate -> solution hot path (docs/dds.md,
// "Benchmark"): off unless the environment variable LIFTMPC_SERVICE_TRACE names
// a file when the endpoints are created. Then the estimate listener stamps each
// inline-solved estimate's phases (steady clock) and reads its thread's CPU time
// and involuntary context switches at the callback's entry and exit (getrusage:
// two system calls per callback, only while tracing); the last kMax records
// are written to that file as CSV when the endpoints stop.
// Off, each mark costs one thread-local load and a branch.
//
// Thread safety: marks go to the calling thread's current record (thread_local
// pointer, set by the listener for the duration of one sample); the records
// themselves belong to the estimate listener (one at a time, under its lock).
#pragma once

#include <cstddef>

namespace liftmpc::service::hot_trace {

enum Phase : int {
  ENTRY = 0,        // on_data_available entered (first sample) / previous sample done
  TAKEN,            // take_next_sample returned the sample (deserialized)
  CONVERTED,        // from_msg into the plain estimate
  FEEDBACK_START,   // looked up, validated, copied: the solver's feedback starts
  FEEDBACK_END,     // the solver's feedback returned
  CONVERTED_OUT,    // the solution is in the wire sample (to_msg / swap)
  WRITTEN,          // DataWriter::write returned
  RETURNED,         // back in the listener: statistics and the worker's wake-up done
  kPhases
};

struct Record {
  double t[kPhases] = {};
  double cpu_us = 0;        // thread CPU time over the sample's callback share
  double invol = 0;         // involuntary context switches meanwhile
  int writes = 0;           // DataWriter::write calls for the sample
};

/// The record of the sample the calling thread is processing, or nullptr.
extern thread_local Record* t_current;

double steady_us();

inline void mark(Phase p) {
  if (Record* r = t_current) r->t[p] = steady_us();
}
inline void count_write() {
  if (Record* r = t_current) ++r->writes;
}

}  // namespace liftmpc::service::hot_trace
