// The trace recorder and writer: TraceBuffer holds one row per output sample for exactly the
// datasets of the file, and the writer refuses a buffer laid out for other controller channels.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {
namespace {

Scenario short_paper_run() {
  return default_scenario({"duration=1.0", "metrics.window_start=0", "output.rate=100"});
}

TEST(TraceBuffer, OneRowPerSampleInEveryDataset) {
  const Scenario s = short_paper_run();
  TraceBuffer trace(s);
  StateRecorder states;
  const RunResult r = simulate(s, &trace);
  ASSERT_TRUE(r.ok()) << r.reason;
  simulate(s, &states);
  EXPECT_EQ(trace.size(), states.t.size());  // 101 samples: t = 0, 0.01, ..., 1
  EXPECT_EQ(trace.size(), 101u);
}

TEST(TraceBuffer, WriterRejectsOtherControllerChannels) {
  const Scenario s = short_paper_run();
  TraceBuffer trace(s);
  RunResult r = simulate(s, &trace);
  ASSERT_FALSE(r.controller_channels.empty());
  r.controller_channels.pop_back();  // the run "logged" one channel fewer than the buffer holds
  const auto path = std::filesystem::temp_directory_path() / "dobibs_test_trace_mismatch.h5";
  EXPECT_THROW(write_trace_h5(path.string(), TraceFileInfo{}, r, trace), OutputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(TraceBuffer, WritesAFileOfAtLeastTheSampleBytes) {
  const Scenario s = short_paper_run();
  TraceBuffer trace(s);
  const RunResult r = simulate(s, &trace);
  const auto path = std::filesystem::temp_directory_path() / "dobibs_test_trace_write.h5";
  write_trace_h5(path.string(), TraceFileInfo{}, r, trace);
  // Unfiltered storage: every sample value is in the file (time + >= 40 values per sample).
  EXPECT_GT(std::filesystem::file_size(path), trace.size() * 41 * sizeof(double));
  std::filesystem::remove(path);
}

TEST(TraceBuffer, GrowsPastTheExpectedSampleCountKeepingEveryRow) {
  // A buffer sized for a 0.05 s run (7 rows) that receives the 101 samples of a 1 s run must
  // grow (4 times: 7, 14, 28, 56, 112 rows) and keep every row of every dataset: its file is
  // byte-identical to the one from a buffer sized right. A lost or misplaced row changes bytes.
  const Scenario s = short_paper_run();
  Scenario shorter = s;
  shorter.duration = 0.05;
  TraceBuffer grown(shorter), sized(s);
  simulate(s, &grown);
  const RunResult r = simulate(s, &sized);
  ASSERT_EQ(grown.size(), 101u);
  const auto dir = std::filesystem::temp_directory_path();
  const auto a = dir / "dobibs_test_trace_grown.h5", b = dir / "dobibs_test_trace_sized.h5";
  write_trace_h5(a.string(), TraceFileInfo{}, r, grown);
  write_trace_h5(b.string(), TraceFileInfo{}, r, sized);
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string fa = bytes(a), fb = bytes(b);
  EXPECT_GT(fa.size(), 101 * 41 * sizeof(double));
  EXPECT_TRUE(fa == fb);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

}  // namespace
}  // namespace dobibs
