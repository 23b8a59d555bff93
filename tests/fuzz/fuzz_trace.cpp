// libFuzzer target for the trace reader behind `eval-controller --trace` (io/trace_reader.hpp).
//
// Structure-aware: the input's bytes do not become an HDF5 file (that would fuzz libhdf5's own
// parser), they choose what a valid HDF5 file holds, and the reader must cope with any of it:
// the number of samples; /time's shape, type and values (increasing, repeated, reversed, NaN);
// the shape of every state dataset (rows, columns, rank); the controller's state names and
// datasets; the format, config_yaml and state-name attributes (sizes, counts, bytes); and the
// --times asked for. read_trace_states must either return one row per requested time, each the
// last sample at or before it, with the header's number of columns, or throw ConfigError.
// Anything else (another exception, a crash, an out-of-bounds read, a leak) is a finding.
//
// Build: scripts/hardening.sh (clang, -fsanitize=fuzzer,address,undefined; -DDOBIBS_FUZZ=ON).
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dobibs/io/config.hpp"
#include "dobibs/io/trace_reader.hpp"
#include "fuzz_util.hpp"

namespace {

/// The input as a stream of choices; zeros once it is used up.
class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t byte() { return at_ < n_ ? d_[at_++] : 0; }
  unsigned pick(unsigned n) { return n ? byte() % n : 0; }
  std::string text(std::size_t max) {
    std::string s;
    const std::size_t len =
        std::min<std::size_t>(pick(static_cast<unsigned>(max) + 1), n_ - std::min(at_, n_));
    for (std::size_t i = 0; i < len; ++i) s += static_cast<char>(byte());
    return s;
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_, at_ = 0;
};

void attr_string(hid_t obj, const char* name, const std::vector<std::string>& values, bool scalar) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  const hsize_t n = values.size();
  const hid_t sp = scalar && n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  std::vector<const char*> p;
  for (const auto& v : values) p.push_back(v.c_str());
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    if (n > 0) H5Awrite(a, t, p.data());
    H5Aclose(a);
  }
  H5Sclose(sp);
  H5Tclose(t);
}

/// A dataset of `rows` x `cols` (rank 1 when cols == 0) filled from the input, as float64 or
/// (sometimes) int32.
void dataset(hid_t loc, const char* path, hsize_t rows, hsize_t cols, bool integer, Bytes& b,
             const std::vector<double>* values = nullptr) {
  const hsize_t dims[2] = {rows, cols};
  const int rank = cols == 0 ? 1 : 2;
  const hsize_t n = rows * (cols == 0 ? 1 : cols);
  std::vector<double> v(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = values && i < values->size() ? (*values)[i]
                                        : (static_cast<double>(b.byte()) - 128.0) / 16.0;
  const hid_t sp = H5Screate_simple(rank, dims, nullptr);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  const hid_t d = H5Dcreate2(loc, path, integer ? H5T_STD_I32LE : H5T_IEEE_F64LE, sp, lcpl,
                             H5P_DEFAULT, H5P_DEFAULT);
  if (d >= 0) {
    if (n > 0) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
  }
  H5Pclose(lcpl);
  H5Sclose(sp);
}

/// Mostly the right size, sometimes one more or fewer, sometimes 0.
hsize_t near(hsize_t want, Bytes& b) {
  switch (b.pick(8)) {
    case 0:
      return want + 1;
    case 1:
      return want > 0 ? want - 1 : 0;
    case 2:
      return 0;
    default:
      return want;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // HDF5 prints nothing of its own
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, size);
  static const std::string path = fuzz::scratch("t.h5");
  const hsize_t N = b.pick(40);
  // The sample times: increasing steps, with a repeat, a step back or a NaN now and then.
  std::vector<double> t(static_cast<std::size_t>(N));
  double now = (static_cast<double>(b.byte()) - 128.0) / 8.0;
  for (auto& x : t) {
    const unsigned k = b.pick(32);
    now += k == 0 ? 0.0 : k == 1 ? -0.01 : 0.01 * k;
    x = k == 2 ? std::numeric_limits<double>::quiet_NaN() : now;
  }
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) return 0;
  {
    const hid_t root = H5Gopen2(f, "/", H5P_DEFAULT);
    if (b.pick(16) != 0)
      attr_string(root, "format", {b.pick(16) ? "dobibs-trace" : b.text(16)}, b.pick(2));
    if (b.pick(16) != 0) {
      std::vector<std::string> cfg;
      const unsigned n = b.pick(8) == 0 ? b.pick(3) : 1;
      for (unsigned i = 0; i < n; ++i)
        cfg.push_back(b.pick(4)        ? "duration: 1\n"
                      : b.pick(8) == 0 ? std::string(1100000, '#')
                                       : b.text(64));
      attr_string(root, "config_yaml", cfg, b.pick(2));
    }
    H5Gclose(root);
  }
  const unsigned time_kind = b.pick(8);  // 0: 2-D, 1: integer, 2: wrong rows, else 1-D float
  dataset(f, "/time", time_kind == 2 ? near(N, b) : N, time_kind == 0 ? 1 + b.pick(3) : 0,
          time_kind == 1, b, &t);
  const char* state[4] = {"/state/position", "/state/velocity", "/state/quaternion",
                          "/state/body_rate"};
  const hsize_t cols[4] = {3, 3, 4, 3};
  for (int i = 0; i < 4; ++i)
    if (b.pick(32) != 0)
      dataset(f, state[i], b.pick(4) ? N : near(N, b), b.pick(4) ? cols[i] : near(cols[i], b),
              b.pick(32) == 0, b);
  {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    const hid_t g = b.pick(16) ? H5Gcreate2(f, "/controller", lcpl, H5P_DEFAULT, H5P_DEFAULT) : -1;
    H5Pclose(lcpl);
    if (g >= 0) {
      std::vector<std::string> names;
      const unsigned n = b.pick(6);
      const char* pool[] = {"delta1_x", "delta1_y", "z_z", "u", "u_x", "a/b", "", "delta1_q"};
      for (unsigned i = 0; i < n; ++i) names.push_back(b.pick(8) ? pool[b.pick(8)] : b.text(12));
      if (b.pick(16) != 0) attr_string(g, "controller_state_names", names, false);
      if (b.pick(2))
        dataset(f, "/controller/delta1", b.pick(4) ? N : near(N, b), 1 + b.pick(4), false, b);
      if (b.pick(2)) dataset(f, "/controller/u", b.pick(4) ? N : near(N, b), b.pick(3), false, b);
      if (b.pick(2)) dataset(f, "/controller/z", N, 3, false, b);
      H5Gclose(g);
    }
  }
  H5Fclose(f);
  std::vector<double> times;
  for (unsigned i = 0, n = 1 + b.pick(4); i < n; ++i)
    times.push_back((static_cast<double>(b.byte()) - 128.0) / 8.0);
  try {
    const dobibs::TraceStates ts = dobibs::read_trace_states(path, times);
    if (ts.rows.size() != times.size())
      fuzz::finding("read_trace_states returned a row count other than the times'");
    for (std::size_t r = 0; r < ts.rows.size(); ++r) {
      if (ts.rows[r].size() != ts.columns.size())
        fuzz::finding("a row with another number of columns than the header");
      // The row's t is a sample time at or before the requested time, and the next sample (if
      // any) is after it.
      const double got = ts.rows[r][0];
      const auto it = std::find(t.begin(), t.end(), got);
      if (it == t.end() || got > times[r] || (it + 1 != t.end() && *(it + 1) <= times[r]))
        fuzz::finding("the row for a requested time is not the last sample at or before it",
                      std::to_string(times[r]) + " -> " + std::to_string(got));
    }
  } catch (const dobibs::ConfigError&) {
  }
  return 0;
}
