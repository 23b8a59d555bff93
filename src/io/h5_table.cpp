// The sweep summary's HDF5 tables (h5_table.hpp; layout: docs/hdf5-layout.md), on the shared
// HDF5 layer (h5_util.hpp).
#include "h5_table.hpp"

#include <algorithm>
#include <cstring>
#include <set>

namespace dobibs {

using namespace h5;

namespace {

// A group or dataset name: one non-empty link name ("/" would nest, "." names the parent).
bool valid_link_name(const std::string& name) {
  return !name.empty() && name != "." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

bool has_nul(std::string_view s) { return s.find('\0') != std::string_view::npos; }

Datatype fixed_string_type(std::size_t width, const std::string& what) {
  Datatype t(H5Tcopy(H5T_C_S1), what + ": string type");
  check(H5Tset_size(t.get(), std::max<std::size_t>(width, 1)), what + ": string size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), what + ": string charset");
  check(H5Tset_strpad(t.get(), H5T_STR_NULLPAD), what + ": string padding");
  return t;
}

Group table_group(hid_t root, const std::string& name) {
  if (!valid_link_name(name)) fail("invalid group name \"" + name + "\"");
  return create_group(root, name, "group /" + name);
}

}  // namespace

void write_summary_attributes(hid_t root,
                              const std::vector<std::pair<std::string, std::string>>& attributes) {
  std::set<std::string> names{"format", "format_version"};
  for (const auto& [name, value] : attributes) {
    if (name.empty() || has_nul(name)) fail("invalid root attribute name \"" + name + "\"");
    if (name == "format" || name == "format_version")
      fail("root attribute " + name + " is reserved");
    if (!names.insert(name).second) fail("duplicate root attribute " + name);
    if (has_nul(value)) fail("root attribute " + name + " contains NUL");
  }
  attr_string(root, "format", "dobibs-sweep-summary");
  attr_int32(root, "format_version", kSummaryFormatVersion);
  for (const auto& [name, value] : attributes) attr_string(root, name, value);
}

H5TableStream::H5TableStream(hid_t root, const std::string& group, std::vector<TableColumn> columns)
    : group_path_("/" + group), columns_(std::move(columns)), group_(table_group(root, group)) {
  std::set<std::string> names;
  std::vector<std::string> order;
  const std::size_t block = table_chunk_rows();
  for (auto& c : columns_) {
    const std::string what = group_path_ + "/" + c.name;
    if (!valid_link_name(c.name))
      fail("group " + group_path_ + ": invalid column name \"" + c.name + "\"");
    if (!names.insert(c.name).second) fail("group " + group_path_ + ": duplicate column " + c.name);
    if (has_nul(c.units)) fail("column " + what + ": units contain NUL");
    c.width = std::max<std::size_t>(c.width, 1);
    if (c.is_string) {
      types_.push_back(fixed_string_type(c.width, "dataset " + what));
      datasets_.push_back(create_extensible(group_.get(), c.name, types_.back().get()));
      strings_.emplace_back(block * c.width, '\0');
      numbers_.emplace_back();
    } else {
      types_.emplace_back(H5Tcopy(H5T_NATIVE_DOUBLE), "dataset " + what + ": type");
      datasets_.push_back(create_extensible(group_.get(), c.name, H5T_IEEE_F64LE));
      numbers_.emplace_back(block, 0.0);
      strings_.emplace_back();
    }
    attr_string(datasets_.back().get(), "units", c.units);
    order.push_back(c.name);
  }
  // HDF5 lists a group's links by name: the table's column order is kept here.
  attr_strings(group_.get(), "columns", order);
}

void H5TableStream::set(std::size_t column, double v) { numbers_[column][buffered_] = v; }

void H5TableStream::set(std::size_t column, std::string_view text) {
  const TableColumn& c = columns_[column];
  if (text.size() > c.width)
    fail("column " + group_path_ + "/" + c.name + ": a value of " + std::to_string(text.size()) +
         " bytes, wider than the column (" + std::to_string(c.width) + ")");
  if (has_nul(text)) fail("column " + group_path_ + "/" + c.name + " has a string with NUL");
  char* cell = strings_[column].data() + buffered_ * c.width;
  std::memcpy(cell, text.data(), text.size());
  std::memset(cell + text.size(), 0, c.width - text.size());
}

void H5TableStream::end_row() {
  ++buffered_;
  if (buffered_ == table_chunk_rows()) flush();
}

void H5TableStream::flush() {
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const std::string what = "dataset " + group_path_ + "/" + columns_[k].name;
    if (columns_[k].is_string)
      append_rows(datasets_[k].get(), types_[k].get(), rows_, buffered_, strings_[k].data(), what);
    else
      append_rows(datasets_[k].get(), H5T_NATIVE_DOUBLE, rows_, buffered_, numbers_[k].data(),
                  what);
  }
  rows_ += buffered_;
  buffered_ = 0;
}

void H5TableStream::finish() {
  flush();
  for (auto& d : datasets_) d.close("cannot close a dataset of " + group_path_);
  datasets_.clear();
}

}  // namespace dobibs
