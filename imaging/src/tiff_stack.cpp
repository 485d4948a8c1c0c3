// ImageJ-compatible TIFF stack of the superpositions (tiff_stack.hpp), with
// libtiff (Debian's libtiff-dev, already OpenCV's dependency): OpenCV's
// imwritemulti cannot set the ImageDescription that carries ImageJ's metadata.
#include "selfcharge/imaging/tiff_stack.hpp"

#include <tiffio.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/interrupt.hpp"

namespace selfcharge::imaging {

void write_tiff_stack(const SuperpositionSet& s, const std::string& path,
                      const TiffStackOptions& o) {
  AtomicFile file(path);
  write_tiff_stack(s, file, o);
  file.commit();
}

void write_tiff_stack(const SuperpositionSet& s, AtomicFile& file, const TiffStackOptions& o) {
  const std::string path = file.final_path().string();
  if (s.images.empty()) throw RuntimeError("no superpositions to write to " + path);
  // libtiff prints its errors on stderr ("TIFFAppendToStrip: Write error");
  // the return codes below carry them into the one error line instead.
  TIFFSetErrorHandler(nullptr);
  TIFFSetWarningHandler(nullptr);
  TIFF* tif = TIFFOpen(file.tmp_path().c_str(), "w");
  if (!tif) throw RuntimeError("cannot write " + path);
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (const auto& im : s.images)
    for (float v : im.pixels) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  const std::size_t k = s.images.size();
  char desc[512];
  // ImageJ reads "frames" as the time axis and "finterval" (in seconds) as
  // its frame interval; min/max set the display range of float data.
  std::snprintf(desc, sizeof desc,
                "ImageJ=1.54f\nframes=%zu\nhyperstack=true\nfinterval=%.9g\n%sloop=false\n"
                "min=%.9g\nmax=%.9g\n",
                k, o.frame_interval_s, o.px_per_mm > 0 ? "unit=mm\n" : "", static_cast<double>(lo),
                static_cast<double>(hi));
  bool ok = true;
  for (std::size_t p = 0; p < k && ok; ++p) {
    const Image& im = s.images[p];
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(im.width));
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(im.height));
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 32);
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, static_cast<std::uint32_t>(im.height));
    TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
    TIFFSetField(tif, TIFFTAG_PAGENUMBER, static_cast<std::uint16_t>(p), static_cast<std::uint16_t>(k));
    if (o.px_per_mm > 0) {
      TIFFSetField(tif, TIFFTAG_XRESOLUTION, static_cast<float>(o.px_per_mm));
      TIFFSetField(tif, TIFFTAG_YRESOLUTION, static_cast<float>(o.px_per_mm));
      TIFFSetField(tif, TIFFTAG_RESOLUTIONUNIT, RESUNIT_NONE);
    }
    if (p == 0) TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, desc);
    const tmsize_t bytes = static_cast<tmsize_t>(im.pixels.size() * sizeof(float));
    ok = TIFFWriteEncodedStrip(tif, 0, const_cast<float*>(im.pixels.data()), bytes) == bytes &&
         TIFFWriteDirectory(tif) == 1;
    if (interrupt_signal() != 0) {  // a stack of many pages is no single uninterruptible write
      TIFFClose(tif);
      throw_if_interrupted("while writing " + path + "; summary.json was not written");
    }
  }
  TIFFClose(tif);
  if (!ok) throw RuntimeError("cannot write " + path + " (disk full?)");
}

}  // namespace selfcharge::imaging
