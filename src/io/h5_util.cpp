// The shared HDF5 layer (see h5_util.hpp): handles, checked calls, attributes, datasets and the
// in-memory build of a file that io/atomic_file puts in place.
#include "h5_util.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"

namespace dobibs::h5 {

namespace {

// Deflate level 1 after shuffle for Storage::kCompressed (the sweep tables): 1% larger than
// level 4 for a quarter of the compressor's time (docs/integrator-study.md); higher levels buy
// nothing on shuffled doubles.
constexpr unsigned kDeflateLevel = 1;
// Rows per chunk of a compressed dataset (all columns in one chunk).
constexpr hsize_t kChunkRows = 4096;
// Growth step of the in-memory file image when the caller gives no size hint; every step is
// zero-filled by HDF5, and fresh pages are what a large write costs most.
constexpr std::size_t kCoreIncrement = std::size_t{1} << 20;

// Serialises every HDF5 call in the process (the library build is not thread-safe).
std::mutex g_hdf5_mutex;

// An HDF5 failure, described by what the writer was doing; turned into OutputError (with the
// path) at write_h5_atomic.
class Hdf5Failure : public std::runtime_error {
 public:
  explicit Hdf5Failure(const std::string& what) : std::runtime_error(what) {}
};

// The innermost message on the HDF5 error stack says why a call failed (e.g. "disk full");
// the API-level message only says which call.
herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* out) {
  if (n == 0 && err != nullptr && err->desc != nullptr) {
    *static_cast<std::string*>(out) = err->desc;
  }
  return 0;
}

Space make_space(const std::vector<hsize_t>& dims, const std::string& what) {
  if (dims.empty()) return Space(H5Screate(H5S_SCALAR), what + ": scalar dataspace");
  return Space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               what + ": dataspace");
}

void write_attribute(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data) {
  const std::string what = "attribute " + name;
  Space space = make_space(dims, what);
  Attribute attr(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                 "cannot create " + what);
  check(H5Awrite(attr.get(), mem_type, data), "cannot write " + what);
}

// The file image: the core driver's own buffer, taken over when the file closes (the callbacks
// below), so the image is not copied once more.
struct Image {
  struct Free {
    void operator()(char* p) const { std::free(p); }
  };
  std::unique_ptr<char, Free> data;
  std::size_t size = 0;
};

// Memory callbacks of the core driver: alloc_large/realloc, except that the buffer freed at
// file close is kept in *udata (an Image) instead. (The driver zero-fills the whole image, so
// its pages are all touched.)
void* image_malloc(size_t size, H5FD_file_image_op_t, void*) { return alloc_large(size); }
void* image_memcpy(void* dest, const void* src, size_t size, H5FD_file_image_op_t, void*) {
  return std::memcpy(dest, src, size);
}
void* image_realloc(void* ptr, size_t size, H5FD_file_image_op_t, void*) {
  // The driver's first write allocates the image through realloc(nullptr, size hint).
  return ptr ? std::realloc(ptr, size) : alloc_large(size);
}
// Property-list copies share the one Image, which outlives them (it lives in build_image).
void* udata_copy(void* udata) { return udata; }
herr_t udata_free(void*) { return 0; }
herr_t image_free(void* ptr, H5FD_file_image_op_t op, void* udata) {
  if (op == H5FD_FILE_IMAGE_OP_FILE_CLOSE && ptr != nullptr)
    static_cast<Image*>(udata)->data.reset(static_cast<char*>(ptr));
  else
    std::free(ptr);
  return 0;
}

// Build the whole file in memory (core driver, no backing store) and return its image. HDF5
// then never touches the disk: a write error (full disk, I/O error) surfaces in our own stdio
// code instead of inside H5Fclose, where HDF5 1.10 leaves the file half-closed and crashes at
// library shutdown. Call with g_hdf5_mutex held.
Image build_image(const FileContent& content, std::size_t size_hint) {
  // Library-level error printing would spam stderr from worker threads; failures are reported
  // through exceptions instead.
  check(H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), "cannot silence HDF5 error printing");

  PropList fapl(H5Pcreate(H5P_FILE_ACCESS), "file access property list");
  check(H5Pset_fapl_core(fapl.get(), size_hint > 0 ? size_hint : kCoreIncrement,
                         /*backing_store=*/0),
        "core file driver");
  // SEMI: closing the file fails if an object is still open, instead of silently deferring the
  // close; a leaked handle is then a visible error.
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "file close degree");
  Image image;
  H5FD_file_image_callbacks_t callbacks{image_malloc, image_memcpy, image_realloc, image_free,
                                        udata_copy,   udata_free,   &image};
  check(H5Pset_file_image_callbacks(fapl.get(), &callbacks), "file image callbacks");
  // No modification time on the root group either (see write_dataset).
  PropList fcpl(H5Pcreate(H5P_FILE_CREATE), "file creation property list");
  check(H5Pset_obj_track_times(fcpl.get(), 0), "root group time tracking");
  // The name only identifies the in-memory file; nothing is created under it.
  File file(H5Fcreate("dobibs-output.h5", H5F_ACC_TRUNC, fcpl.get(), fapl.get()),
            "cannot create the in-memory HDF5 file");
  {
    Group root(H5Gopen2(file.get(), "/", H5P_DEFAULT), "cannot open the root group");
    content(root.get());
  }
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush the HDF5 file");
  const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
  if (size < 0) fail("cannot get the size of the HDF5 file image");
  file.close("cannot close the HDF5 file");
  if (!image.data) fail("the HDF5 core driver did not hand over the file image");
  image.size = static_cast<std::size_t>(size);
  return image;
}

}  // namespace

void fail(const std::string& what) {
  std::string detail;
  // H5Ewalk2 does not clear the stack, so it still holds the failed call's errors.
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  throw Hdf5Failure(detail.empty() ? what : what + " (HDF5: " + detail + ")");
}

// Variable-length strings keep config_yaml out of the 64 KiB object header (the data lives in
// the global heap).
Datatype string_type(const std::string& what) {
  Datatype t(H5Tcopy(H5T_C_S1), what + ": string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), what + ": string size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), what + ": string charset");
  check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), what + ": string padding");
  return t;
}

void attr_string(hid_t obj, const std::string& name, const std::string& value) {
  Datatype t = string_type("attribute " + name);
  const char* p = value.c_str();
  write_attribute(obj, name, t.get(), t.get(), {}, &p);
}

void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values) {
  Datatype t = string_type("attribute " + name);
  std::vector<const char*> ptrs;
  ptrs.reserve(values.size());
  for (const auto& v : values) ptrs.push_back(v.c_str());
  // A zero-length array is a valid (empty) simple dataspace, which h5py reads as an empty array,
  // but H5Awrite rejects a null buffer even when there is nothing to write.
  const char* none = nullptr;
  write_attribute(obj, name, t.get(), t.get(), {static_cast<hsize_t>(values.size())},
                  ptrs.empty() ? static_cast<const void*>(&none) : ptrs.data());
}

void attr_double(hid_t obj, const std::string& name, double v) {
  write_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &v);
}

void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v) {
  write_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(v.size())},
                  v.data());
}

void attr_int64(hid_t obj, const std::string& name, std::int64_t v) {
  write_attribute(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &v);
}

void attr_uint64(hid_t obj, const std::string& name, std::uint64_t v) {
  write_attribute(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, &v);
}

void attr_int32(hid_t obj, const std::string& name, std::int32_t v) {
  write_attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {}, &v);
}

// A chunk must not exceed a fixed dimension of size 0, hence the contiguous empty dataset.
Dataset write_dataset(hid_t loc, const std::string& path, hid_t file_type, hid_t mem_type,
                      const std::vector<hsize_t>& dims, const void* data, Storage storage) {
  const std::string what = "dataset " + path;
  const hsize_t rows = dims.at(0);
  Space space = make_space(dims, what);

  PropList dcpl(H5Pcreate(H5P_DATASET_CREATE), what + ": creation property list");
  check(H5Pset_obj_track_times(dcpl.get(), 0), what + ": time tracking");
  if (rows > 0 && storage == Storage::kCompressed) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min(rows, kChunkRows);
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()),
          what + ": chunking");
    // Shuffle before deflate: grouping the bytes of the doubles makes them compress far better.
    check(H5Pset_shuffle(dcpl.get()), what + ": shuffle filter");
    check(H5Pset_deflate(dcpl.get(), kDeflateLevel), what + ": deflate filter");
  }
  Dataset ds(
      H5Dcreate2(loc, path.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      "cannot create " + what);
  if (rows > 0) {
    check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          "cannot write " + what);
  }
  return ds;
}

Dataset create_extensible(hid_t loc, const std::string& path, hid_t file_type) {
  const std::string what = "dataset " + path;
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED;
  Space space(H5Screate_simple(1, &zero, &unlimited), what + ": dataspace");
  PropList dcpl(H5Pcreate(H5P_DATASET_CREATE), what + ": creation property list");
  check(H5Pset_obj_track_times(dcpl.get(), 0), what + ": time tracking");
  check(H5Pset_chunk(dcpl.get(), 1, &kChunkRows), what + ": chunking");
  check(H5Pset_shuffle(dcpl.get()), what + ": shuffle filter");
  check(H5Pset_deflate(dcpl.get(), kDeflateLevel), what + ": deflate filter");
  return Dataset(
      H5Dcreate2(loc, path.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      "cannot create " + what);
}

void append_rows(hid_t ds, hid_t mem_type, hsize_t at, hsize_t n, const void* data,
                 const std::string& what) {
  if (n == 0) return;
  const hsize_t size = at + n;
  check(H5Dset_extent(ds, &size), "cannot extend " + what);
  Space file_space(H5Dget_space(ds), what + ": dataspace");
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &at, nullptr, &n, nullptr),
        what + ": selection");
  Space mem_space(H5Screate_simple(1, &n, nullptr), what + ": memory dataspace");
  check(H5Dwrite(ds, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
        "cannot write " + what);
}

hsize_t table_chunk_rows() { return kChunkRows; }

Group create_group(hid_t loc, const std::string& name, const std::string& what) {
  PropList gcpl(H5Pcreate(H5P_GROUP_CREATE), what + ": creation property list");
  check(H5Pset_obj_track_times(gcpl.get(), 0), what + ": time tracking");
  return Group(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
               "cannot create " + what);
}

bool exists(hid_t loc, const std::string& name) {
  // H5Lexists on "a/b" needs "a" to exist: check each prefix.
  if (name.empty()) return false;
  std::size_t start = name.front() == '/' ? 1 : 0;
  std::string prefix = name.substr(0, start);
  while (start <= name.size()) {
    const auto slash = name.find('/', start);
    const std::string part =
        name.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      prefix += (prefix.empty() || prefix.back() == '/' ? "" : "/") + part;
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

namespace {
Attribute open_attribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) fail("no attribute '" + name + "'");
  return Attribute(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute '" + name + "'");
}

template <class T>
T read_attr_scalar(hid_t obj, const std::string& name, hid_t mem_type) {
  Attribute a = open_attribute(obj, name);
  Space space(H5Aget_space(a.get()), "attribute '" + name + "': dataspace");
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    fail("attribute '" + name + "': expected one value");
  T v{};
  check(H5Aread(a.get(), mem_type, &v), "cannot read attribute '" + name + "'");
  return v;
}
}  // namespace

std::vector<std::string> read_attr_strings(hid_t obj, const std::string& name) {
  Attribute a = open_attribute(obj, name);
  Space space(H5Aget_space(a.get()), "attribute '" + name + "': dataspace");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  Datatype file_type(H5Aget_type(a.get()), "attribute '" + name + "': type");
  if (H5Tget_class(file_type.get()) != H5T_STRING || H5Tis_variable_str(file_type.get()) <= 0)
    fail("attribute '" + name + "': expected variable-length strings");
  Datatype t = string_type("attribute " + name);
  std::vector<char*> buf(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), nullptr);
  std::vector<std::string> out;
  if (n > 0) {
    check(H5Aread(a.get(), t.get(), buf.data()), "cannot read attribute '" + name + "'");
    for (char* c : buf) out.emplace_back(c ? c : "");
    H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, buf.data());
  }
  return out;
}

double read_attr_double(hid_t obj, const std::string& name) {
  return read_attr_scalar<double>(obj, name, H5T_NATIVE_DOUBLE);
}

std::uint64_t read_attr_uint64(hid_t obj, const std::string& name) {
  return read_attr_scalar<std::uint64_t>(obj, name, H5T_NATIVE_UINT64);
}

Array2 read_series(hid_t loc, const std::string& path) {
  if (!exists(loc, path)) fail("no dataset " + path);
  Dataset d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open dataset " + path);
  Space space(H5Dget_space(d.get()), "dataset " + path + ": dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) fail(path + ": expected a 1- or 2-dimensional dataset");
  hsize_t dims[2] = {0, 1};
  check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), "dataset " + path + ": dimensions");
  Array2 s;
  s.rows = dims[0];
  s.columns = rank == 2 ? dims[1] : 1;
  s.values.resize(s.rows * s.columns);
  if (!s.values.empty())
    check(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.values.data()),
          "cannot read dataset " + path);
  return s;
}

void read_h5(const std::string& path, const FileReader& content) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ConfigError(path + ": no such file");
  try {
    std::lock_guard<std::mutex> lock(g_hdf5_mutex);
    check(H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr), "cannot silence HDF5 error printing");
    if (H5Fis_hdf5(path.c_str()) <= 0) fail("not an HDF5 file (or a truncated one)");
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS), "file access property list");
    check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "file close degree");
    File file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()),
              "cannot open (damaged or truncated?)");
    content(file.get());
    file.close("cannot close");
  } catch (const Hdf5Failure& e) {
    throw ConfigError(path + ": " + e.what());
  }
}

void* alloc_large(std::size_t bytes) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  if (bytes < kHugePage) return std::malloc(bytes);
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  // Advice only: without transparent huge pages (or with them off) the block works the same.
  if (p) madvise(p, rounded, MADV_HUGEPAGE);
  return p;
}

void write_h5_atomic(const std::string& path, const FileContent& content, std::size_t size_hint) {
  // Create the temporary file first, so that an unusable path fails before the compression.
  AtomicFile file(path);
  write_h5_into(file, content, size_hint);
  file.publish();
}

void write_h5_into(AtomicFile& file, const FileContent& content, std::size_t size_hint) {
  Image image;
  try {
    std::lock_guard<std::mutex> lock(g_hdf5_mutex);
    image = build_image(content, size_hint);
  } catch (const Interrupted&) {
    throw;  // the content polls the interrupt flag; ~AtomicFile removes the temporary file
  } catch (const ConfigError&) {
    throw;  // bad input found by the content (a record read while the file is built)
  } catch (const OutputError&) {
    throw;  // another output of the content failed; the caller removes this one
  } catch (const std::exception& e) {  // Hdf5Failure, or bad_alloc from the buffers
    file.fail(e.what());
  }
  check_interrupt("writing an HDF5 file");
  // The disk write needs no lock: every writer has its own temporary file.
  file.write(image.data.get(), image.size);
}

}  // namespace dobibs::h5
