#include "selfcharge/core/error.hpp"
#include "selfcharge/pipeline/job.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/version.hpp"
#include "selfcharge/io/h5.hpp"

namespace selfcharge::pipeline {

std::string version_text() {
  return std::string("selfcharge ") + project_version() + " (git " + git_revision() + ")\n" +
         "  OpenCV " + imaging::opencv_version() + ", Ceres " + fit::ceres_version() +
         ", HDF5 " + io::hdf5_version() + ", Eigen " + fit::eigen_version();
}

}  // namespace selfcharge::pipeline
