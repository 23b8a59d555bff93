// A sweep directory's housekeeping: the old-layout check, the temporaries of killed processes.
// Private to src/io.
#pragma once

#include <string>
#include <utility>

namespace dobibs::sweepdir {

/// Remove (or, with `remove` false, only count) the temporary files of io/atomic_file
/// (".NAME.tmp.PID.N") in the directory's top level, shards/, journal/ and traces/ that have not
/// been written for a minute. Call with the directory's member lock held exclusively: no other
/// process (whose locks this host sees) is working in it. Returns {removed, kept}.
std::pair<long, long> stale_temps(const std::string& dir, bool remove);

}  // namespace dobibs::sweepdir
