// The sweep summary's HDF5 tables (io/h5_table.hpp; layout: docs/hdf5-layout.md), on the shared
// HDF5 layer (h5_util.hpp).
#include "dobibs/io/h5_table.hpp"

#include <set>
#include <string>
#include <vector>

#include "h5_util.hpp"

namespace dobibs {

namespace {

using namespace h5;

constexpr int kSummaryFormatVersion = 1;  // dobibs-sweep-summary

// A group or dataset name: one non-empty link name ("/" would nest, "." names the parent).
bool valid_link_name(const std::string& name) {
  return !name.empty() && name != "." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

// Strings are written as C strings; an embedded NUL would silently cut them.
bool has_nul(const std::string& s) { return s.find('\0') != std::string::npos; }

std::size_t column_length(const H5Column& c) {
  return c.is_string ? c.strings.size() : c.numbers.size();
}

// Check the whole table before anything is created, so a bad table leaves no file behind.
void validate_table(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes) {
  std::set<std::string> group_names;
  for (const H5Group& g : groups) {
    if (!valid_link_name(g.name)) output_fail(path, "invalid group name \"" + g.name + "\"");
    if (!group_names.insert(g.name).second) output_fail(path, "duplicate group /" + g.name);
    const std::string where = "group /" + g.name + ": ";
    std::set<std::string> column_names;
    for (const H5Column& c : g.columns) {
      if (!valid_link_name(c.name))
        output_fail(path, where + "invalid column name \"" + c.name + "\"");
      if (!column_names.insert(c.name).second)
        output_fail(path, where + "duplicate column " + c.name);
      // The other vector must be empty: data there would otherwise be dropped silently.
      if (c.is_string ? !c.numbers.empty() : !c.strings.empty()) {
        output_fail(path, where + "column " + c.name +
                              (c.is_string ? " is a string column but holds numbers"
                                           : " is a numeric column but holds strings"));
      }
      for (const std::string& v : c.strings)
        if (has_nul(v)) output_fail(path, where + "column " + c.name + " has a string with NUL");
      if (has_nul(c.units)) output_fail(path, where + "column " + c.name + ": units contain NUL");
      const H5Column& first = g.columns.front();
      if (column_length(c) != column_length(first)) {
        output_fail(path, where + "columns of different lengths (" + first.name + " has " +
                              std::to_string(column_length(first)) + " rows, " + c.name + " has " +
                              std::to_string(column_length(c)) + ")");
      }
    }
  }
  std::set<std::string> attribute_names{"format", "format_version"};
  for (const auto& [name, value] : attributes) {
    if (name.empty() || has_nul(name))
      output_fail(path, "invalid root attribute name \"" + name + "\"");
    if (name == "format" || name == "format_version")
      output_fail(path, "root attribute " + name + " is reserved");
    if (!attribute_names.insert(name).second) output_fail(path, "duplicate root attribute " + name);
    if (has_nul(value)) output_fail(path, "root attribute " + name + " contains NUL");
  }
}

// One 1-D dataset per column: float64, or variable-length UTF-8 strings.
void write_column(hid_t group, const std::string& path, const H5Column& c) {
  const std::vector<hsize_t> dims{static_cast<hsize_t>(column_length(c))};
  Dataset ds = [&] {
    if (!c.is_string)
      return write_dataset(group, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, c.numbers.data(),
                           Storage::kCompressed);
    Datatype t = string_type("dataset " + path);
    std::vector<const char*> ptrs;
    ptrs.reserve(c.strings.size());
    for (const auto& v : c.strings) ptrs.push_back(v.c_str());
    return write_dataset(group, path, t.get(), t.get(), dims, ptrs.data(), Storage::kCompressed);
  }();
  attr_string(ds.get(), "units", c.units);
}

void write_table_content(hid_t root, const std::vector<H5Group>& groups,
                         const std::vector<std::pair<std::string, std::string>>& attributes) {
  attr_string(root, "format", "dobibs-sweep-summary");
  attr_int32(root, "format_version", kSummaryFormatVersion);
  for (const auto& [name, value] : attributes) attr_string(root, name, value);
  for (const H5Group& g : groups) {
    const std::string group_path = "/" + g.name;
    Group hg = create_group(root, g.name, "group " + group_path);
    for (const H5Column& c : g.columns) write_column(hg.get(), group_path + "/" + c.name, c);
  }
}

}  // namespace

void write_table_h5(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes) {
  validate_table(path, groups, attributes);
  h5::write_h5_atomic(path, [&](hid_t root) { write_table_content(root, groups, attributes); });
}

void append_table_h5(AtomicFile& file, const std::string& path, const std::vector<H5Group>& groups,
                     const std::vector<std::pair<std::string, std::string>>& attributes) {
  validate_table(path, groups, attributes);
  h5::append_h5(file, [&](hid_t root) { write_table_content(root, groups, attributes); });
}

}  // namespace dobibs
