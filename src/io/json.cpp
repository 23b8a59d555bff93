#include "dobibs/io/json.hpp"

#include <cmath>

#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/record_schema.hpp"

namespace dobibs {

std::string json_text(const Json& j) { return j.dump(2) + "\n"; }

void write_json_file(const std::string& path, const Json& j) {
  write_file_atomic(path, json_text(j));
}

namespace {
template <class T>
void add_fields(Json& out, std::span<const Field<T>> fields, const T& record) {
  for (const auto& f : fields) {
    const double v = f.get(record);
    if (f.kind == Field<T>::Kind::kCount)
      out[f.name] = static_cast<long>(v);
    else if (std::isfinite(v))
      out[f.name] = v;
    else
      out[f.name] = nullptr;
  }
}
}  // namespace

Json run_outcome_json(const RunMetrics& m, const SolverStats& s) {
  Json j = Json::object();
  add_fields(j, metric_fields(), m);
  add_fields(j, solver_fields(), s);
  return j;
}

}  // namespace dobibs
