// HDF5 output read back by an independent reader: h5py (Debian's python3-h5py).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;
using namespace selfcharge::io;

namespace {
fs::path tmpdir() {
  fs::path d = fs::temp_directory_path() / ("selfcharge_io_" + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(H5Writer, DatasetsAndAttributesOpenInH5py) {
  fs::path d = tmpdir();
  fs::path f = d / "t.h5";
  {
    H5Writer w(f);
    std::vector<double> a{1.5, 2.5, 3.5, 4.5, 5.5, 6.5};
    w.write("grp/a", std::span<const double>(a), {2, 3}, {"mm", "test matrix"});
    std::vector<float> big(5000);
    for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<float>(i);
    w.write("big", std::span<const float>(big), {big.size()}, {"gray", "chunked"});
    w.create_appendable("ts/value", {2}, {"s", "appendable"});
    std::vector<double> r1{1, 2}, r2{3, 4};
    w.append("ts/value", r1);
    w.append("ts/value", r2);
    w.set_attr("/", "config", std::string("{\"x\": 1}"));
    w.set_attr("grp", "scale", 2.0);
    w.set_attr("grp", "n", std::int64_t{7});
    w.set_attr("grp", "version", std::vector<std::int64_t>{1, 1});
    w.set_attr("grp", "boundary", std::vector<std::string>{"periodic", "periodic", "none"});
    w.write_strings("names", {"alpha", "beta"});
    w.hard_link("grp/a", "alias");
    EXPECT_FALSE(fs::exists(f));  // nothing under the final name before close()
    w.close();
  }
  ASSERT_TRUE(fs::exists(f));
  fs::path py = d / "check.py";
  std::ofstream(py) << R"(import h5py, json, sys
f = h5py.File(sys.argv[1], 'r')
a = f['grp/a']
assert a.shape == (2, 3), a.shape
assert a[1, 2] == 6.5
assert a.attrs['units'] == 'mm' and a.attrs['long_name'] == 'test matrix', dict(a.attrs)
assert f['big'][4999] == 4999.0
assert f['ts/value'].shape == (2, 2) and f['ts/value'][1, 0] == 3.0
assert json.loads(f.attrs['config'])['x'] == 1
assert f['grp'].attrs['scale'] == 2.0 and f['grp'].attrs['n'] == 7
assert list(f['grp'].attrs['version']) == [1, 1] and f['grp'].attrs['version'].dtype.kind == 'i'
assert [x.decode() if isinstance(x, bytes) else x for x in f['grp'].attrs['boundary']] == ['periodic', 'periodic', 'none']
assert [s.decode() if isinstance(s, bytes) else s for s in f['names'][:]] == ['alpha', 'beta']
assert f['alias'][0, 0] == 1.5
print('h5py-ok')
)";
  std::string cmd = "/usr/bin/python3 " + py.string() + " " + f.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  std::string out;
  while (fgets(buf, sizeof buf, p)) out += buf;
  int rc = pclose(p);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("h5py-ok"), std::string::npos) << out;

  H5Reader r(f);
  auto ds = r.read("grp/a");
  ASSERT_EQ(ds.dims.size(), 2u);
  EXPECT_EQ(ds.data[4], 5.5);
  EXPECT_EQ(r.attr_string("grp/a", "units"), "mm");
  EXPECT_THROW(r.read("nope"), InputError);
  fs::remove_all(d);
}

TEST(H5Writer, AbandonedWriterLeavesNoFile) {
  fs::path d = tmpdir() / "abandon";
  fs::create_directories(d);
  {
    H5Writer w(d / "x.h5");
    std::vector<double> a{1};
    w.write("a", std::span<const double>(a), {1}, {"1", "x"});
  }
  EXPECT_TRUE(fs::is_empty(d));
  fs::remove_all(d);
}

TEST(H5Writer, UnwritableLocationIsARuntimeError) {
  EXPECT_THROW(H5Writer("/proc/selfcharge_no/x.h5"), RuntimeError);
}

// write_rows (rows in separate buffers) makes the dataset write() makes of
// the joined rows: same values, shape, type, chunks and filters (h5py reads
// both), for a large dataset (written row by row) and a small one (joined).
TEST(H5Writer, RowsFromSeparateBuffersMakeTheJoinedDataset) {
  fs::path d = tmpdir();
  fs::path f = d / "rows.h5";
  for (const auto& [K, H, W] : {std::array<std::size_t, 3>{5, 30, 40}, std::array<std::size_t, 3>{3, 4, 5}}) {
    std::vector<std::vector<float>> rows(K);
    std::vector<float> joined;
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t i = 0; i < H * W; ++i) {
        rows[k].push_back(static_cast<float>(k * 1000 + i) * 0.5f);
        joined.push_back(rows[k].back());
      }
    {
      H5Writer w(f);
      w.set_deflate(false);
      int hooks = 0;
      w.set_between_chunks([&] { ++hooks; });
      w.write_rows("r", [&](std::size_t k) { return rows[k].data(); }, {K, H, W}, {"gray", "rows"});
      w.write("j", std::span<const float>(joined), {K, H, W}, {"gray", "rows"});
      EXPECT_EQ(hooks, K * H * W > 4096 ? 2 * static_cast<int>(K - 1) : 0);
      w.close();
    }
    fs::path py = d / "rows.py";
    std::ofstream(py) << R"(import h5py, numpy as np, sys
f = h5py.File(sys.argv[1], 'r')
r, j = f['r'], f['j']
assert r.shape == j.shape == tuple(int(x) for x in sys.argv[2:5]), (r.shape, j.shape)
assert r.dtype == j.dtype == np.float32
assert r.chunks == j.chunks and r.compression == j.compression and r.shuffle == j.shuffle, (r.chunks, j.chunks)
assert np.array_equal(r[()], j[()])
assert r[1, 2, 3] == (1000 + 2 * int(sys.argv[4]) + 3) * 0.5
assert dict(r.attrs) == dict(j.attrs)
print('rows-ok')
)";
    const std::string cmd = "/usr/bin/python3 " + py.string() + " " + f.string() + " " +
                            std::to_string(K) + " " + std::to_string(H) + " " + std::to_string(W) + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    char buf[4096];
    std::string out;
    while (fgets(buf, sizeof buf, p)) out += buf;
    EXPECT_EQ(pclose(p), 0) << out;
    EXPECT_NE(out.find("rows-ok"), std::string::npos) << out;
    fs::remove(f);
  }
  fs::remove_all(d);
}
