#include "selfcharge/io/h5.hpp"

#include <hdf5.h>
#include <hdf5_hl.h>

#include <cstdio>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"

namespace selfcharge::io {

namespace {
// A file whose close failed (disk full) stays half-closed inside HDF5 1.10,
// and the library's clean-up at exit then crashes on it (H5F__close_cb, a
// SIGSEGV after the error line). Every file of this module is closed
// explicitly (or discarded with its temporary), so that clean-up is not
// needed; H5dont_atexit must run before the first HDF5 call.
[[maybe_unused]] const bool kNoAtexitCleanup = [] {
  H5dont_atexit();
  return true;
}();
}  // namespace


namespace {

// RAII for HDF5 ids.
struct Id {
  hid_t id = -1;
  herr_t (*closer)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), closer(c) {}
  ~Id() {
    if (id >= 0 && closer) closer(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

[[noreturn]] void fail(const std::string& what, const std::string& where) {
  throw RuntimeError("HDF5: cannot " + what + " " + where + " (disk full or unwritable?)");
}

void check(herr_t st, const std::string& what, const std::string& where) {
  if (st < 0) fail(what, where);
}

std::vector<hsize_t> to_h(const std::vector<std::size_t>& d) {
  return std::vector<hsize_t>(d.begin(), d.end());
}

std::size_t product(const std::vector<std::size_t>& d) {
  std::size_t n = 1;
  for (auto x : d) n *= x;
  return n;
}

hid_t lcpl() {
  static hid_t p = [] {
    hid_t q = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(q, 1);
    return q;
  }();
  return p;
}

struct Silence {
  Silence() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const Silence silence_hdf5_stack_printing;
// Debian's HDF5 keeps the error-printing setting per thread: a writer used
// from another thread (analyze writes its superposition cube on one) silences
// that thread too, or a failed write (disk full) prints HDF5's stack.
void silence_this_thread() { thread_local const Silence s; }

}  // namespace

struct H5Writer::Impl {
  AtomicFile file;
  hid_t fid = -1;
  std::function<void()> between_chunks;
  bool deflate = true;  // set_deflate()
  explicit Impl(const std::filesystem::path& p) : file(p) {}
  Impl(const std::filesystem::path& p, const std::filesystem::path& tmp) : file(p, tmp, true) {}
  ~Impl() {
    if (fid >= 0) H5Fclose(fid);
  }

  static void set_meta(const DatasetMeta& m, const std::string& path, H5Writer& w) {
    w.set_attr(path, "units", m.units);
    w.set_attr(path, "long_name", m.long_name);
  }

  template <class T>
  void write(H5Writer& w, const std::string& path, std::span<const T> data,
             const std::vector<std::size_t>& dims, const DatasetMeta& meta, hid_t mem_type,
             hid_t file_type) {
    if (product(dims) != data.size())
      throw RuntimeError("internal: dataset " + path + " dims do not match data size");
    const std::size_t row = dims.empty() || dims[0] == 0 ? 0 : data.size() / dims[0];
    write_rows<T>(w, path, data.empty() ? nullptr : data.data(), [&](std::size_t k) { return data.data() + k * row; },
                  dims, meta, mem_type, file_type);
  }

  // The dataset of `dims` whose row k (index k of the first dimension) is at
  // row(k); `all` is the whole of it when it is contiguous (else null).
  template <class T, class Row>
  void write_rows(H5Writer& w, const std::string& path, const T* all, const Row& row,
                  const std::vector<std::size_t>& dims, const DatasetMeta& meta, hid_t mem_type,
                  hid_t file_type) {
    silence_this_thread();
    const std::size_t total = product(dims);
    auto hd = to_h(dims);
    Id space(H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr), H5Sclose);
    Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    // Chunk + deflate large datasets (superpositions); small ones stay contiguous.
    if (total > 4096 && !hd.empty()) {
      std::vector<hsize_t> chunk = hd;
      chunk[0] = 1;
      if (hd.size() == 1) chunk[0] = std::min<hsize_t>(hd[0], 65536);
      H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
      // Shuffle + deflate level 1: most of level 9's gain on float images at a
      // fraction of the time (analyze writes ~20 frames of 640x480 floats).
      if (deflate) {
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 1);
      }
    }
    Id ds(H5Dcreate2(fid, path.c_str(), file_type, space, lcpl(), dcpl, H5P_DEFAULT), H5Dclose);
    if (ds < 0) fail("create dataset", path);
    if (total > 0 && (between_chunks || !all) && total > 4096 && hd.size() > 1 && hd[0] > 1) {
      // One chunk row (chunk[0] = 1) per call, the hook between them.
      std::vector<hsize_t> start(hd.size(), 0), count = hd;
      count[0] = 1;
      Id mem(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
      for (hsize_t k = 0; k < hd[0]; ++k) {
        if (k > 0 && between_chunks) between_chunks();
        start[0] = k;
        check(H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
              "select", path);
        check(H5Dwrite(ds, mem_type, mem, space, H5P_DEFAULT, row(static_cast<std::size_t>(k))), "write", path);
      }
    } else if (total > 0) {
      std::vector<T> joined;  // rows of a small dataset (or one row): one write
      if (!all) {
        const std::size_t n = total / dims[0];
        joined.reserve(total);
        for (std::size_t k = 0; k < dims[0]; ++k) joined.insert(joined.end(), row(k), row(k) + n);
        all = joined.data();
      }
      check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, all), "write", path);
    }
    set_meta(meta, path, w);
  }
};

H5Writer::H5Writer(const std::filesystem::path& final_path)
    : impl_(std::make_unique<Impl>(final_path)) {
  impl_->fid = H5Fcreate(impl_->file.tmp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (impl_->fid < 0) fail("create file", final_path.string());
}

H5Writer::H5Writer(const std::filesystem::path& final_path, const Stream& stream)
    : impl_(std::make_unique<Impl>(final_path, stream.tmp_path)) {
  if (stream.reopen) {
    impl_->fid = H5Fopen(stream.tmp_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (impl_->fid < 0)
      throw InputError("cannot reopen the partial output " + stream.tmp_path.string() +
                       " (missing or damaged); start the run again without resuming");
  } else {
    impl_->fid = H5Fcreate(stream.tmp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (impl_->fid < 0) fail("create file", stream.tmp_path.string());
  }
}

H5Writer::~H5Writer() = default;

void H5Writer::write(const std::string& p, std::span<const double> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE);
}
void H5Writer::write(const std::string& p, std::span<const float> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_FLOAT, H5T_IEEE_F32LE);
}
void H5Writer::write_rows(const std::string& p, const std::function<const float*(std::size_t)>& row,
                          const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write_rows<float>(*this, p, nullptr, row, dims, m, H5T_NATIVE_FLOAT, H5T_IEEE_F32LE);
}
void H5Writer::write(const std::string& p, std::span<const std::int64_t> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_INT64, H5T_STD_I64LE);
}
void H5Writer::write(const std::string& p, std::span<const std::int32_t> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_INT32, H5T_STD_I32LE);
}
void H5Writer::write(const std::string& p, std::span<const std::uint8_t> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_UINT8, H5T_STD_U8LE);
}
void H5Writer::write(const std::string& p, std::span<const std::uint16_t> d,
                     const std::vector<std::size_t>& dims, const DatasetMeta& m) {
  impl_->write(*this, p, d, dims, m, H5T_NATIVE_UINT16, H5T_STD_U16LE);
}

void H5Writer::write_strings(const std::string& path, const std::vector<std::string>& data) {
  std::vector<const char*> ptrs;
  for (auto& s : data) ptrs.push_back(s.c_str());
  hsize_t n = data.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Id ds(H5Dcreate2(impl_->fid, path.c_str(), type, space, lcpl(), H5P_DEFAULT, H5P_DEFAULT),
        H5Dclose);
  if (ds < 0) fail("create dataset", path);
  if (n) check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "write", path);
}

void H5Writer::create_appendable(const std::string& path, const std::vector<std::size_t>& row,
                                 const DatasetMeta& meta, bool is_integer) {
  std::vector<hsize_t> dims{0}, maxd{H5S_UNLIMITED}, chunk{64};
  for (auto r : row) {
    dims.push_back(r);
    maxd.push_back(r);
    chunk.push_back(r);
  }
  std::size_t rowsize = product(row);
  if (rowsize > 1024) chunk[0] = 1;
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxd.data()), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  if (rowsize > 1024) H5Pset_deflate(dcpl, 4);
  Id ds(H5Dcreate2(impl_->fid, path.c_str(), is_integer ? H5T_STD_I64LE : H5T_IEEE_F64LE, space,
                   lcpl(), dcpl, H5P_DEFAULT),
        H5Dclose);
  if (ds < 0) fail("create dataset", path);
  set_attr(path, "units", meta.units);
  set_attr(path, "long_name", meta.long_name);
}

namespace {
template <class T>
void append_rows(hid_t fid, const std::string& path, std::span<const T> data, hid_t mem_type) {
  Id ds(H5Dopen2(fid, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) fail("open dataset", path);
  Id space(H5Dget_space(ds), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  hsize_t rowsize = 1;
  for (int i = 1; i < rank; ++i) rowsize *= dims[i];
  if (data.empty()) return;
  if (data.size() % rowsize != 0)
    throw RuntimeError("internal: append to " + path + " with a partial row");
  const hsize_t nrows = data.size() / rowsize;
  std::vector<hsize_t> newd = dims;
  newd[0] += nrows;
  check(H5Dset_extent(ds, newd.data()), "extend", path);
  Id fspace(H5Dget_space(ds), H5Sclose);
  std::vector<hsize_t> start(rank, 0), count = newd;
  start[0] = dims[0];
  count[0] = nrows;
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Id mspace(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  check(H5Dwrite(ds, mem_type, mspace, fspace, H5P_DEFAULT, data.data()), "append", path);
}
}  // namespace

void H5Writer::append(const std::string& path, std::span<const double> rows) {
  append_rows(impl_->fid, path, rows, H5T_NATIVE_DOUBLE);
}
void H5Writer::append(const std::string& path, std::span<const std::int64_t> rows) {
  append_rows(impl_->fid, path, rows, H5T_NATIVE_INT64);
}

bool H5Writer::exists(const std::string& path) const {
  return H5Lexists(impl_->fid, path.c_str(), H5P_DEFAULT) > 0;
}

std::size_t H5Writer::rows(const std::string& path) const {
  Id ds(H5Dopen2(impl_->fid, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw InputError("the partial output has no dataset " + path);
  Id space(H5Dget_space(ds), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 1) return 0;
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims[0];
}

void H5Writer::truncate_rows(const std::string& path, std::size_t n) {
  Id ds(H5Dopen2(impl_->fid, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw InputError("the partial output has no dataset " + path);
  Id space(H5Dget_space(ds), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  if (dims[0] < n)
    throw InputError("the partial output holds " + std::to_string(dims[0]) + " rows of " + path +
                     ", the checkpoint expects " + std::to_string(n) +
                     "; start the run again without resuming");
  dims[0] = n;
  check(H5Dset_extent(ds, dims.data()), "shrink", path);
}

void H5Writer::set_between_chunks(std::function<void()> hook) { impl_->between_chunks = std::move(hook); }

void H5Writer::flush() {
  check(H5Fflush(impl_->fid, H5F_SCOPE_GLOBAL), "flush", impl_->file.tmp_path().string());
}

void H5Writer::attach_scale(const std::string& dataset_path, std::size_t dim,
                            const std::string& scale_path) {
  Id scale(H5Dopen2(impl_->fid, scale_path.c_str(), H5P_DEFAULT), H5Dclose);
  if (scale < 0) fail("open dimension scale", scale_path);
  if (H5DSis_scale(scale) <= 0) {
    const std::string name = scale_path.substr(scale_path.find_last_of('/') + 1);
    check(H5DSset_scale(scale, name.c_str()), "make dimension scale", scale_path);
  }
  Id ds(H5Dopen2(impl_->fid, dataset_path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) fail("open dataset", dataset_path);
  check(H5DSattach_scale(ds, scale, static_cast<unsigned>(dim)), "attach dimension scale",
        dataset_path + " <- " + scale_path);
}

void H5Writer::create_group(const std::string& path) {
  if (H5Lexists(impl_->fid, path.c_str(), H5P_DEFAULT) > 0) return;
  Id g(H5Gcreate2(impl_->fid, path.c_str(), lcpl(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (g < 0) fail("create group", path);
}

void H5Writer::set_attr(const std::string& obj, const std::string& key, const AttrValue& v) {
  if (obj != "/" && H5Lexists(impl_->fid, obj.c_str(), H5P_DEFAULT) <= 0) create_group(obj);
  Id o(H5Oopen(impl_->fid, obj.c_str(), H5P_DEFAULT), H5Oclose);
  if (o < 0) fail("open object", obj);
  if (H5Aexists(o, key.c_str()) > 0) H5Adelete(o, key.c_str());
  if (auto* s = std::get_if<std::string>(&v)) {
    // Variable-length UTF-8: h5py returns these as str (fixed-length ones come back as bytes).
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (a < 0) fail("create attribute", obj + "@" + key);
    const char* ptr = s->c_str();
    check(H5Awrite(a, type, &ptr), "write attribute", obj + "@" + key);
  } else if (auto* d = std::get_if<double>(&v)) {
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(a, H5T_NATIVE_DOUBLE, d), "write attribute", obj + "@" + key);
  } else if (auto* i = std::get_if<std::int64_t>(&v)) {
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(a, H5T_NATIVE_INT64, i), "write attribute", obj + "@" + key);
  } else if (auto* iv = std::get_if<std::vector<std::int64_t>>(&v)) {
    hsize_t n = iv->size();
    Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(a, H5T_NATIVE_INT64, iv->data()), "write attribute", obj + "@" + key);
  } else if (auto* sv = std::get_if<std::vector<std::string>>(&v)) {
    std::vector<const char*> ptrs;
    for (auto& x : *sv) ptrs.push_back(x.c_str());
    hsize_t n = ptrs.size();
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(a, type, ptrs.data()), "write attribute", obj + "@" + key);
  } else {
    auto& vec = std::get<std::vector<double>>(v);
    hsize_t n = vec.size();
    Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    Id a(H5Acreate2(o, key.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(H5Awrite(a, H5T_NATIVE_DOUBLE, vec.data()), "write attribute", obj + "@" + key);
  }
}

void H5Writer::hard_link(const std::string& target, const std::string& link) {
  check(H5Lcreate_hard(impl_->fid, target.c_str(), impl_->fid, link.c_str(), lcpl(), H5P_DEFAULT),
        "link", link);
}

void H5Writer::set_deflate(bool on) { impl_->deflate = on; }

void H5Writer::close() {
  if (impl_->fid >= 0) {
    herr_t st = H5Fflush(impl_->fid, H5F_SCOPE_GLOBAL);
    herr_t st2 = H5Fclose(impl_->fid);
    impl_->fid = -1;
    if (st < 0 || st2 < 0) fail("write", impl_->file.final_path().string());
  }
  impl_->file.commit();
}

H5Reader::H5Reader(const std::filesystem::path& p) : path_(p) {
  file_ = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) throw InputError("cannot open HDF5 file " + p.string());
}
H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(file_);
}
bool H5Reader::exists(const std::string& path) const {
  return H5Lexists(file_, path.c_str(), H5P_DEFAULT) > 0;
}
Dataset H5Reader::read(const std::string& path) const {
  if (!exists(path)) throw InputError(path_.string() + " has no dataset " + path);
  Id ds(H5Dopen2(file_, path.c_str(), H5P_DEFAULT), H5Dclose);
  Id space(H5Dget_space(ds), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  Dataset out;
  out.dims.assign(d.begin(), d.end());
  out.data.resize(product(out.dims));
  if (!out.data.empty() &&
      H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data.data()) < 0)
    throw InputError("cannot read " + path + " from " + path_.string());
  return out;
}
std::string H5Reader::attr_string(const std::string& obj, const std::string& key) const {
  Id a(H5Aopen_by_name(file_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a < 0) throw InputError(path_.string() + ": no attribute " + obj + "@" + key);
  Id type(H5Aget_type(a), H5Tclose);
  if (H5Tis_variable_str(type) > 0) {
    char* p = nullptr;
    Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(type));
    if (H5Aread(a, mt, &p) < 0 || !p) throw InputError(path_.string() + ": unreadable " + obj + "@" + key);
    std::string s(p);
    H5free_memory(p);
    return s;
  }
  std::size_t n = H5Tget_size(type);
  std::string s(n, '\0');
  H5Aread(a, type, s.data());
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}
double H5Reader::attr_double(const std::string& obj, const std::string& key) const {
  Id a(H5Aopen_by_name(file_, obj.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a < 0) throw InputError(path_.string() + ": no attribute " + obj + "@" + key);
  double v = 0;
  H5Aread(a, H5T_NATIVE_DOUBLE, &v);
  return v;
}

bool H5Reader::has_attr(const std::string& obj, const std::string& key) const {
  return exists(obj) && H5Aexists_by_name(file_, obj.c_str(), key.c_str(), H5P_DEFAULT) > 0;
}

std::string hdf5_version() {
  unsigned maj = 0, min = 0, rel = 0;
  H5get_libversion(&maj, &min, &rel);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%u.%u.%u", maj, min, rel);
  return buf;
}

}  // namespace selfcharge::io
