#pragma once
// A narrow HDF5 writer/reader. HDF5 stays private to this module: callers see
// spans, dims and attribute values only. Every dataset written through
// `write` carries `units` and `long_name` attributes (h5py/xarray read them).
//
// Files are written through an AtomicFile: H5Writer writes a temporary and
// `close()` renames it into place; a writer destroyed without close() (an
// exception on the way) removes the temporary.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace selfcharge::io {

// Attribute values. String arrays are variable-length UTF-8 (h5py: str),
// integer arrays int64 (H5MD's version = [1, 1] and box/boundary need both).
using AttrValue = std::variant<std::string, double, std::int64_t, std::vector<double>,
                               std::vector<std::int64_t>, std::vector<std::string>>;

struct DatasetMeta {
  std::string units;      // "px", "mm", "s", "1" for dimensionless, "gray" for gray levels
  std::string long_name;  // human description
};

class H5Writer {
 public:
  // Creates `final_path` (via a temporary). Throws RuntimeError on failure.
  explicit H5Writer(const std::filesystem::path& final_path);

  // A file that grows during a long run and may be continued after an
  // interruption: written at the fixed `tmp_path`, kept there when the
  // writer is destroyed without close(), renamed to `final_path` by close().
  // reopen = true opens an existing `tmp_path` for appending (InputError when
  // it is missing or unreadable).
  struct Stream {
    std::filesystem::path tmp_path;
    bool reopen = false;
  };
  H5Writer(const std::filesystem::path& final_path, const Stream& stream);
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  // Large datasets (> 4096 values) are chunked and, by default, compressed
  // (shuffle + deflate 1). Off: chunked only, for data where the CPU time
  // of deflate matters more than the file size (e.g. analyze's superposition
  // cube: 61 MB of float32 cost ~0.6 s of deflate for a 2.5x smaller file).
  // Applies to the datasets written after the call.
  void set_deflate(bool on);

  // Groups are created on demand for every path ("a/b/c").
  void write(const std::string& path, std::span<const double> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  void write(const std::string& path, std::span<const float> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  void write(const std::string& path, std::span<const std::int64_t> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  void write(const std::string& path, std::span<const std::int32_t> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  void write(const std::string& path, std::span<const std::uint8_t> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  void write(const std::string& path, std::span<const std::uint16_t> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  // A float dataset whose rows (index k of the first of >= 2 dimensions)
  // are separate buffers, row(k) pointing at the product of the other dims
  // values: the same dataset as write() of them joined, without the copy
  // that joins them (analyze's 61 MB cube of superpositions). Rows are
  // written one per call, the between_chunks hook between them.
  void write_rows(const std::string& path, const std::function<const float*(std::size_t)>& row,
                  const std::vector<std::size_t>& dims, const DatasetMeta& meta);
  // Variable-length string dataset (1-D).
  void write_strings(const std::string& path, const std::vector<std::string>& data);

  // Appendable datasets (first dimension unlimited), e.g. H5MD time series.
  // `row_dims` are the dims of one row (empty for scalars per row).
  void create_appendable(const std::string& path, const std::vector<std::size_t>& row_dims,
                         const DatasetMeta& meta, bool is_integer = false);
  // Appends one or more rows (data.size() a multiple of the row size).
  void append(const std::string& path, std::span<const double> rows);
  void append(const std::string& path, std::span<const std::int64_t> rows);
  // Rows of an appendable dataset now; shrinking to `rows` drops the rest
  // (a continued run drops what was written after its checkpoint).
  std::size_t rows(const std::string& path) const;
  void truncate_rows(const std::string& path, std::size_t rows);
  bool exists(const std::string& path) const;
  // Writes everything buffered to disk (a consistent file at a checkpoint).
  void flush();

  // HDF5 dimension scales (H5DS), so xarray/netCDF readers see named
  // dimensions and coordinates: `scale_path` (a 1-D dataset; made a scale
  // named after its last path component on first use) becomes the
  // coordinate of dimension `dim` of `dataset_path`.
  void attach_scale(const std::string& dataset_path, std::size_t dim, const std::string& scale_path);

  void create_group(const std::string& path);
  // Attribute on a group or dataset ("/" for the root).
  void set_attr(const std::string& obj_path, const std::string& key, const AttrValue& value);

  // Soft link: `link_path` -> `target_path` (H5MD shares time datasets this way).
  void hard_link(const std::string& target_path, const std::string& link_path);

  // Called between the chunk rows (first dimension) of a chunked dataset
  // while `write` stores it, e.g. to stop on a signal by throwing: a stack of
  // images is then no single long uninterruptible call. Unset: one write.
  void set_between_chunks(std::function<void()> hook);

  // Flushes, closes and renames into place. Throws RuntimeError on failure.
  void close();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Read-back (tests, resume, compare).
struct Dataset {
  std::vector<double> data;  // converted to double
  std::vector<std::size_t> dims;
};
class H5Reader {
 public:
  explicit H5Reader(const std::filesystem::path& path);  // InputError if unreadable
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;
  bool exists(const std::string& path) const;
  Dataset read(const std::string& path) const;
  std::string attr_string(const std::string& obj_path, const std::string& key) const;
  double attr_double(const std::string& obj_path, const std::string& key) const;
  bool has_attr(const std::string& obj_path, const std::string& key) const;

 private:
  std::int64_t file_;
  std::filesystem::path path_;
};

std::string hdf5_version();

}  // namespace selfcharge::io
