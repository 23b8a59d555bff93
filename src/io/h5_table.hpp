// The sweep summary's HDF5 tables (layout: docs/hdf5-layout.md, `dobibs-sweep-summary`): one
// group per table, one 1-D dataset per column, rows appended in blocks while the file is built
// in memory (h5_util.hpp, write_h5_into), so a table of a million runs never sits in memory
// whole. Private to src/io.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "h5_util.hpp"

namespace dobibs {

/// Format version of the summary file (docs/hdf5-layout.md).
inline constexpr int kSummaryFormatVersion = 2;

/// A column: float64 numbers, or UTF-8 strings of at most `width` bytes (fixed-length,
/// NUL-padded, compressed like the numbers).
struct TableColumn {
  std::string name, units;
  bool is_string = false;
  std::size_t width = 1;  ///< strings: the longest value's length in bytes (at least 1)
};

/// The root attributes `format`, `format_version` and the caller's string attributes (names
/// non-empty, distinct, not reserved; no NUL anywhere). Throws through h5::fail.
void write_summary_attributes(hid_t root,
                              const std::vector<std::pair<std::string, std::string>>& attributes);

/// One table (/<group>) being written: set every column of a row, end_row(), ..., finish().
/// Column names must be distinct HDF5 link names. Call only inside write_h5_into's callback.
class H5TableStream {
 public:
  H5TableStream(hid_t root, const std::string& group, std::vector<TableColumn> columns);
  void set(std::size_t column, double v);
  /// A string value (fails when longer than the column's width or holding a NUL byte).
  void set(std::size_t column, std::string_view text);
  void end_row();
  /// Write the rows still buffered (also when the table is empty).
  void finish();
  std::size_t rows() const { return rows_; }
  const std::vector<TableColumn>& columns() const { return columns_; }

 private:
  void flush();
  std::string group_path_;
  std::vector<TableColumn> columns_;
  h5::Group group_;
  std::vector<h5::Dataset> datasets_;
  std::vector<h5::Datatype> types_;  // fixed-length string types (one per string column)
  std::vector<std::vector<double>> numbers_;
  std::vector<std::vector<char>> strings_;  // block rows x width bytes
  std::size_t buffered_ = 0, rows_ = 0;
};

}  // namespace dobibs
