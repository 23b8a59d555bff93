// The HDF5 layer shared by the trace writer (h5_trace.cpp) and the table writer (h5_table.cpp):
// RAII handles for every HDF5 id, checked calls, attribute and dataset helpers, and the one path
// that builds a file in memory and puts it in place atomically. Private to src/io.
//
// Every HDF5 id lives in a move-only Handle, and every HDF5 return code is checked; a failure
// throws and the handles unwind in reverse order. The Debian serial HDF5 build is not
// thread-safe, so write_h5_atomic runs all HDF5 calls of a file under one global mutex (sweeps
// write traces from several threads); the helpers below must only be called from its content
// callback.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace dobibs {
class AtomicFile;
}

namespace dobibs::h5 {

/// malloc for a large, short-lived buffer (a trace's samples, a file image): from 2 MiB up the
/// block is 2 MiB-aligned and advised to transparent huge pages, so its first touch costs a few
/// page faults instead of one per 4 KiB (on the 2-core VM ~20 us each, the larger part of a
/// traced run's extra cost: docs/integrator-study.md). Release with std::free; nullptr when out
/// of memory.
void* alloc_large(std::size_t bytes);

/// Throw (as OutputError at write_h5_atomic's boundary) with the innermost HDF5 message.
[[noreturn]] void fail(const std::string& what);
inline void check(herr_t rc, const std::string& what) {
  if (rc < 0) fail(what);
}

/// Owns one HDF5 id and closes it with the matching H5*close function.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle(hid_t id, const std::string& what) : id_(id) {
    if (id_ < 0) fail(what);
  }
  ~Handle() {
    // Errors here cannot be reported (we may be unwinding); close() reports them.
    if (id_ >= 0) Close(id_);
  }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      if (id_ >= 0) Close(id_);
      id_ = std::exchange(o.id_, -1);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  /// Close now and report failure (for the file, whose close writes its last metadata).
  void close(const std::string& what) {
    const hid_t id = std::exchange(id_, -1);
    check(Close(id), what);
  }

 private:
  hid_t id_;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Space = Handle<H5Sclose>;
using Dataset = Handle<H5Dclose>;
using PropList = Handle<H5Pclose>;
using Attribute = Handle<H5Aclose>;
using Datatype = Handle<H5Tclose>;

/// Variable-length UTF-8 C strings (no length limit; h5py reads them back as str).
Datatype string_type(const std::string& what);

// Scalar (or 1-D) attributes with fixed little-endian file types: files are byte-identical
// across hosts.
void attr_string(hid_t obj, const std::string& name, const std::string& value);
void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values);
void attr_double(hid_t obj, const std::string& name, double v);
void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v);
void attr_int64(hid_t obj, const std::string& name, std::int64_t v);
void attr_uint64(hid_t obj, const std::string& name, std::uint64_t v);
void attr_int32(hid_t obj, const std::string& name, std::int32_t v);

/// How a dataset's data is stored: contiguous and unfiltered, or chunked along the rows
/// (4096 rows per chunk), shuffled and deflated.
enum class Storage { kContiguous, kCompressed };

/// Create the dataset `path` (absolute, or relative to `loc`) of shape `dims` (rows first) and
/// write `data` (in `mem_type`; not read when there are no rows), stored as `storage` says; an
/// empty dataset is always contiguous. No modification time is stored, so equal content gives
/// equal bytes.
Dataset write_dataset(hid_t loc, const std::string& path, hid_t file_type, hid_t mem_type,
                      const std::vector<hsize_t>& dims, const void* data, Storage storage);

/// A 1-D dataset of `file_type` that grows as rows are appended: chunked (table_chunk_rows()
/// rows), shuffled and deflated as Storage::kCompressed, no modification time.
Dataset create_extensible(hid_t loc, const std::string& path, hid_t file_type);
/// Append `n` rows (in `mem_type`) at row `at` (its current length) of an extensible dataset.
void append_rows(hid_t ds, hid_t mem_type, hsize_t at, hsize_t n, const void* data,
                 const std::string& what);
/// Rows per chunk of a compressed dataset (4096).
hsize_t table_chunk_rows();

/// A group without a stored modification time (see write_dataset).
Group create_group(hid_t loc, const std::string& name, const std::string& what);

/// Fills a new file through its root group (paths may be absolute).
using FileContent = std::function<void(hid_t root)>;
/// Build an HDF5 file with `content` in memory and put it at `path` atomically (io/atomic_file);
/// throws OutputError naming the path. `size_hint` (bytes, 0: unknown) sizes the in-memory image
/// up front, so a large file is not grown (and zero-filled) step by step.
void write_h5_atomic(const std::string& path, const FileContent& content,
                     std::size_t size_hint = 0);
/// The same into `file`'s temporary file, closed but not renamed (AtomicFile::publish() puts it
/// in place): for a file that must appear together with others.
void write_h5_into(AtomicFile& file, const FileContent& content, std::size_t size_hint = 0);

// Reading (trace_reader.cpp, the sweep's resume check). Call only from read_h5's callback.

/// Whether `name` (a path relative to `loc`) exists as a link.
bool exists(hid_t loc, const std::string& name);
/// A string attribute: a scalar gives one string, a 1-D array its elements. Throws naming it
/// when missing or unreadable.
std::vector<std::string> read_attr_strings(hid_t obj, const std::string& name);
double read_attr_double(hid_t obj, const std::string& name);
std::uint64_t read_attr_uint64(hid_t obj, const std::string& name);

/// A float64 dataset of rank 1 or 2: its values row-major, its rows and columns (1 for rank 1).
struct Array2 {
  std::vector<double> values;
  std::size_t rows = 0, columns = 1;
};
Array2 read_series(hid_t loc, const std::string& path);

/// Open the regular file `path` read-only and call `content` with the file id, under the
/// process-wide HDF5 lock. Throws ConfigError "<path>: <why>" for a missing, non-HDF5,
/// truncated or unreadable file, and for any failure the callback reports through fail().
using FileReader = std::function<void(hid_t file)>;
void read_h5(const std::string& path, const FileReader& content);

}  // namespace dobibs::h5
