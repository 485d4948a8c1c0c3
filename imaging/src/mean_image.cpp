#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging {

Image mean_image(const SuperpositionSet& s) {
  Image mean = s.images.front();
  for (std::size_t k = 1; k < s.images.size(); ++k)
    for (std::size_t i = 0; i < mean.pixels.size(); ++i) mean.pixels[i] += s.images[k].pixels[i];
  for (auto& v : mean.pixels) v /= static_cast<float>(s.images.size());
  return mean;
}

}  // namespace selfcharge::imaging
