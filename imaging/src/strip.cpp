// The superposition strip (paper Fig. 7a) with plate and crossing heights.
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "png_writer.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging {

void write_superposition_strip(const SuperpositionSet& s, double plate_row,
                               const std::vector<CrossingHeight>& heights,
                               const std::string& png_path, int max_panels) {
  if (s.images.empty()) return;
  const std::string png = superposition_strip_png(s, plate_row, heights, max_panels);
  if (png.empty()) throw RuntimeError("cannot encode " + png_path);
  write_text_atomic(png_path, png);
}

std::string superposition_strip_png(const SuperpositionSet& s, double plate_row,
                                    const std::vector<CrossingHeight>& heights, int max_panels) {
  if (s.images.empty()) return {};
  int n = static_cast<int>(s.images.size());
  int panels = std::min(n, std::max(1, max_panels));
  const Image& first = s.images.front();
  // Panels scaled to a common height of at most 360 px so the strip stays viewable.
  double scale = std::min(1.0, 300.0 / first.height);
  int pw = std::max(1, static_cast<int>(std::lround(first.width * scale)));
  int ph = std::max(1, static_cast<int>(std::lround(first.height * scale)));
  // Common gray scaling over the whole set: 1st..99.9th percentile of panel 0.
  std::vector<float> sample(first.pixels.begin(), first.pixels.end());
  auto pct = [&](std::size_t i) {
    std::nth_element(sample.begin(), sample.begin() + static_cast<long>(i), sample.end());
    return sample[i];
  };
  float lo = pct(sample.size() / 100), hi = pct(sample.size() * 999 / 1000);
  if (!(hi > lo)) hi = lo + 1;
  const int gap = 4, label = 22;
  // Panels in rows of at most 6, so the figure stays about as wide as a page.
  const int cols = std::min(panels, 6), rows = (panels + cols - 1) / cols;
  cv::Mat strip(rows * (ph + label), cols * pw + (cols - 1) * gap, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int p = 0; p < panels; ++p) {
    int k = panels == 1 ? 0 : static_cast<int>(std::lround(p * (n - 1.0) / (panels - 1.0)));
    const Image& im = s.images[static_cast<std::size_t>(k)];
    cv::Mat f(im.height, im.width, CV_32F, const_cast<float*>(im.pixels.data()));
    cv::Mat g8, small, bgr;
    f.convertTo(g8, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
    cv::resize(g8, small, cv::Size(pw, ph), 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, bgr, cv::COLOR_GRAY2BGR);
    int x0 = (p % cols) * (pw + gap), y0 = (p / cols) * (ph + label);
    int yplate = static_cast<int>(std::lround(plate_row * scale));
    cv::line(bgr, {0, yplate}, {pw - 1, yplate}, cv::Scalar(255, 128, 0), 2);
    if (static_cast<std::size_t>(k) < heights.size() && heights[static_cast<std::size_t>(k)].found) {
      int yh = static_cast<int>(std::lround((plate_row - heights[static_cast<std::size_t>(k)].height_px) * scale));
      cv::line(bgr, {0, yh}, {pw - 1, yh}, cv::Scalar(0, 0, 255), 2);
    }
    bgr.copyTo(strip(cv::Rect(x0, y0 + label, pw, ph)));
    char buf[32];
    std::snprintf(buf, sizeof buf, "t = %.1f s", s.t_start_s[static_cast<std::size_t>(k)]);
    cv::putText(strip, buf, {x0 + 2, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  return detail::encode_png_bgr8(strip);
}

}  // namespace selfcharge::imaging
