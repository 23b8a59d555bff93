// HDF5 tables (the sweep summary, layout: docs/hdf5-layout.md): one dataset per column under
// /<group>/<column>, written atomically.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "dobibs/io/atomic_file.hpp"  // OutputError; the writer below is atomic

namespace dobibs {

/// A column of a table written to HDF5: numbers (float64) or strings, with units.
struct H5Column {
  std::string name;
  std::string units;            ///< "" for dimensionless or strings
  std::vector<double> numbers;  ///< used when strings is empty
  std::vector<std::string> strings;
  bool is_string = false;
};
/// A group of equally long columns, e.g. /runs or /aggregates.
struct H5Group {
  std::string name;
  std::vector<H5Column> columns;
};

/// Write tables (one dataset per column, under /<group>/<column>) and root string attributes
/// to `path`, atomically. Throws OutputError.
void write_table_h5(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes);
/// The same file appended to `file` (the temporary file of `path`), not yet committed: for an
/// output replaced together with others (AtomicFile::flush). Throws OutputError.
void append_table_h5(AtomicFile& file, const std::string& path, const std::vector<H5Group>& groups,
                     const std::vector<std::pair<std::string, std::string>>& attributes);

}  // namespace dobibs
